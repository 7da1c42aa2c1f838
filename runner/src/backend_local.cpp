#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <stdexcept>
#include <thread>

#include "backend.h"

extern char** environ;

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;
using Status = JobOutcome::Status;

int RunSummary::count(Status s) const {
  int n = 0;
  for (const auto& o : outcomes) n += o.status == s;
  return n;
}

fs::path write_job_file(const Graph& graph, const Job& job, const ArtifactStore& store,
                        const fs::path& manifest_dir) {
  json input_dirs = json::object(), input_keys = json::object();
  for (const std::string& in : job.inputs) {
    const Job& dep = graph.at(in);
    input_dirs[in] = fs::absolute(store.dir(dep)).string();
    input_keys[in] = dep.key;
  }
  json spec = {{"stage", job.stage},
               {"name", job.name},
               {"version", stage_version(job.stage)},
               {"params", job.params},
               {"inputs", job.inputs},
               {"key", job.key},
               {"artifact_dir", fs::absolute(store.dir(job)).string()},
               {"manifest_dir", fs::absolute(manifest_dir).string()},
               {"input_dirs", input_dirs},
               {"input_keys", input_keys}};
  const fs::path file = store.job_file(job);
  write_file_atomic(file, spec.dump(2) + "\n");
  return file;
}

namespace {
// A zombie (dead, not yet reaped: an orphan in a container whose init does
// not reap) counts as dead.
bool process_alive(int pid) {
  if (::kill(pid, 0) != 0) return false;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const auto paren = text.rfind(')');
  if (paren == std::string::npos || paren + 2 >= text.size()) return true;
  const char state = text[paren + 2];
  return state != 'Z' && state != 'X';
}
}  // namespace

