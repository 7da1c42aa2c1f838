// What the backends share while a graph runs: which jobs to run and when a
// job is ready, a running job's progress and the display that shows it
// (terminal redraws, plain lines, JSON), so the local and the Slurm backend
// decide and look the same.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "engine/backend.h"
#include "engine/run_folder.h"

namespace runner {

double seconds_since(std::chrono::steady_clock::time_point t0);
std::string format_duration(double s);

struct Running {
  const Job* job = nullptr;
  pid_t pid = -1;        // local backend: the job's process
  int progress_fd = -1;  // local backend: its progress pipe
  std::string buffer;    // progress bytes not yet a whole line
  std::chrono::steady_clock::time_point started;
  int64_t done = 0, total = 0;
  std::string unit;
  // For the rate: the first progress report after start.
  double rate_t0 = -1;
  int64_t rate_done0 = 0;
};

// Appends progress bytes (JSON lines from Progress) and takes in every whole line.
void add_progress(Running& r, const char* bytes, size_t n);

// The last non-empty line of a job's log, or "" if it cannot be read.
std::string last_log_line(const std::filesystem::path& log);

// The overall ETA from the stages' measured rates. It assumes that a job not
// started yet takes the mean wall time of its stage's jobs that finished in
// this run (jobs of a stage do about the same work), that a running job ends
// at its own rate (or at its stage's mean, if it has reported no rate yet),
// and that the jobs keep `slots` processes busy: the job-seconds left over
// the slots, but never less than the longest single job left. Dependencies
// that leave slots idle make the real time longer. A stage with jobs left and
// none finished cannot be measured and is named instead.
struct StageTimes {
  int waiting = 0;                      // jobs not started yet
  std::vector<double> finished_wall_s;  // its jobs that finished in this run
};
struct RunningTime {
  std::string stage;
  double elapsed_s = 0.0;
  double eta_s = -1.0;  // from the job's own rate; < 0: none yet
};
struct OverallEta {
  double seconds = 0.0;  // over the measured part; < 0 when nothing left is measured
  std::vector<std::string> unmeasured;  // stages with work left and no finished job
};
OverallEta overall_eta(const std::map<std::string, StageTimes>& stages, const std::vector<RunningTime>& running,
                       int slots);
// "about 4:56 left", "at least 1:02 left (vae, train not measured yet)", ...
std::string eta_text(const OverallEta& eta);

// What a person (or a script) sees while a graph runs. Given the graph, it
// also shows the overall ETA; given a run index, it records every event in it.
class Display {
 public:
  Display(OutputMode mode, const Graph& graph, int slots, RunIndex* index);
  OutputMode mode() const { return mode_; }
  void event(const std::string& what, const Job& job, const std::string& extra = "");
  // What befell the run rather than one job (RunIndex::note).
  void note(const std::string& text);
  void progress(const std::vector<Running>& running, size_t finished);
  void clear();

 private:
  void record(const std::string& what, const Job& job, const std::string& extra);
  std::string overall(const std::vector<Running>& running, size_t finished, double t) const;
  OverallEta overall_eta_now(const std::vector<Running>& running) const;
  OutputMode mode_;
  size_t total_;
  size_t drawn_ = 0;
  double last_ = -1e9;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  int slots_ = 1;
  RunIndex* index_ = nullptr;
  std::map<std::string, StageTimes> stages_;
  std::map<std::string, std::chrono::steady_clock::time_point> started_;
};

// Records every complete artifact as reused and removes damaged ones (they are
// rebuilt); returns the jobs to run, in graph order.
std::vector<const Job*> jobs_to_run(const Graph& graph, const ArtifactStore& store, Display& display,
                                    RunSummary& summary, std::map<std::string, JobOutcome::Status>& finished);

enum class Readiness { kReady, kWaiting, kBlocked };
// Ready: every input finished well; blocked: one failed or was skipped.
Readiness readiness(const Job& job, const std::map<std::string, JobOutcome::Status>& finished);

}  // namespace runner
