// The Slurm backend (issue 9). Jobs whose inputs are complete go to sbatch as
// job arrays, one per stage and wave; each task runs `runner job FILE` on a
// node, so the artifacts are the local backend's, byte for byte. The run
// folder must be on a file system the nodes share. squeue says what is still
// queued; the artifact itself (ArtifactStore::check) says whether a task
// succeeded, and scontrol says why one did not. A task lost with its node
// (NODE_FAIL and the like) is submitted again, up to --slurm-retries times:
// the runner, not Slurm, requeues, so the retry is bounded, immediate, and
// shows in the run index. A runner that finds tasks of its folder queued by
// one that died adopts them (inherit_queued).
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include <CLI/CLI.hpp>

#include "engine/backend.h"
#include "engine/run_folder.h"
#include "backend_common.h"
#include "common/hash.h"

extern char** environ;

namespace runner {
namespace fs = std::filesystem;
using Status = JobOutcome::Status;

namespace {

// Slurm's default MaxArraySize is 1001: larger waves become several arrays.
constexpr size_t kMaxArrayTasks = 1000;
// A busy controller makes squeue fail now and then; this many in a row end the run.
constexpr int kSqueueFailuresAllowed = 20;
// A task Slurm reports COMPLETED may take this long to show its artifact on
// this machine's view of the shared file system (NFS attribute caches).
constexpr double kArtifactVisibleWaitS = 60;
// After scancel, how long to wait for the tasks to leave the queue.
constexpr double kCancelWaitS = 60;

volatile std::sig_atomic_t g_signal = 0;
extern "C" void on_signal(int sig) { g_signal = sig; }

// SIGINT, SIGTERM and SIGHUP set g_signal while the backend runs, so it can
// cancel what it submitted; the previous handlers come back afterwards.
class SignalGuard {
 public:
  SignalGuard() {
    g_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    for (size_t i = 0; i < kSignals.size(); ++i) ::sigaction(kSignals[i], &sa, &old_[i]);
  }
  ~SignalGuard() {
    for (size_t i = 0; i < kSignals.size(); ++i) ::sigaction(kSignals[i], &old_[i], nullptr);
  }
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

 private:
  static constexpr std::array<int, 3> kSignals = {SIGINT, SIGTERM, SIGHUP};
  std::array<struct sigaction, 3> old_{};
};

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

// Runs a program from PATH, without a shell.
CommandResult run_command(const std::vector<std::string>& argv) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe: " + std::string(std::strerror(errno)));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid;
  const int rc = posix_spawnp(&pid, argv[0].c_str(), &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    return {127, "cannot start " + argv[0] + ": " + std::strerror(rc)};
  }
  CommandResult result;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n > 0) result.output.append(buf, size_t(n));
    else if (n < 0 && errno == EINTR) continue;
    else break;
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\n");
  return b == std::string::npos ? "" : s.substr(b, s.find_last_not_of(" \t\n") - b + 1);
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string join(const std::set<std::string>& items, const char* sep) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : sep) + s;
  return out;
}

// The batch script every array runs. sbatch copies it at submission, so a
// later run rewriting it changes no queued task.
std::string task_script(const SlurmOptions& o) {
  const std::string runner =
      o.runner_command.empty() ? shell_quote(fs::read_symlink("/proc/self/exe").string()) : o.runner_command;
  std::string s =
      "#!/bin/bash\n"
      "# One task of an array `runner run --backend slurm` submitted: line\n"
      "# SLURM_ARRAY_TASK_ID + 1 of the list file ($1) holds its job file, log and\n"
      "# progress file, tab-separated.\n"
      "set -eo pipefail\n"
      "trap 'echo \"pernav task: setup failed (exit code $?): $BASH_COMMAND\"' ERR\n";
  for (const std::string& line : o.setup) s += line + "\n";
  s += "trap - ERR\n";
  s += "line=$((SLURM_ARRAY_TASK_ID + 1))\n"
       "IFS=$'\\t' read -r job log progress < <(sed -n \"${line}p\" \"$1\") ||\n"
       "  { echo \"pernav task: no line $line in $1\"; exit 2; }\n"
       "echo \"pernav task ${SLURM_ARRAY_JOB_ID}_${SLURM_ARRAY_TASK_ID} on node ${SLURMD_NODENAME:-?} (host $(hostname)): $job\"\n"
       "set +e\n"
       "PERNAV_PROGRESS_FD=3 " + runner + " job \"$job\" >\"$log\" 2>&1 3>\"$progress\"\n"
       "rc=$?\n"
       "echo \"pernav task: exit code $rc; log: $log\"\n"
       "exit $rc\n";
  return s;
}