void remove_stale_temporaries(const ArtifactStore& store) {
  const fs::path root = store.run_dir() / "artifacts";
  if (!fs::exists(root)) return;
  for (const auto& stage_dir : fs::directory_iterator(root)) {
    if (!stage_dir.is_directory()) continue;
    for (const auto& entry : fs::directory_iterator(stage_dir)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind(".tmp-", 0) != 0) continue;
      const auto dash = name.rfind('-');
      const int pid = std::atoi(name.c_str() + dash + 1);
      if (pid > 0 && process_alive(pid)) continue;  // still being written
      fs::remove_all(entry.path());
    }
  }
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string format_duration(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = long(s + 0.5);
  char buf[32];
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

struct Running {
  const Job* job = nullptr;
  pid_t pid = -1;
  int progress_fd = -1;
  std::string buffer;
  std::chrono::steady_clock::time_point started;
  int64_t done = 0, total = 0;
  std::string unit;
  // For the rate: the first progress report after start.
  double rate_t0 = -1;
  int64_t rate_done0 = 0;
};

// What a person (or a script) sees while a graph runs.
class Display {
 public:
  Display(OutputMode mode, size_t total_jobs) : mode_(mode), total_(total_jobs) {
    if (mode_ == OutputMode::kAuto) mode_ = ::isatty(STDERR_FILENO) ? OutputMode::kTty : OutputMode::kPlain;
  }
  OutputMode mode() const { return mode_; }

  void event(const std::string& what, const Job& job, const std::string& extra = "") {
    if (mode_ == OutputMode::kJson) {
      json j = {{"event", what}, {"job", job.name}, {"stage", job.stage}, {"key", job.key.substr(0, 16)}};
      if (!extra.empty()) j["detail"] = extra;
      std::printf("%s\n", j.dump().c_str());
      std::fflush(stdout);
      return;
    }
    if (mode_ == OutputMode::kQuiet && what != "failed") return;
    clear();
    std::fprintf(stderr, "%-8s %s%s%s\n", what.c_str(), job.name.c_str(), extra.empty() ? "" : "  ",
                 extra.c_str());
  }

  void progress(const std::vector<Running>& running, size_t finished) {
    const double t = seconds_since(start_);
    if (mode_ == OutputMode::kJson) {
      if (t - last_ < 1.0) return;
      last_ = t;
      for (const Running& r : running) {
        json j = {{"event", "progress"}, {"job", r.job->name}, {"done", r.done}, {"total", r.total},
                  {"unit", r.unit}, {"rate", rate(r)}, {"eta_s", eta(r)}};
        std::printf("%s\n", j.dump().c_str());
      }
      std::fflush(stdout);
      return;
    }
    if (mode_ == OutputMode::kQuiet) return;
    if (mode_ == OutputMode::kPlain) {
      if (t - last_ < 10.0) return;
      last_ = t;
      for (const Running& r : running) std::fprintf(stderr, "  %s\n", line(r).c_str());
      return;
    }
    if (t - last_ < 0.25) return;
    last_ = t;
    clear();
    std::fprintf(stderr, "[%zu/%zu jobs done, %s elapsed]\n", finished, total_, format_duration(t).c_str());
    for (const Running& r : running) std::fprintf(stderr, "  %s\n", line(r).c_str());
    drawn_ = running.size() + 1;
  }

  void clear() {
    if (mode_ != OutputMode::kTty) return;
    for (size_t i = 0; i < drawn_; ++i) std::fprintf(stderr, "\x1b[1A\x1b[2K");
    drawn_ = 0;
  }

 private:
  static double rate(const Running& r) {
    const double t = seconds_since(r.started);
    if (r.rate_t0 < 0 || t - r.rate_t0 < 0.5) return 0.0;
    return double(r.done - r.rate_done0) / (t - r.rate_t0);
  }
  static double eta(const Running& r) {
    const double v = rate(r);
    return v > 0 ? double(r.total - r.done) / v : -1.0;
  }
  static std::string line(const Running& r) {
    char buf[256];
    const double frac = r.total > 0 ? double(r.done) / double(r.total) : 0.0;
    const int filled = int(frac * 20 + 0.5);
    std::string bar(size_t(filled), '#');
    bar.resize(20, '.');
    std::snprintf(buf, sizeof buf, "%-40s [%s] %5.1f%%  %lld/%lld %s  %.1f %s/s  ETA %s",
                  r.job->name.c_str(), bar.c_str(), 100 * frac, (long long)r.done, (long long)r.total,
                  r.unit.c_str(), rate(r), r.unit.c_str(), format_duration(eta(r)).c_str());
    return buf;
  }

  OutputMode mode_;
  size_t total_;
  size_t drawn_ = 0;
  double last_ = -1e9;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

Running spawn_job(const fs::path& job_file, const fs::path& log_file, const Job& job) {
  fs::create_directories(log_file.parent_path());
  int pipe_fds[2];
  // Close-on-exec: no child inherits another job's pipe; dup2 onto fd 3
  // clears the flag for the one end this child needs.
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe: " + std::string(std::strerror(errno)));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], 3);

  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e) {
    if (std::strncmp(*e, "PERNAV_PROGRESS_FD=", 19) != 0) env_strings.emplace_back(*e);
  }
  env_strings.emplace_back("PERNAV_PROGRESS_FD=3");
  std::vector<char*> envp;
  for (auto& s : env_strings) envp.push_back(s.data());
  envp.push_back(nullptr);

  std::string exe = fs::read_symlink("/proc/self/exe").string();
  std::string arg_job = "job", arg_file = job_file.string();
  char* argv[] = {exe.data(), arg_job.data(), arg_file.data(), nullptr};
  pid_t pid;
  const int rc = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv, envp.data());
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipe_fds[1]);
  if (rc != 0) {
    ::close(pipe_fds[0]);
    throw std::runtime_error("cannot start " + exe + ": " + std::strerror(rc));
  }
  ::fcntl(pipe_fds[0], F_SETFL, O_NONBLOCK);
  Running r;
  r.job = &job;
  r.pid = pid;
  r.progress_fd = pipe_fds[0];
  r.started = std::chrono::steady_clock::now();
  return r;
}

void read_progress(Running& r) {
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(r.progress_fd, buf, sizeof buf);
    if (n <= 0) break;
    r.buffer.append(buf, size_t(n));
  }
  size_t nl;
  while ((nl = r.buffer.find('\n')) != std::string::npos) {
    const std::string line = r.buffer.substr(0, nl);
    r.buffer.erase(0, nl + 1);
    try {
      const json j = json::parse(line);
      r.done = j.value("done", int64_t(0));
      r.total = j.value("total", int64_t(0));
      r.unit = j.value("unit", std::string());
      if (r.rate_t0 < 0) {
        r.rate_t0 = seconds_since(r.started);
        r.rate_done0 = r.done;
      }
    } catch (const std::exception&) {
      // A malformed progress line is the job's bug, not a reason to stop the run.
    }
  }
}

}  // namespace

