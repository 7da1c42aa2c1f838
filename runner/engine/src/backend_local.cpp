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

#include "engine/backend.h"
#include "backend_common.h"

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
               {"version", job.version},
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

void remove_stale_temporaries(const ArtifactStore& store, const std::set<std::string>& being_written) {
  const fs::path root = store.run_dir() / "artifacts";
  if (!fs::exists(root)) return;
  for (const auto& stage_dir : fs::directory_iterator(root)) {
    if (!stage_dir.is_directory()) continue;
    for (const auto& entry : fs::directory_iterator(stage_dir)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind(".tmp-", 0) != 0) continue;
      const auto dash = name.rfind('-');
      if (being_written.count(name.substr(5, dash - 5))) continue;
      const int pid = std::atoi(name.c_str() + dash + 1);
      if (pid > 0 && process_alive(pid)) continue;  // still being written
      fs::remove_all(entry.path());
    }
  }
}

namespace {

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
    add_progress(r, buf, size_t(n));
  }
}

}  // namespace

RunSummary run_local(const Graph& graph, const ArtifactStore& store, const RunOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const int max_jobs = options.jobs > 0 ? options.jobs : int(std::max(1u, std::thread::hardware_concurrency()));
  RunIndex index(graph, store, options.index_group);
  Display display(options.output, graph, max_jobs, &index);
  remove_stale_temporaries(store);

  RunSummary summary;
  std::map<std::string, Status> state;  // finished jobs
  std::vector<const Job*> pending = jobs_to_run(graph, store, display, summary, state);

  std::vector<Running> running;
  while (!pending.empty() || !running.empty()) {
    // Start what is ready, in graph order, so the order of starts does not
    // depend on timing more than it must.
    for (auto it = pending.begin(); it != pending.end() && int(running.size()) < max_jobs;) {
      const Job& job = **it;
      const Readiness r = readiness(job, state);
      if (r == Readiness::kBlocked) {
        state[job.name] = Status::kSkipped;
        summary.outcomes.push_back({job.name, job.stage, Status::kSkipped, 0.0, "an input failed"});
        display.event("skipped", job, "an input failed");
        it = pending.erase(it);
        continue;
      }
      if (r == Readiness::kWaiting) {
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
        const std::string tail = last_log_line(store.log_file(job));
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