struct Queued {
  std::string state;    // PENDING, RUNNING, COMPLETING, ...
  std::string workdir;  // sbatch --chdir: the run folder of the runner that submitted it
};
using QueuedTasks = std::map<std::string, Queued>;  // ARRAYID_INDEX -> what squeue says

// Every task of the user's that Slurm still holds (pending, running,
// completing); nullopt (and `error`) if squeue failed.
std::optional<QueuedTasks> queued_tasks(std::string* error) {
  const CommandResult r = run_command({"squeue", "-h", "--me", "-r", "-o", "%F_%K %T %Z"});
  if (r.exit_code != 0) {
    *error = trim(r.output);
    return std::nullopt;
  }
  // stderr is in the output too: only lines "DIGITS_DIGITS STATE /PATH" count.
  QueuedTasks tasks;
  std::istringstream lines(r.output);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line);
    std::string id, state, workdir;
    if (!(words >> id >> state)) continue;
    std::getline(words >> std::ws, workdir);  // a path may hold spaces
    const auto sep = id.find('_');
    if (sep == 0 || sep == std::string::npos || sep + 1 == id.size() ||
        id.find_first_not_of("0123456789_") != std::string::npos || workdir.rfind('/', 0) != 0) {
      continue;
    }
    tasks[id] = {state, workdir};
  }
  return tasks;
}

std::string array_of(const std::string& task_id) { return task_id.substr(0, task_id.find('_')); }

// One field of `scontrol -o show job` (e.g. JobState), or "".
std::string field(const std::string& text, const std::string& name) {
  const std::string key = " " + name + "=";
  const auto at = (" " + text).find(key);
  if (at == std::string::npos) return "";
  const auto begin = at + key.size() - 1;
  return text.substr(begin, text.find_first_of(" \n", begin) - begin);
}

struct TaskEnd {
  std::string state;      // COMPLETED, FAILED, CANCELLED, TIMEOUT, OUT_OF_MEMORY, ...; "" if Slurm forgot
  std::string exit_code;  // "code:signal"
  std::string node;       // where it ran, if anywhere
};

// Slurm keeps a finished task for MinJobAge (300 s by default).
TaskEnd task_end(const std::string& task_id) {
  const CommandResult r = run_command({"scontrol", "-o", "show", "job", task_id});
  if (r.exit_code != 0) return {};
  std::string node = field(r.output, "NodeList");
  if (node == "(null)") node.clear();
  return {field(r.output, "JobState"), field(r.output, "ExitCode"), node};
}

// Ended through no fault of its job: its node died, never booted, or the
// task was preempted; or Slurm no longer knows the task at all (its record
// lost with a restarted controller). Running the job again is the remedy;
// a job is deterministic, so a second run gives the same artifact.
bool lost_with_node(const TaskEnd& end) {
  return end.state.empty() || end.state == "NODE_FAIL" || end.state == "BOOT_FAIL" || end.state == "PREEMPTED";
}

// The node the task script says it ran on (the last attempt's, if Slurm
// itself requeued it), or "".
std::string node_in_log(const fs::path& slurm_log) {
  std::ifstream in(slurm_log);
  std::string node;
  const std::string mark = " on node ";
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("pernav task ", 0) != 0) continue;
    const auto at = line.find(mark);
    if (at != std::string::npos) node = line.substr(at + mark.size(), line.find(' ', at + mark.size()) - at - mark.size());
  }
  return node;
}

struct Task {
  const Job* job = nullptr;
  std::string id;  // ARRAYID_INDEX, as squeue and scontrol name it
  fs::path slurm_log, progress_file;
  std::streamoff progress_read = 0;
  bool started = false;
  double completed_at_s = -1;  // when Slurm said COMPLETED but the artifact was not yet visible
  Running view;
};

void read_progress_file(Task& t) {
  std::ifstream in(t.progress_file, std::ios::binary);
  if (!in) return;  // not written yet
  in.seekg(t.progress_read);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  t.progress_read += std::streamoff(bytes.size());
  add_progress(t.view, bytes.data(), bytes.size());
}

