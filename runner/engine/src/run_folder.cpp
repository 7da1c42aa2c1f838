// The run index and the run folder's lock (engine/run_folder.h).
#include "engine/run_folder.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <nlohmann/json.hpp>

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

namespace {
const std::vector<std::pair<JobState, const char*>> kStateNames = {
    {JobState::kPending, "pending"}, {JobState::kRunning, "running"}, {JobState::kDone, "done"},
    {JobState::kReused, "reused"},   {JobState::kFailed, "failed"},   {JobState::kSkipped, "skipped"},
    {JobState::kDamaged, "damaged"}, {JobState::kInterrupted, "interrupted"}};

double meta_wall_s(const fs::path& artifact_dir) {
  try {
    return json::parse(read_file(artifact_dir / "meta.json")).value("wall_s", 0.0);
  } catch (const std::exception&) {
    return 0.0;
  }
}
}  // namespace

std::string job_state_name(JobState state) {
  for (const auto& [s, name] : kStateNames) {
    if (s == state) return name;
  }
  return "?";
}

JobState job_state_from_name(const std::string& name) {
  for (const auto& [s, n] : kStateNames) {
    if (name == n) return s;
  }
  throw std::runtime_error("unknown job state '" + name + "'");
}

fs::path RunIndex::path(const fs::path& run_dir) { return run_dir / "index.json"; }

namespace {
// An earlier index's records of groups other than `group`, as they stand in
// the file; none when the file is missing or is not an index.
void keep_other_groups(const fs::path& file, const std::string& group, std::vector<JobRecord>& records,
                       std::vector<std::string>& groups) {
  if (!fs::exists(file)) return;
  const json index = json::parse(read_file(file), nullptr, false);
  if (!index.is_object() || !index.contains("jobs") || !index["jobs"].is_object()) return;
  for (const auto& [name, j] : index["jobs"].items()) {
    const std::string g = j.value("group", std::string());
    if (g.empty() || g == group) continue;
    JobRecord r;
    r.name = name;
    r.stage = j.value("stage", std::string());
    r.key = j.value("key", std::string());
    r.state = job_state_from_name(j.value("state", std::string("pending")));
    r.wall_s = j.value("wall_s", 0.0);
    r.artifact = j.value("artifact", std::string());
    r.message = j.value("message", std::string());
    r.note = j.value("note", std::string());
    records.push_back(std::move(r));
    groups.push_back(g);
  }
}
}  // namespace

RunIndex::RunIndex(const Graph& graph, const ArtifactStore& store, const std::string& group)
    : store_(store), group_(group) {
  if (!group_.empty()) keep_other_groups(path(store.run_dir()), group_, records_, groups_);
  for (const Job& job : graph.jobs()) {
    by_name_[job.name] = records_.size();
    records_.push_back({group_.empty() ? job.name : group_ + "/" + job.name, job.stage, job.key, JobState::kPending,
                        0.0, fs::relative(store.dir(job), store.run_dir()).string(), ""});
    groups_.push_back(group_);
  }
  write();
}

void RunIndex::note(const std::string& what) {
  notes_.push_back(what);
  write();
}

void RunIndex::set(const Job& job, JobState state, double wall_s, const std::string& message) {
  const auto it = by_name_.find(job.name);
  if (it == by_name_.end()) return;  // not a job of this graph
  JobRecord& r = records_[it->second];
  r.state = state;
  r.wall_s = (state == JobState::kDone || state == JobState::kReused) ? meta_wall_s(store_.dir(job)) : wall_s;
  r.message = message;
  write();
}

void RunIndex::lost(const Job& job, const std::string& what) {
  const auto it = by_name_.find(job.name);
  if (it == by_name_.end()) return;
  JobRecord& r = records_[it->second];
  r.state = JobState::kPending;
  r.wall_s = 0.0;
  r.message.clear();
  r.note += (r.note.empty() ? "" : "; ") + what;
  write();
}