RunSummary run_local(const Graph& graph, const ArtifactStore& store, const RunOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const int max_jobs = options.jobs > 0 ? options.jobs : int(std::max(1u, std::thread::hardware_concurrency()));
  Display display(options.output, graph.jobs().size());
  remove_stale_temporaries(store);

  RunSummary summary;
  std::map<std::string, Status> state;  // finished jobs
  std::vector<const Job*> pending;
  for (const Job& job : graph.jobs()) {
    std::string problem;
    switch (store.check(job, &problem)) {
      case ArtifactStore::State::kComplete:
        state[job.name] = Status::kReused;
        summary.outcomes.push_back({job.name, job.stage, Status::kReused, 0.0, ""});
        display.event("reused", job);
        break;
      case ArtifactStore::State::kDamaged:
        display.event("damaged", job, problem + "; rebuilding");
        fs::remove_all(store.dir(job));
        pending.push_back(&job);
        break;
      case ArtifactStore::State::kMissing:
        pending.push_back(&job);
        break;
    }
  }

  std::vector<Running> running;
  while (!pending.empty() || !running.empty()) {
    // Start what is ready, in graph order, so the order of starts does not
    // depend on timing more than it must.
    for (auto it = pending.begin(); it != pending.end() && int(running.size()) < max_jobs;) {
      const Job& job = **it;
      bool ready = true, blocked = false;
      for (const std::string& in : job.inputs) {
        auto s = state.find(in);
        if (s == state.end()) ready = false;
        else if (s->second == Status::kFailed || s->second == Status::kSkipped) blocked = true;
      }
      if (blocked) {
        state[job.name] = Status::kSkipped;
        summary.outcomes.push_back({job.name, job.stage, Status::kSkipped, 0.0, "an input failed"});
        display.event("skipped", job, "an input failed");
        it = pending.erase(it);
        continue;
      }
      if (!ready) {
        ++it;
        continue;
      }
      const fs::path file = write_job_file(graph, job, store, options.manifest_dir);
      running.push_back(spawn_job(file, store.log_file(job), job));
      display.event("started", job);
      it = pending.erase(it);
    }
    if (running.empty()) {
      if (!pending.empty()) throw std::logic_error("job graph has jobs that can never start");
      break;
    }

    std::vector<pollfd> fds;
    for (const Running& r : running) fds.push_back({r.progress_fd, POLLIN, 0});
    ::poll(fds.data(), fds.size(), 100);
    for (Running& r : running) read_progress(r);

    for (auto it = running.begin(); it != running.end();) {
      int wstatus = 0;
      const pid_t p = ::waitpid(it->pid, &wstatus, WNOHANG);
      if (p == 0) {
        ++it;
        continue;
      }
      read_progress(*it);
      ::close(it->progress_fd);
      const Job& job = *it->job;
      const double wall = seconds_since(it->started);
      std::string problem;
      const bool exited_ok = p == it->pid && WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0;
      if (exited_ok && store.check(job, &problem) == ArtifactStore::State::kComplete) {
        state[job.name] = Status::kRan;
        summary.outcomes.push_back({job.name, job.stage, Status::kRan, wall, ""});
        char extra[64];
        std::snprintf(extra, sizeof extra, "%.1f s", wall);
        display.event("done", job, extra);
      } else {
        std::string why = !exited_ok ? (WIFSIGNALED(wstatus) ? "killed by signal " + std::to_string(WTERMSIG(wstatus))
                                                             : "exit code " + std::to_string(WEXITSTATUS(wstatus)))
                                     : "artifact incomplete: " + problem;
        std::string tail;
        try {
          std::string log = read_file(store.log_file(job));
          auto pos = log.find_last_not_of('\n');
          log = log.substr(0, pos + 1);
          auto last = log.rfind('\n');
          tail = last == std::string::npos ? log : log.substr(last + 1);
        } catch (const std::exception&) {
        }
        const std::string msg = why + "; log: " + store.log_file(job).string() + (tail.empty() ? "" : "; last line: " + tail);
        state[job.name] = Status::kFailed;
        summary.outcomes.push_back({job.name, job.stage, Status::kFailed, wall, msg});
        display.event("failed", job, msg);
      }
      it = running.erase(it);
    }
    display.progress(running, state.size());
  }
  display.clear();
  summary.wall_s = seconds_since(t0);
  return summary;
}

void print_summary(const RunSummary& summary, const ArtifactStore& store, OutputMode mode) {
  const int ran = summary.count(Status::kRan), reused = summary.count(Status::kReused);
  const int failed = summary.count(Status::kFailed), skipped = summary.count(Status::kSkipped);
  if (mode == OutputMode::kJson) {
    json j = {{"event", "summary"}, {"ran", ran}, {"reused", reused}, {"failed", failed},
              {"skipped", skipped}, {"wall_s", summary.wall_s}, {"run_dir", store.run_dir().string()}};
    json failures = json::array();
    for (const auto& o : summary.outcomes) {
      if (o.status == Status::kFailed) failures.push_back({{"job", o.name}, {"message", o.message}});
    }
    j["failures"] = failures;
    std::printf("%s\n", j.dump().c_str());
    return;
  }
  std::fprintf(stderr, "%d jobs ran, %d reused, %d failed, %d skipped in %s; run folder %s\n", ran, reused,
               failed, skipped, format_duration(summary.wall_s).c_str(), store.run_dir().c_str());
  for (const auto& o : summary.outcomes) {
    if (o.status == Status::kFailed) std::fprintf(stderr, "FAILED %s: %s\n", o.name.c_str(), o.message.c_str());
  }
}

}  // namespace runner