// A task that has left the queue: ran if its artifact is complete, failed
// otherwise, with Slurm's word on it; nullopt while the artifact of a task
// Slurm calls COMPLETED may still be on its way through the file system.
// `lost` says whether a failed task was lost with its node (lost_with_node).
std::optional<JobOutcome> outcome_of(Task& t, const ArtifactStore& store, double now_s, bool* lost) {
  *lost = false;
  const Job& job = *t.job;
  std::string problem;
  if (store.check(job, &problem) == ArtifactStore::State::kComplete) {
    double wall_s = 0;
    try {
      wall_s = nlohmann::json::parse(read_file(store.dir(job) / "meta.json")).value("wall_s", 0.0);
    } catch (const std::exception&) {
      // The check just read it; a figure for the summary is not worth failing the job.
    }
    return JobOutcome{job.name, job.stage, Status::kRan, wall_s, ""};
  }
  const TaskEnd end = task_end(t.id);
  if (end.state == "COMPLETED" && (t.completed_at_s < 0 || now_s - t.completed_at_s < kArtifactVisibleWaitS)) {
    if (t.completed_at_s < 0) t.completed_at_s = now_s;
    return std::nullopt;
  }
  *lost = lost_with_node(end);
  std::string why = "slurm task " + t.id + " " +
                    (end.state.empty() ? "ended (its state is no longer known to Slurm)" : end.state) +
                    (*lost && !end.node.empty() ? " on " + end.node : "") +
                    (end.exit_code.empty() ? "" : ", exit code " + end.exit_code);
  if (end.state == "COMPLETED") why += ", but its artifact is incomplete: " + problem;
  // Without a job log the task failed before the job (its setup, the
  // runner's start): the Slurm log's last line says why.
  const bool job_started = fs::exists(store.log_file(job));
  const std::string tail = last_log_line(job_started ? store.log_file(job) : t.slurm_log);
  const std::string msg = why + (job_started ? "; log: " + store.log_file(job).string() : "; the job did not start") +
                          "; slurm log: " + t.slurm_log.string() + (tail.empty() ? "" : "; last line: " + tail);
  return JobOutcome{job.name, job.stage, Status::kFailed, t.started ? seconds_since(t.view.started) : 0.0, msg};
}

class Submitter {
 public:
  Submitter(const ArtifactStore& store, const RunOptions& options)
      : store_(store), options_(options), dir_(fs::absolute(store.run_dir()) / "slurm") {
    fs::create_directories(dir_ / "logs");
    fs::create_directories(dir_ / "progress");
    fs::create_directories(dir_ / "lists");
    script_ = dir_ / "task.sh";
    write_file_atomic(script_, task_script(options.slurm));
    if (fs::exists(arrays_file())) arrays_ = read_file(arrays_file());
  }

  fs::path arrays_file() const { return dir_ / "arrays.txt"; }
  fs::path list_path(const std::string& name) const { return dir_ / "lists" / (name + ".list"); }

  // Every array this folder ever submitted -> its list file ("" when an
  // older runner's line names none): arrays.txt has a line "ID LIST" each.
  std::map<std::string, fs::path> arrays() const {
    std::map<std::string, fs::path> out;
    std::istringstream lines(arrays_);
    for (std::string line; std::getline(lines, line);) {
      std::istringstream words(line);
      std::string id, list;
      if (!(words >> id)) continue;
      std::getline(words >> std::ws, list);
      out[id] = list;
    }
    return out;
  }

