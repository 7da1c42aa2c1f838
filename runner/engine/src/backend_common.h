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

// What a person (or a script) sees while a graph runs.
class Display {
 public:
  Display(OutputMode mode, size_t total_jobs);
  OutputMode mode() const { return mode_; }
  void event(const std::string& what, const Job& job, const std::string& extra = "");
  void progress(const std::vector<Running>& running, size_t finished);
  void clear();

 private:
  OutputMode mode_;
  size_t total_;
  size_t drawn_ = 0;
  double last_ = -1e9;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// Records every complete artifact as reused and removes damaged ones (they are
// rebuilt); returns the jobs to run, in graph order.
std::vector<const Job*> jobs_to_run(const Graph& graph, const ArtifactStore& store, Display& display,
                                    RunSummary& summary, std::map<std::string, JobOutcome::Status>& finished);

enum class Readiness { kReady, kWaiting, kBlocked };
// Ready: every input finished well; blocked: one failed or was skipped.
Readiness readiness(const Job& job, const std::map<std::string, JobOutcome::Status>& finished);

}  // namespace runner