void RunIndex::write() const {
  ordered_json jobs = ordered_json::object();
  for (size_t i = 0; i < records_.size(); ++i) {
    const JobRecord& r = records_[i];
    ordered_json j = {{"key", r.key}, {"stage", r.stage}, {"state", job_state_name(r.state)},
                      {"wall_s", r.wall_s}, {"artifact", r.artifact}};
    if (!r.message.empty()) j["message"] = r.message;
    if (!r.note.empty()) j["note"] = r.note;
    if (!groups_[i].empty()) j["group"] = groups_[i];
    jobs[r.name] = j;
  }
  ordered_json index = {{"runner_pid", ::getpid()}};
  if (!notes_.empty()) index["notes"] = notes_;
  index["jobs"] = jobs;
  write_file_atomic(path(store_.run_dir()), index.dump(1) + "\n");
}

IndexHeader read_index_header(const fs::path& run_dir) {
  IndexHeader h;
  const fs::path file = RunIndex::path(run_dir);
  if (!fs::exists(file)) return h;
  const json index = json::parse(read_file(file), nullptr, false);
  if (!index.is_object()) throw std::runtime_error(file.string() + ": not a run index (not a JSON object)");
  if (index.contains("runner_pid") && index["runner_pid"].is_number_integer()) h.runner_pid = index["runner_pid"];
  if (index.contains("notes") && index["notes"].is_array()) {
    for (const json& n : index["notes"]) {
      if (n.is_string()) h.notes.push_back(n.get<std::string>());
    }
  }
  return h;
}

namespace {

// The index's record of every job, or an empty map when there is none.
std::map<std::string, JobRecord> read_index(const fs::path& run_dir) {
  std::map<std::string, JobRecord> out;
  const fs::path file = RunIndex::path(run_dir);
  if (!fs::exists(file)) return out;
  try {
    const json index = json::parse(read_file(file));  // kept: items() refers into it
    for (const auto& [name, j] : index.at("jobs").items()) {
      JobRecord r;
      r.name = name;
      r.key = j.at("key").get<std::string>();
      r.state = job_state_from_name(j.at("state").get<std::string>());
      r.wall_s = j.value("wall_s", 0.0);
      r.message = j.value("message", std::string());
      r.note = j.value("note", std::string());
      out[name] = r;
    }
  } catch (const std::exception& e) {
    throw std::runtime_error(file.string() + ": not a run index: " + e.what());
  }
  return out;
}

// A job without a complete artifact, as the index (of the same key) saw it last.
JobState missing_state(const JobRecord* seen, bool runner_alive, bool has_log, bool has_index) {
  if (!has_index) return has_log ? JobState::kFailed : JobState::kPending;
  if (!seen) return JobState::kPending;
  switch (seen->state) {
    case JobState::kFailed: return JobState::kFailed;
    case JobState::kSkipped: return JobState::kSkipped;
    case JobState::kRunning: return runner_alive ? JobState::kRunning : JobState::kInterrupted;
    default: return JobState::kPending;
  }
}

}  // namespace

std::vector<JobRecord> job_states(const Graph& graph, const ArtifactStore& store) {
  const std::map<std::string, JobRecord> index = read_index(store.run_dir());
  const bool runner_alive = lock_holder(store.run_dir()).has_value();
  std::vector<JobRecord> out;
  for (const Job& job : graph.jobs()) {
    JobRecord r{job.name, job.stage, job.key, JobState::kPending, 0.0,
                fs::relative(store.dir(job), store.run_dir()).string(), ""};
    const auto seen = index.find(job.name);
    const JobRecord* same_key = seen != index.end() && seen->second.key == job.key ? &seen->second : nullptr;
    if (same_key) r.note = same_key->note;
    switch (store.check(job, &r.message)) {
      case ArtifactStore::State::kComplete:
        r.state = JobState::kDone;
        r.wall_s = meta_wall_s(store.dir(job));
        break;
      case ArtifactStore::State::kDamaged: r.state = JobState::kDamaged; break;
      case ArtifactStore::State::kMissing:
        r.state = missing_state(same_key, runner_alive, fs::exists(store.log_file(job)), !index.empty());
        if (same_key) {
          r.wall_s = same_key->wall_s;
          r.message = same_key->message;
        }
        break;
    }
    out.push_back(std::move(r));
  }
  return out;
}