  // Submits the jobs (one stage) as one array; returns their tasks.
  std::vector<Task> submit(const std::vector<const Job*>& jobs, const std::string& stage) {
    std::vector<Task> tasks(jobs.size());
    std::string list;
    for (size_t i = 0; i < jobs.size(); ++i) {
      // An earlier attempt's log would speak for a task that fails before its job starts.
      fs::remove(store_.log_file(*jobs[i]));
      tasks[i].job = jobs[i];
      tasks[i].view.job = jobs[i];
      tasks[i].progress_file = dir_ / "progress" / (jobs[i]->key.substr(0, 16) + ".jsonl");
      list += fs::absolute(store_.job_file(*jobs[i])).string() + "\t" +
              fs::absolute(store_.log_file(*jobs[i])).string() + "\t" + tasks[i].progress_file.string() + "\n";
    }
    // Named by content: a list that a queued task has yet to read is never
    // rewritten with other jobs.
    const std::string list_name = common::Sha256().update(list).hex_digest().substr(0, 16);
    const fs::path list_file = list_path(list_name);
    write_file_atomic(list_file, list);

    const SlurmOptions& o = options_.slurm;
    std::string array = "--array=0-" + std::to_string(jobs.size() - 1);
    if (options_.jobs > 0) array += "%" + std::to_string(options_.jobs);
    // --no-requeue: a task lost with its node comes back to the runner, which
    // submits it again at once (Slurm would hold a requeued task for two
    // minutes); --slurm-arg=--requeue, coming after it, gives Slurm's way back.
    std::vector<std::string> argv = {"sbatch", "--parsable", array, "--job-name=pernav-" + stage,
                                     "--no-requeue",
                                     // A runner killed between sbatch and arrays.txt leaves an
                                     // array only the comment ties to its list (list_in_comment).
                                     "--comment=" + list_name,
                                     "--output=" + (dir_ / "logs" / "%A_%a.out").string(),
                                     "--chdir=" + fs::absolute(store_.run_dir()).string(),
                                     "--cpus-per-task=" + std::to_string(o.cpus_per_task)};
    if (!o.partition.empty()) argv.push_back("--partition=" + o.partition);
    if (!o.account.empty()) argv.push_back("--account=" + o.account);
    if (!o.time_limit.empty()) argv.push_back("--time=" + o.time_limit);
    if (!o.mem.empty()) argv.push_back("--mem=" + o.mem);
    argv.insert(argv.end(), o.sbatch_args.begin(), o.sbatch_args.end());
    argv.push_back(script_.string());
    argv.push_back(list_file.string());
    const CommandResult r = run_command(argv);
    // The last line is "ID" or "ID;CLUSTER"; warnings may come before it.
    const std::string out = trim(r.output);
    const std::string last = out.substr(out.rfind('\n') == std::string::npos ? 0 : out.rfind('\n') + 1);
    const std::string id = trim(last.substr(0, last.find(';')));
    if (r.exit_code != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos) {
      std::string cmd;
      for (const std::string& a : argv) cmd += (cmd.empty() ? "" : " ") + a;
      throw std::runtime_error("sbatch failed (exit code " + std::to_string(r.exit_code) + "): " + trim(r.output) +
                               "\n  command: " + cmd);
    }
    arrays_ += id + " " + list_file.string() + "\n";
    write_file_atomic(arrays_file(), arrays_);
    for (size_t i = 0; i < jobs.size(); ++i) {
      tasks[i].id = id + "_" + std::to_string(i);
      tasks[i].slurm_log = dir_ / "logs" / (tasks[i].id + ".out");
    }
    return tasks;
  }

  // scancel of every array this run submitted that still has tasks, then a
  // wait until they have left the queue. Returns the arrays cancelled.
  std::set<std::string> cancel_live(const std::vector<Task>& tasks) const {
    std::set<std::string> live;
    for (const Task& t : tasks) live.insert(array_of(t.id));
    cancel_and_wait(live);
    return live;
  }

  // scancel of these arrays or tasks (ARRAYID or ARRAYID_INDEX), then a wait
  // until none of them is in the queue.
  static void cancel_and_wait(const std::set<std::string>& ids) {
    if (ids.empty()) return;
    std::vector<std::string> argv = {"scancel"};
    argv.insert(argv.end(), ids.begin(), ids.end());
    const CommandResult r = run_command(argv);
    if (r.exit_code != 0) std::fprintf(stderr, "scancel failed: %s\n", trim(r.output).c_str());
    const auto t0 = std::chrono::steady_clock::now();
    std::string error;
    while (seconds_since(t0) < kCancelWaitS) {
      const auto queued = queued_tasks(&error);
      bool any = false;
      if (queued) {
        for (const auto& [task, q] : *queued) any = any || ids.count(task) || ids.count(array_of(task));
        if (!any) break;
      }
      ::poll(nullptr, 0, 250);
    }
  }

 private:
  const ArtifactStore& store_;
  const RunOptions& options_;
  fs::path dir_, script_;
  std::string arrays_;  // arrays.txt: every array ever submitted from this run folder
};

