// The run folder's own records beside the artifacts (runner/README.md, "The
// run folder"): RUN/index.json, job name -> key, stage, state, wall time and
// artifact folder, rewritten by the runner as jobs start and finish; and
// RUN/runner.lock, held by the one runner working on the folder. `runner
// status` reads both, so it can tell a job that failed from one whose runner
// was killed under it.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/graph.h"

namespace runner {

enum class JobState { kPending, kRunning, kDone, kReused, kFailed, kSkipped, kDamaged, kInterrupted };
std::string job_state_name(JobState state);  // "pending", "running", ...
JobState job_state_from_name(const std::string& name);  // throws on an unknown name

struct JobRecord {
  std::string name, stage, key;
  JobState state = JobState::kPending;
  double wall_s = 0.0;   // done / reused: the job's own (meta.json); failed: as the runner measured it
  std::string artifact;  // the artifact folder, relative to the run folder
  std::string message;   // why it failed, was skipped or is damaged
  std::string note;      // what befell it on the way, whatever its state: a Slurm task lost with its node
};

// RUN/index.json while a graph runs: every job of the graph, in graph order,
// written to a temporary name and renamed after every change. With a group
// (runner tune: one per candidate, whose graphs share job names), the jobs
// are listed as GROUP/NAME and the other groups' records already in the file
// stay, so the index holds every candidate's jobs.
class RunIndex {
 public:
  // Every job pending; writes the file.
  RunIndex(const Graph& graph, const ArtifactStore& store, const std::string& group = "");
  void set(const Job& job, JobState state, double wall_s = 0.0, const std::string& message = "");
  // The job is pending again after `what` (its task was lost), which its note keeps.
  void lost(const Job& job, const std::string& what);
  // Something that befell the run rather than one job (Slurm arrays a killed
  // runner left, adopted or cancelled); runner status prints it.
  void note(const std::string& what);
  static std::filesystem::path path(const std::filesystem::path& run_dir);

 private:
  void write() const;
  const ArtifactStore& store_;
  std::string group_;
  std::vector<JobRecord> records_;
  std::vector<std::string> groups_;  // per record: its group ("" without one)
  std::map<std::string, size_t> by_name_;
  std::vector<std::string> notes_;
};

// What the run index says beside its jobs: the pid of the runner that wrote
// it last (0 without an index) and the run's notes (RunIndex::note).
struct IndexHeader {
  int runner_pid = 0;
  std::vector<std::string> notes;
};
IndexHeader read_index_header(const std::filesystem::path& run_dir);

// Each job of the graph as a person should see it. The artifact decides done
// and damaged; for a job without one the index decides failed and skipped,
// and a job it shows running is running if a runner holds the folder's lock,
// else interrupted (killed with its runner). Without an index (a folder of an
// older runner) a log without an artifact counts as failed.
std::vector<JobRecord> job_states(const Graph& graph, const ArtifactStore& store);

// Another runner holds the run folder.
class RunFolderBusy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// RUN/runner.lock: an open-file-description record lock (fcntl F_OFD_SETLK)
// on the file, which the kernel drops when the holder dies, kill -9 included.
// So a lock left by a dead runner is never in the way and a reused pid never
// fakes a live one (a pid check would have to guess both), and F_OFD_GETLK
// tells whether it is held without taking it (runner status). Unlike a
// classic fcntl lock it is not dropped when the holder closes some other
// descriptor of the file; like flock(2) it goes with the open file, and as a
// byte-range lock NFS carries it between hosts. The file names the holder (pid, host, command) for the
// refusal message; it is never removed, since unlinking a lock file races
// with the next runner.
class RunLock {
 public:
  // Throws RunFolderBusy naming the other process if one holds the lock.
  RunLock(const std::filesystem::path& run_dir, const std::string& command);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;
  // The pid the file named when this runner found it unlocked: a runner that
  // died holding it (0 if the file was new or released; the destructor empties it).
  int took_over_from() const { return took_over_from_; }
  static std::filesystem::path path(const std::filesystem::path& run_dir);

 private:
  int fd_ = -1;
  int took_over_from_ = 0;
};

// The pid of the process that holds the run folder's lock, if one does.
std::optional<int> lock_holder(const std::filesystem::path& run_dir);

}  // namespace runner
