// serve_studio: the HTTP server's safety rules (local address, Host and
// Origin against DNS rebinding, bounded requests), the page's files, and a
// clean stop on SIGINT/SIGTERM.
#include <httplib.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>

#include "studio_internal.h"

namespace studio {

namespace {

// The page's files: a fixed list, so no request path ever reaches the file system.
struct Asset {
  const char* url;
  const char* file;
  const char* type;
};
constexpr Asset kAssets[] = {
    {"/", "index.html", "text/html; charset=utf-8"},
    {"/studio.js", "studio.js", "text/javascript; charset=utf-8"},
    {"/studio.css", "studio.css", "text/css; charset=utf-8"},
};

// The studio runs inside `runner studio`, so "train on it" starts this program.
fs::path this_runner() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path("runner") : self;
}

// Requests whose Host is not this server's are a DNS-rebinding page talking
// to us under a foreign name; a foreign Origin is another site's script.
bool allowed_authority(const std::string& value, const std::vector<std::string>& own) {
  return std::find(own.begin(), own.end(), value) != own.end();
}

std::vector<std::string> own_authorities(const std::string& host, int port) {
  const bool loopback = host == "127.0.0.1" || host == "localhost";
  std::vector<std::string> names;
  for (std::string name : loopback ? std::vector<std::string>{"127.0.0.1", "localhost"} : std::vector<std::string>{host}) {
    name += ':';
    name += std::to_string(port);
    names.push_back(name);
  }
  return names;
}

void send_error(httplib::Response& res, int status, const std::string& message) {
  res.status = status;
  res.set_content(json{{"error", message}}.dump(), "application/json");
}

}  // namespace

Folders folders_of(const StudioDef& def) {
  Folders f;
  f.experiments = fs::weakly_canonical(fs::absolute(def.experiments_dir));
  f.scenes = f.experiments / "scenes";
  f.demonstrations = f.experiments / "demonstrations";
  f.index = f.demonstrations / "index.toml";
  f.web = def.web_dir.empty() ? fs::path(PERNAV_STUDIO_WEB_DIR) : fs::path(def.web_dir);
  f.studio_runs = f.experiments / "studio-runs";
  return f;
}

int serve_studio(const StudioDef& def) {
  const Folders f = folders_of(def);
  for (const fs::path& p : {f.scenes, f.index, f.web / "index.html"}) {
    if (!fs::exists(p)) {
      std::cerr << "studio: " << p.string() << " does not exist\n";
      return 1;
    }
  }
  // SIGINT and SIGTERM go to one waiting thread (set before any thread
  // starts, so every thread inherits the mask), which stops the server.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  signal(SIGPIPE, SIG_IGN);

  httplib::Server server;
  server.set_payload_max_length(def.max_body_bytes);
  server.set_read_timeout(10, 0);
  Training training(def.runner_path.empty() ? this_runner() : fs::path(def.runner_path), f);

  int port = def.port;
  if (port == 0) {
    port = server.bind_to_any_port(def.host);
  } else if (!server.bind_to_port(def.host, port)) {
    port = -1;
  }
  if (port <= 0) {
    std::cerr << "studio: cannot listen on " << def.host << ":" << def.port << "\n";
    return 1;
  }
  const std::vector<std::string> own = own_authorities(def.host, port);
  server.set_pre_routing_handler([own](const httplib::Request& req, httplib::Response& res) {
    if (!allowed_authority(req.get_header_value("Host"), own)) {
      send_error(res, 403, "Host '" + req.get_header_value("Host") + "' is not this studio's (" + own.front() + ")");
      return httplib::Server::HandlerResponse::Handled;
    }
    if (req.has_header("Origin") && !allowed_authority(req.get_header_value("Origin"), [&] {
          std::vector<std::string> o;
          for (const auto& a : own) o.push_back("http://" + a);
          return o;
        }())) {
      send_error(res, 403, "Origin '" + req.get_header_value("Origin") + "' is not this studio's");
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  server.set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (!res.body.empty()) return;
    const char* why = res.status == 413 ? "request body too large" : res.status == 404 ? "no such page" : "bad request";
    send_error(res, res.status, why);
  });
  server.set_post_routing_handler([](const httplib::Request&, httplib::Response& res) {
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("Cache-Control", "no-store");
  });
  for (const Asset& a : kAssets) {
    server.Get(a.url, [path = f.web / a.file, type = a.type](const httplib::Request&, httplib::Response& res) {
      std::ifstream in(path, std::ios::binary);
      if (!in) return send_error(res, 404, path.filename().string() + " is missing");
      std::ostringstream s;
      s << in.rdbuf();
      res.set_content(s.str(), type);
      res.set_header("Content-Security-Policy", "default-src 'self'; img-src 'self' data:; style-src 'self'");
    });
  }
  add_api_routes(server, f, training);

  // httplib's stop() does nothing until listen has begun (is_running), so a
  // signal that comes right after the line above waits for that first.
  std::atomic<bool> listen_returned{false};
  std::thread waiter([&] {
    int sig = 0;
    sigwait(&stop_signals, &sig);
    while (!listen_returned && !server.is_running()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    server.stop();
  });
  std::printf("studio: http://%s:%d/ (experiments %s)\n", def.host.c_str(), port, f.experiments.c_str());
  std::fflush(stdout);
  const bool ok = server.listen_after_bind();
  listen_returned = true;
  // listen returned without a signal (a socket error): wake the waiter.
  kill(getpid(), SIGUSR1);
  waiter.join();
  training.stop();
  std::printf("studio: stopped\n");
  std::fflush(stdout);
  return ok ? 0 : 1;
}

}  // namespace studio