// What an earlier runner of this folder left in the queue (it was killed, or
// interrupted with --slurm-leave-running): the tasks whose jobs this run
// still has to do, which it takes over, and the others, which it cancels.
struct Inherited {
  std::vector<Task> adopted;
  std::set<std::string> cancel;    // task ids
  std::vector<std::string> notes;  // for the run index and the display
};

// The list file a task's sbatch --comment names (every task of an array
// has its array's), or "" when the comment is not a list of this folder's
// (a --slurm-arg=--comment took its place).
fs::path list_in_comment(const std::string& task_id, const Submitter& submitter) {
  const CommandResult r = run_command({"scontrol", "-o", "show", "job", task_id});
  const std::string name = r.exit_code == 0 ? field(r.output, "Comment") : "";
  if (name.size() != 16 || name.find_first_not_of("0123456789abcdef") != std::string::npos) return {};
  const fs::path list = submitter.list_path(name);
  return fs::exists(list) ? list : fs::path();
}

// Fields 0-2 (job file, log, progress file) of line `index` + 1 of a list file.
std::vector<std::string> list_line(const fs::path& list, long index) {
  std::ifstream in(list);
  std::string line;
  for (long i = 0; i <= index && std::getline(in, line);) ++i;
  std::vector<std::string> fields;
  std::istringstream tabs(line);
  for (std::string f; std::getline(tabs, f, '\t');) fields.push_back(f);
  return fields.size() == 3 ? fields : std::vector<std::string>{};
}

bool same_folder(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  return fs::absolute(a).lexically_normal() == fs::absolute(b).lexically_normal() || fs::equivalent(a, b, ec);
}

// Why the task is not adopted, or "" when it is: its job must be one this
// run has still to do (`todo`) and not yet taken from another task.
std::string refusal(const fs::path& list, const std::vector<std::string>& line,
                    const std::map<std::string, const Job*>& todo, const Inherited& so_far) {
  if (list.empty()) return "its array's list file is neither in slurm/arrays.txt nor named by its comment";
  if (line.empty()) return "its line of " + list.string() + " cannot be read";
  const auto job = todo.find(line[0]);
  if (job == todo.end()) return "its job is complete or not in this run's graph";
  for (const Task& t : so_far.adopted) {
    if (t.job == job->second) return "its job is already taken from task " + t.id;
  }
  return "";
}

std::string count_of(int n, const std::string& thing) {
  return std::to_string(n) + " " + thing + (n == 1 ? "" : "s");
}

// The adopted arrays as a person reads them:
// "slurm array 12 (3 tasks: 1 RUNNING, 2 PENDING)", "slurm arrays 12 (...), 14 (1 task: PENDING)".
std::string adopted_text(const std::vector<Task>& adopted, const QueuedTasks& queued) {
  std::map<std::string, std::map<std::string, int>> states;  // array -> state -> tasks
  for (const Task& t : adopted) ++states[array_of(t.id)][queued.at(t.id).state];
  std::string text;
  for (const auto& [array, by_state] : states) {
    int n = 0;
    std::string parts;
    for (const auto& [state, k] : by_state) {
      n += k;
      parts += (parts.empty() ? "" : ", ") + std::to_string(k) + " " + state;
    }
    text += (text.empty() ? "" : ", ") + array + " (" + count_of(n, "task") + ": " + parts + ")";
  }
  return (states.size() == 1 ? "slurm array " : "slurm arrays ") + text;
}