fs::path RunLock::path(const fs::path& run_dir) { return run_dir / "runner.lock"; }

namespace {

struct flock whole_file(short type) {
  struct flock l;
  std::memset(&l, 0, sizeof l);
  l.l_type = type;
  l.l_whence = SEEK_SET;
  l.l_start = 0;
  l.l_len = 0;  // to the end, however long the file grows
  return l;
}

// What the lock file says about its last holder (read through `fd`: closing
// another descriptor of the file would drop this process's lock).
json lock_content(int fd) {
  std::string text;
  char buf[512];
  ssize_t n;
  off_t at = 0;
  while ((n = ::pread(fd, buf, sizeof buf, at)) > 0) {
    text.append(buf, size_t(n));
    at += n;
  }
  const json j = json::parse(text, nullptr, false);
  return j.is_object() ? j : json::object();
}

std::string host_name() {
  char host[256] = {};
  ::gethostname(host, sizeof host - 1);
  return host;
}

}  // namespace

RunLock::RunLock(const fs::path& run_dir, const std::string& command) {
  fs::create_directories(run_dir);
  const fs::path file = path(run_dir);
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error("cannot open " + file.string() + ": " + std::strerror(errno));
  struct flock l = whole_file(F_WRLCK);
  if (::fcntl(fd_, F_OFD_SETLK, &l) != 0) {
    const int err = errno;
    const json holder = lock_content(fd_);
    ::close(fd_);
    fd_ = -1;
    if (err != EACCES && err != EAGAIN) {
      throw std::runtime_error("cannot lock " + file.string() + ": " + std::strerror(err));
    }
    const std::string pid = holder.contains("pid") ? holder["pid"].dump() : "(not named yet)";
    throw RunFolderBusy("run folder " + run_dir.string() + " is in use by another runner: process " + pid +
                        (holder.contains("host") ? " on " + holder["host"].get<std::string>() : "") +
                        (holder.contains("command") ? " (runner " + holder["command"].get<std::string>() + ")" : "") +
                        "; wait for it to end or stop it (lock " + file.string() + ")");
  }
  const json previous = lock_content(fd_);
  took_over_from_ = previous.value("pid", 0);
  const std::string text = json({{"pid", ::getpid()}, {"host", host_name()}, {"command", command}}).dump() + "\n";
  // The holder writes its own name in place: the lock is the file's, so the
  // file cannot be replaced by a rename.
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, text.data(), text.size(), 0) != ssize_t(text.size())) {
    throw std::runtime_error("cannot write " + file.string() + ": " + std::strerror(errno));
  }
}

RunLock::~RunLock() {
  if (fd_ < 0) return;
  // An empty file: released on purpose. A file that still names its holder
  // once nobody holds it: the holder died (kill -9, a crash).
  if (::ftruncate(fd_, 0) != 0) {
    // The lock goes with the descriptor anyway; the next runner only reports a takeover.
  }
  ::close(fd_);
}

std::optional<int> lock_holder(const fs::path& run_dir) {
  const int fd = ::open(RunLock::path(run_dir).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  struct flock probe = whole_file(F_WRLCK);
  const bool held = ::fcntl(fd, F_OFD_GETLK, &probe) == 0 && probe.l_type != F_UNLCK;
  const int pid = lock_content(fd).value("pid", 0);
  ::close(fd);
  if (!held) return std::nullopt;
  return pid;
}

}  // namespace runner
