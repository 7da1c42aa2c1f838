// "Train on it": a manifest at the CI manifest's scale for the chosen
// scenarios, the runner started as a child process with its JSON progress
// lines kept for the page, and the eval artifacts of run folders for playback.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "studio_internal.h"
#include "world2d/world2d.h"

extern char** environ;

namespace studio {

namespace {

std::string toml_list(const std::vector<std::string>& names) {
  std::string s = "[";
  for (size_t i = 0; i < names.size(); ++i) s += (i ? ", \"" : "\"") + names[i] + "\"";
  return s + "]";
}

// The CI manifest's numbers (experiments/ci.toml): far too small to learn a
// preference, but every stage runs in minutes on two cores. One controller,
// the paper's VAE-HA; each chosen demonstration is evaluated once.
std::string manifest_text(const std::string& name, const std::vector<std::string>& scenes,
                          const std::vector<std::string>& scenarios) {
  std::ostringstream o;
  o << "# Written by the demonstration studio: train VAE-HA on the chosen scenarios\n"
    << "# at the CI manifest's scale, then evaluate it on their demonstrations.\n"
    << "[run]\nname = \"" << name << "\"\nseed = 11\n\n"
    << "[scenes]\ndir = \"../../scenes\"\nuse = " << toml_list(scenes) << "\n\n"
    << "[sim]\nepisodes = 2\nhuman_modes = [1, 3]\nmax_steps = 60\ndepth_every = 10\ndataset_every = 1\n\n"
    << "[vae]\nsteps = 60\nbatch = 8\n\n"
    << "[demos]\nindex = \"../../demonstrations/index.toml\"\nuse = " << toml_list(scenarios) << "\n\n"
    << "[train]\nsteps = 300\nwarmup_steps = 100\nhidden = [32, 32]\nhuman_modes = [1, 3, 5]\n\n"
    << "[eval]\nepisodes = 1\nhuman_modes = [3]\nepisodes_per_demo = 1\n\n"
    << "[analysis]\nclaims = \"../../claims/paper.toml\"\n\n"
    << "[controllers.VAE-HA]\n";
  return o.str();
}

json parse_line(const std::string& line) {
  try {
    json j = json::parse(line);
    if (j.is_object()) return j;
  } catch (const json::parse_error&) {
  }
  return {{"text", line}};
}

}  // namespace

Training::Training(fs::path runner, Folders folders) : runner_(std::move(runner)), folders_(std::move(folders)) {}

Training::~Training() { stop(); }

json Training::start(const std::string& name, const std::vector<std::string>& scenarios) {
  std::lock_guard lock(mutex_);
  // Every refusal that can be decided beforehand comes before anything is
  // written: a refused request leaves the experiments folder as it was.
  if (running_) throw RequestError(409, "a training run ('" + name_ + "') is still going");
  std::error_code ec;
  if (!fs::exists(runner_, ec)) throw RequestError(503, "the runner " + runner_.string() + " does not exist (build it, or pass --runner)");
  if (!fs::is_regular_file(runner_, ec) || access(runner_.c_str(), X_OK) != 0) {
    throw RequestError(503, "the runner " + runner_.string() + " is not an executable file (pass --runner)");
  }
  std::set<std::string> scenes;
  const auto index = demos::load_index(folders_.index.string());
  for (const auto& want : scenarios) {
    auto it = std::find_if(index.begin(), index.end(), [&](const auto& s) { return s.name == want; });
    if (it == index.end()) throw RequestError(422, "no scenario '" + want + "' in the index");
    scenes.insert(it->scene);
  }
  const fs::path dir = folders_.studio_runs / name;
  const fs::path manifest = dir / "manifest.toml";
  const fs::path out = dir / "run";
  const std::string text = manifest_text(name, {scenes.begin(), scenes.end()}, scenarios);
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw RequestError(503, "cannot create a pipe for the runner");

  // Then the writes, undone if the runner cannot be started after all (a file
  // that is executable but no program): the folders this request created are
  // removed, a manifest that was there before gets its bytes back.
  const bool had_runs = fs::exists(folders_.studio_runs, ec), had_dir = fs::exists(dir, ec);
  std::optional<std::string> old_manifest;
  if (fs::exists(manifest, ec)) {
    std::ifstream in(manifest, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    old_manifest = s.str();
  }
  auto undo = [&] {
    std::error_code ignored;
    if (old_manifest) {
      demos::write_file_atomically(manifest.string(), *old_manifest);
    } else {
      fs::remove(manifest, ignored);
    }
    fs::remove(manifest.string() + ".tmp", ignored);
    if (!had_dir) fs::remove(dir, ignored);
    if (!had_runs) fs::remove(folders_.studio_runs, ignored);
  };
  try {
    fs::create_directories(dir);
    demos::write_file_atomically(manifest.string(), text);  // temp name, then rename
  } catch (const std::exception& e) {
    close(fds[0]);
    close(fds[1]);
    undo();
    throw RequestError(503, std::string("cannot write the manifest: ") + e.what());
  }

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
  const std::string runner = runner_.string(), m = manifest.string(), o = out.string();
  std::vector<char*> argv = {const_cast<char*>(runner.c_str()), const_cast<char*>("run"), const_cast<char*>(m.c_str()),
                             const_cast<char*>("--out"), const_cast<char*>(o.c_str()), const_cast<char*>("--json"), nullptr};
  // The child must not inherit the server's blocked SIGINT/SIGTERM.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, runner.c_str(), &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    undo();
    throw RequestError(503, "cannot start the runner " + runner + ": " + std::strerror(rc));
  }
  if (reader_ != nullptr) {
    reader_->join();
    delete reader_;
  }
  pid_ = pid;
  running_ = true;
  exit_code_ = -1;
  name_ = name;
  lines_.clear();
  reader_ = new std::thread([this, fd = fds[0]] { read_output(fd); });
  return {{"name", name}, {"manifest", fs::relative(manifest, folders_.experiments).string()},
          {"run", fs::relative(out, folders_.experiments).string()}, {"manifest_text", text}};
}

void Training::read_output(int fd) {
  std::string buffer;
  char chunk[4096];
  for (;;) {
    const ssize_t n = read(fd, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    buffer.append(chunk, static_cast<size_t>(n));
    size_t nl;
    while ((nl = buffer.find('\n')) != std::string::npos) {
      std::lock_guard lock(mutex_);
      lines_.push_back(buffer.substr(0, nl));
      buffer.erase(0, nl + 1);
    }
  }
  close(fd);
  int status = 0;
  waitpid(pid_, &status, 0);
  std::lock_guard lock(mutex_);
  if (!buffer.empty()) lines_.push_back(buffer);
  exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  running_ = false;
  pid_ = -1;
}

json Training::status(size_t since) {
  std::lock_guard lock(mutex_);
  json lines = json::array();
  for (size_t i = since; i < lines_.size(); ++i) lines.push_back(parse_line(lines_[i]));
  json out = {{"name", name_}, {"running", running_}, {"lines", lines}, {"next", lines_.size()}};
  if (!running_ && exit_code_ >= 0) out["exit_code"] = exit_code_;
  if (!name_.empty()) out["run"] = "studio-runs/" + name_ + "/run";
  return out;
}

void Training::stop() {
  {
    std::lock_guard lock(mutex_);
    if (running_ && pid_ > 0) kill(pid_, SIGTERM);
  }
  if (reader_ != nullptr) {
    reader_->join();
    delete reader_;
    reader_ = nullptr;
  }
}

// ---- Playback --------------------------------------------------------------------

namespace {

std::vector<std::pair<std::string, fs::path>> run_folders(const Folders& f) {
  std::vector<std::pair<std::string, fs::path>> out;
  std::error_code ec;
  if (fs::is_directory(f.studio_runs, ec)) {
    for (const auto& d : fs::directory_iterator(f.studio_runs)) {
      if (fs::is_directory(d.path() / "run" / "artifacts")) out.push_back({"studio-runs/" + d.path().filename().string(), d.path() / "run"});
    }
  }
  const fs::path runs = f.experiments.parent_path() / "runs";
  if (fs::is_directory(runs, ec)) {
    for (const auto& d : fs::directory_iterator(runs)) {
      if (fs::is_directory(d.path() / "artifacts")) out.push_back({"runs/" + d.path().filename().string(), d.path()});
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

json read_json(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw RequestError(404, p.string() + ": cannot be read");
  try {
    return json::parse(in);
  } catch (const json::parse_error& e) {
    throw RequestError(422, p.string() + ": " + e.what());
  }
}

}  // namespace

json list_runs(const Folders& f) {
  json out = json::array();
  for (const auto& [id, dir] : run_folders(f)) {
    json jobs = json::array();
    std::error_code ec;
    for (const auto& stage : fs::directory_iterator(dir / "artifacts", ec)) {
      if (!stage.is_directory()) continue;
      for (const auto& j : fs::directory_iterator(stage.path())) {
        const bool has_json = fs::exists(j.path() / "episodes.json"), has_mcap = fs::exists(j.path() / "episodes.mcap");
        if ((!has_json && !has_mcap) || !fs::exists(j.path() / "meta.json")) continue;
        jobs.push_back({{"stage", stage.path().filename().string()}, {"key", j.path().filename().string()},
                        {"name", read_json(j.path() / "meta.json").value("name", "")}, {"log", has_json ? "episodes.json" : "episodes.mcap"}});
      }
    }
    std::sort(jobs.begin(), jobs.end(), [](const json& a, const json& b) { return a.at("name") < b.at("name"); });
    out.push_back({{"run", id}, {"jobs", jobs}});
  }
  return out;
}

json run_episodes(const Folders& f, const std::string& run, const std::string& stage_name, const std::string& job_key) {
  // Only a listed run and folder names of it: no path from the request is opened.
  const std::string key = sanitized_name(job_key, "job"), stage = sanitized_name(stage_name, "stage");
  for (const auto& [id, dir] : run_folders(f)) {
    if (id != run) continue;
    const fs::path job = dir / "artifacts" / stage / key;
    if (!fs::exists(job / "meta.json")) throw RequestError(404, "run " + run + " has no " + stage + " job " + key);
    json out = {{"run", run}, {"job", read_json(job / "meta.json").value("name", "")}};
    if (fs::exists(job / "episodes.json")) {
      out["episodes"] = read_json(job / "episodes.json");
    } else if (fs::exists(job / "episodes.mcap")) {
      out["episodes"] = mcap_episodes(job / "episodes.mcap");
    } else {
      throw RequestError(404, "job " + key + " logged no episodes");
    }
    // f(t*) and t* per scenario episode, from the analysis if it ran.
    json frechet = json::array();
    const fs::path analysis = dir / "artifacts" / "analysis";
    if (fs::is_directory(analysis)) {
      for (const auto& a : fs::directory_iterator(analysis)) {
        if (fs::exists(a.path() / "frechet.json")) frechet = read_json(a.path() / "frechet.json");
      }
    }
    out["frechet"] = frechet;
    return out;
  }
  throw RequestError(404, "no run folder '" + run + "'");
}

}  // namespace studio