// Adopting rather than cancelling keeps the tasks' places in the queue and
// the work of the running ones (hours, for a paper-scale training): they run
// the same job files this run would submit, and their results arrive through
// the same temporary folder and rename, so nothing is lost and nothing
// half-written can be read. The run folder's lock says no other runner is
// here, so no task of this folder has an owner any more.
Inherited inherit_queued(const std::vector<const Job*>& pending, const ArtifactStore& store,
                         const Submitter& submitter, const QueuedTasks& queued, int earlier_pid) {
  std::map<std::string, const Job*> todo;  // absolute job file -> job
  for (const Job* job : pending) todo[fs::absolute(store.job_file(*job)).string()] = job;
  const std::map<std::string, fs::path> arrays = submitter.arrays();
  const fs::path logs = fs::absolute(store.run_dir()) / "slurm" / "logs";
  Inherited in;
  std::map<std::string, std::vector<std::string>> refused;  // why -> task ids
  std::map<std::string, fs::path> by_comment;  // array -> its list, one scontrol per array
  for (const auto& [id, q] : queued) {
    const auto array = arrays.find(array_of(id));
    if (array == arrays.end() && !same_folder(q.workdir, store.run_dir())) continue;  // another folder's
    if (array == arrays.end() && !by_comment.count(array_of(id)))
      by_comment[array_of(id)] = list_in_comment(id, submitter);
    const fs::path list = array == arrays.end() ? by_comment.at(array_of(id)) : array->second;
    const std::vector<std::string> line =
        list.empty() ? std::vector<std::string>{} : list_line(list, std::stol(id.substr(id.find('_') + 1)));
    const std::string why = refusal(list, line, todo, in);
    if (!why.empty()) {
      refused[why].push_back(id);
      in.cancel.insert(id);
      continue;
    }
    Task t;
    t.job = todo.at(line[0]);
    t.view.job = t.job;
    t.id = id;
    t.slurm_log = logs / (id + ".out");
    t.progress_file = line[2];
    in.adopted.push_back(std::move(t));
  }
  const std::string from = earlier_pid > 0 ? "runner process " + std::to_string(earlier_pid) : "an earlier runner";
  if (!in.adopted.empty()) {
    in.notes.push_back("adopted " + adopted_text(in.adopted, queued) + " from " + from +
                       ", which was killed or interrupted with its tasks queued");
  }
  for (const auto& [why, ids] : refused) {
    std::string list;
    for (const std::string& id : ids) list += (list.empty() ? "" : ", ") + id;
    in.notes.push_back("cancelled slurm tasks " + list + " left by " + from + ": " + why);
  }
  return in;
}

// Leaves the process the way the signal would have without the handler, after
// cancelling (or, when told, leaving) what this run submitted.
[[noreturn]] void die_of_signal(int sig, const Submitter& submitter, const std::vector<Task>& tasks,
                                const RunOptions& options, Display& display) {
  display.clear();
  std::set<std::string> live;
  for (const Task& t : tasks) live.insert(array_of(t.id));
  if (options.slurm.leave_running) {
    std::fprintf(stderr, "interrupted: Slurm arrays %s left in the queue (--slurm-leave-running); the next run adopts them\n",
                 join(live, ", ").c_str());
  } else {
    live = submitter.cancel_live(tasks);
    std::fprintf(stderr, "interrupted: cancelled Slurm arrays %s\n", live.empty() ? "(none)" : join(live, ", ").c_str());
  }
  std::signal(sig, SIG_DFL);
  std::raise(sig);
  std::_Exit(128 + sig);
}

// Every job whose inputs are done goes out now, one array per stage; a job
// whose input failed is skipped.
void submit_ready(std::vector<const Job*>& pending, const Graph& graph, const ArtifactStore& store,
                  const RunOptions& options, Submitter& submitter, Display& display, RunSummary& summary,
                  std::map<std::string, Status>& state, std::vector<Task>& tasks) {
  std::vector<std::string> stages;
  std::map<std::string, std::vector<const Job*>> ready;
  for (auto it = pending.begin(); it != pending.end();) {
    const Job& job = **it;
    const Readiness r = readiness(job, state);
    if (r == Readiness::kWaiting) {
      ++it;
      continue;
    }
    if (r == Readiness::kBlocked) {
      state[job.name] = Status::kSkipped;
      summary.outcomes.push_back({job.name, job.stage, Status::kSkipped, 0.0, "an input failed"});
      display.event("skipped", job, "an input failed");
    } else {
      write_job_file(graph, job, store, options.manifest_dir);
      if (!ready.count(job.stage)) stages.push_back(job.stage);
      ready[job.stage].push_back(&job);
    }
    it = pending.erase(it);
  }
  for (const std::string& stage : stages) {
    const std::vector<const Job*>& jobs = ready[stage];
    for (size_t first = 0; first < jobs.size(); first += kMaxArrayTasks) {
      const std::vector<const Job*> chunk(jobs.begin() + long(first),
                                          jobs.begin() + long(std::min(jobs.size(), first + kMaxArrayTasks)));
      for (Task& t : submitter.submit(chunk, stage)) {
        display.event("queued", *t.job, "slurm " + t.id);
        tasks.push_back(std::move(t));
      }
    }
  }
}

