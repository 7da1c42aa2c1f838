// runner status's report: the counts per stage, with --jobs a line per job,
// and an exit code that is not 0 when something needs a person.
#include <cstdio>
#include <map>
#include <memory>

#include "commands.h"
#include "status.h"
#include "engine/run_folder.h"

namespace runner {

namespace {

struct Counts {
  int done = 0, pending = 0, failed = 0, damaged = 0, interrupted = 0, running = 0;
};

void count(Counts& c, JobState s) {
  switch (s) {
    case JobState::kDone:
    case JobState::kReused: ++c.done; break;
    case JobState::kFailed: ++c.failed; break;
    case JobState::kDamaged: ++c.damaged; break;
    case JobState::kInterrupted: ++c.interrupted; break;
    case JobState::kRunning: ++c.running; break;
    case JobState::kPending:
    case JobState::kSkipped: ++c.pending; break;
  }
}

void print_job_lines(const std::vector<JobRecord>& records) {
  size_t width = 4;
  for (const JobRecord& r : records) width = std::max(width, r.name.size());
  std::printf("%-*s  %-10s %-11s %9s  %-16s  %s\n", int(width), "job", "stage", "state", "wall", "key", "artifact");
  for (const JobRecord& r : records) {
    char wall[32] = "-";
    if (r.wall_s > 0) std::snprintf(wall, sizeof wall, "%.1f s", r.wall_s);
    std::printf("%-*s  %-10s %-11s %9s  %-16s  %s\n", int(width), r.name.c_str(), r.stage.c_str(),
                job_state_name(r.state).c_str(), wall, r.key.substr(0, 16).c_str(), r.artifact.c_str());
    if (r.state == JobState::kFailed || r.state == JobState::kDamaged) {
      std::printf("%*s  %s\n", int(width), "", r.message.c_str());
    }
    if (!r.note.empty()) std::printf("%*s  lost on the way: %s\n", int(width), "", r.note.c_str());
  }
}

}  // namespace

int print_status(const Graph& graph, const ArtifactStore& store, bool jobs) {
  const std::vector<JobRecord> records = job_states(graph, store);
  std::map<std::string, Counts> per_stage;
  std::vector<std::string> order;
  Counts all;
  int lost = 0;
  for (const JobRecord& r : records) {
    lost += !r.note.empty();
    if (!per_stage.count(r.stage)) order.push_back(r.stage);
    count(per_stage[r.stage], r.state);
    count(all, r.state);
  }
  if (jobs) {
    print_job_lines(records);
  } else {
    std::printf("%-14s %6s %8s %8s %8s %12s %8s\n", "stage", "done", "pending", "failed", "damaged", "interrupted",
                "running");
    for (const std::string& s : order) {
      const Counts& c = per_stage[s];
      std::printf("%-14s %6d %8d %8d %8d %12d %8d\n", s.c_str(), c.done, c.pending, c.failed, c.damaged,
                  c.interrupted, c.running);
    }
  }
  std::printf("run folder: %s\n", store.run_dir().c_str());
  for (const std::string& note : read_index_header(store.run_dir()).notes) std::printf("note: %s\n", note.c_str());
  if (const auto pid = lock_holder(store.run_dir())) {
    std::printf("runner process %d is working on this folder\n", *pid);
  }
  if (all.interrupted) {
    std::printf("%d jobs interrupted: their runner stopped while they ran (kill -9, a crash, a lost node); "
                "run the manifest again to redo them\n", all.interrupted);
  }
  if (lost) {
    std::printf("%d jobs had their Slurm task lost (a node failed, or Slurm requeued it) and were run again%s\n",
                lost, jobs ? "" : " (runner status --jobs says which)");
  }
  if (all.failed || all.damaged) {
    std::printf("%d failed, %d damaged%s\n", all.failed, all.damaged,
                jobs ? "" : " (runner status --jobs names them)");
  }
  return all.failed || all.damaged || all.interrupted ? 1 : 0;
}

void lock_run_folder(const std::filesystem::path& run_dir, const std::string& command) {
  // A static: std::exit (a failed run's exit code) still releases it cleanly.
  static std::unique_ptr<RunLock> held;
  held = std::make_unique<RunLock>(run_dir, command);
  if (held->took_over_from()) {
    std::fprintf(stderr, "%s: runner process %d died holding it (not running any more); taking it over\n",
                 RunLock::path(run_dir).c_str(), held->took_over_from());
  }
}

}  // namespace runner