// What the runner does about tasks that left the queue.
struct Retries {
  int allowed = 0;                   // --slurm-retries
  std::map<std::string, int> used;   // job name -> resubmissions so far
  std::vector<const Job*> resubmit;  // lost, to go out again with the next wave
};

// The tasks squeue no longer lists: their outcome from their artifacts; a
// task lost with its node goes back for resubmission while retries last.
void collect_finished(std::vector<Task>& tasks, const QueuedTasks& queued,
                      const ArtifactStore& store, double now_s, Display& display, RunSummary& summary,
                      std::map<std::string, Status>& state, Retries& retries) {
  for (auto it = tasks.begin(); it != tasks.end();) {
    Task& t = *it;
    const Job& job = *t.job;
    if (auto q = queued.find(t.id); q != queued.end()) {
      const std::string& now_state = q->second.state;
      if (now_state == "RUNNING" && !t.started) {
        t.started = true;
        t.view.started = std::chrono::steady_clock::now();
        display.event("started", job, "slurm " + t.id);
      } else if (t.started && (now_state == "PENDING" || now_state.rfind("REQUEUE", 0) == 0)) {
        // Slurm itself requeued it (--slurm-arg=--requeue, or the cluster's
        // preemption): it will start again from the beginning.
        t.started = false;
        t.progress_read = 0;
        t.view = Running{};
        t.view.job = &job;
        display.event("requeued", job, "slurm " + t.id + " is " + now_state + " again (requeued by Slurm)");
      }
      if (t.started) read_progress_file(t);
      ++it;
      continue;
    }
    bool lost = false;
    const std::optional<JobOutcome> outcome = outcome_of(t, store, now_s, &lost);
    if (!outcome) {
      ++it;
      continue;
    }
    if (outcome->status == Status::kFailed && lost && retries.used[job.name] < retries.allowed) {
      const int n = ++retries.used[job.name];
      const std::string why = outcome->message.substr(0, outcome->message.find(';'));
      display.event("resubmitted", job,
                    why + "; submitted again (" + std::to_string(n) + " of " + std::to_string(retries.allowed) +
                        " retries)");
      fs::remove(t.progress_file);
      retries.resubmit.push_back(&job);
      it = tasks.erase(it);
      continue;
    }
    JobOutcome o = *outcome;
    if (o.status == Status::kFailed && lost) {
      o.message += "; lost " + std::to_string(retries.used[job.name] + 1) + " times, not submitted again (--slurm-retries " +
                   std::to_string(retries.allowed) + ")";
    }
    state[job.name] = o.status;
    summary.outcomes.push_back(o);
    if (o.status == Status::kRan) {
      char extra[64];
      std::snprintf(extra, sizeof extra, "%.1f s", o.wall_s);
      const std::string node = node_in_log(t.slurm_log);
      display.event("done", job, extra + (node.empty() ? "" : " on " + node));
      fs::remove(t.progress_file);
    } else {
      display.event("failed", job, o.message);
    }
    it = tasks.erase(it);
  }
}

// Takes over what an earlier runner left queued (inherit_queued): cancels the
// rest and waits until it is gone, then clears the temporary folders of dead
// attempts but not those the adopted tasks are writing. Returns the adopted tasks.
std::vector<Task> take_over_queue(std::vector<const Job*>& pending, const ArtifactStore& store,
                                  const Submitter& submitter, const QueuedTasks& queued, int earlier_pid,
                                  Display& display, RunIndex& index) {
  Inherited in = inherit_queued(pending, store, submitter, queued, earlier_pid);
  for (const std::string& note : in.notes) {
    index.note(note);
    display.note(note);
  }
  Submitter::cancel_and_wait(in.cancel);
  std::set<std::string> being_written;
  for (const Task& t : in.adopted) {
    being_written.insert(store.dir(*t.job).filename().string());
    pending.erase(std::find(pending.begin(), pending.end(), t.job));
    display.event("adopted", *t.job, "slurm " + t.id + " (" + queued.at(t.id).state + ")");
  }
  remove_stale_temporaries(store, being_written);
  return std::move(in.adopted);
}

}  // namespace

RunSummary run_slurm(const Graph& graph, const ArtifactStore& store, const RunOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const int earlier_pid = read_index_header(store.run_dir()).runner_pid;  // before this run's index replaces it
  // The cluster runs every ready job at once: the ETA's slots are the jobs.
  RunIndex index(graph, store, options.index_group);
  Display display(options.output, graph, int(graph.jobs().size()), &index);
  SignalGuard signals;
  std::string error;
  const auto queued_at_start = queued_tasks(&error);
  if (!queued_at_start) throw std::runtime_error("squeue failed: " + error);
  Submitter submitter(store, options);
  fs::create_directories(store.run_dir() / "logs");

  RunSummary summary;
  std::map<std::string, Status> state;  // finished jobs
  std::vector<const Job*> pending = jobs_to_run(graph, store, display, summary, state);
  // submitted, not finished
  std::vector<Task> tasks = take_over_queue(pending, store, submitter, *queued_at_start, earlier_pid, display, index);
  int squeue_failures = 0;
  Retries retries;
  retries.allowed = options.slurm.retries;

  try {
    while (!pending.empty() || !tasks.empty() || !retries.resubmit.empty()) {
      if (g_signal) die_of_signal(g_signal, submitter, tasks, options, display);

      // Lost jobs go out again at once, as an array of their own or with a wave.
      pending.insert(pending.begin(), retries.resubmit.begin(), retries.resubmit.end());
      retries.resubmit.clear();
      submit_ready(pending, graph, store, options, submitter, display, summary, state, tasks);
      if (tasks.empty()) {
        if (!pending.empty()) throw std::logic_error("job graph has jobs that can never start");
        break;
      }

      ::poll(nullptr, 0, int(options.slurm.poll_s * 1000));  // a signal ends it early
      if (g_signal) continue;
      const auto queued = queued_tasks(&error);
      if (!queued) {
        if (++squeue_failures > kSqueueFailuresAllowed) {
          throw std::runtime_error("squeue failed " + std::to_string(squeue_failures) + " times in a row: " + error);
        }
        continue;
      }
      squeue_failures = 0;

      collect_finished(tasks, *queued, store, seconds_since(t0), display, summary, state, retries);
      std::vector<Running> running;
      for (const Task& t : tasks) {
        if (t.started) running.push_back(t.view);
      }
      display.progress(running, state.size());
    }
  } catch (...) {
    // A signal also kills the squeue or sbatch that was running.
    if (g_signal) die_of_signal(g_signal, submitter, tasks, options, display);
    if (!options.slurm.leave_running) submitter.cancel_live(tasks);
    throw;
  }
  display.clear();
  summary.wall_s = seconds_since(t0);
  return summary;
}

void add_backend_options(CLI::App* cmd, RunOptions& options) {
  static const std::map<std::string, Backend> kBackends = {{"local", Backend::kLocal}, {"slurm", Backend::kSlurm}};
  SlurmOptions& s = options.slurm;
  cmd->add_option("--backend", options.backend, "where jobs run: local (default) or slurm (sbatch job arrays)")
      ->transform(CLI::CheckedTransformer(kBackends, CLI::ignore_case));
  cmd->add_option("--slurm-partition", s.partition, "sbatch --partition");
  cmd->add_option("--slurm-account", s.account, "sbatch --account");
  cmd->add_option("--slurm-time", s.time_limit, "time limit per job (sbatch --time), e.g. 2:00:00");
  cmd->add_option("--slurm-cpus", s.cpus_per_task, "CPUs per job (sbatch --cpus-per-task)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--slurm-mem", s.mem, "memory per job (sbatch --mem), e.g. 4G");
  cmd->add_option("--slurm-arg", s.sbatch_args, "one more sbatch argument, e.g. --slurm-arg=--qos=short (repeatable)");
  cmd->add_option("--slurm-setup", s.setup,
                  "a shell line each job runs first, e.g. --slurm-setup 'module load gcc/12' (repeatable)");
  cmd->add_option("--slurm-runner", s.runner_command,
                  "the command that starts the runner on a node (default: this runner's absolute path), "
                  "e.g. 'apptainer exec pernav.sif runner'");
  cmd->add_option("--slurm-poll", s.poll_s, "seconds between squeue calls")->check(CLI::Range(0.1, 3600.0));
  cmd->add_option("--slurm-retries", s.retries,
                  "times a job whose task was lost with its node (NODE_FAIL, BOOT_FAIL, PREEMPTED, forgotten by "
                  "Slurm) is submitted again")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--slurm-leave-running", s.leave_running,
                "on SIGINT/SIGTERM/SIGHUP leave the submitted jobs in the queue instead of scancel");
}

}  // namespace runner
