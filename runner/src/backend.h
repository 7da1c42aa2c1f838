// Running a job graph. Every job is a separate process (`runner job FILE`),
// so the same job files serve the local backend and a cluster backend, and a
// job's result cannot depend on what runs beside it.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "graph.h"

namespace runner {

enum class OutputMode { kAuto, kTty, kPlain, kQuiet, kJson };

struct RunOptions {
  int jobs = 0;  // processes at once; 0 = number of cores
  OutputMode output = OutputMode::kAuto;
  std::filesystem::path manifest_dir;  // the manifest's folder
};

struct JobOutcome {
  enum class Status { kReused, kRan, kFailed, kSkipped };
  std::string name;
  std::string stage;
  Status status;
  double wall_s = 0.0;
  std::string message;  // why it failed or was skipped, with the log's path
};

struct RunSummary {
  std::vector<JobOutcome> outcomes;
  double wall_s = 0.0;
  int count(JobOutcome::Status s) const;
  bool ok() const { return count(JobOutcome::Status::kFailed) + count(JobOutcome::Status::kSkipped) == 0; }
};

// Writes the job file a backend hands to `runner job`.
std::filesystem::path write_job_file(const Graph& graph, const Job& job, const ArtifactStore& store,
                                     const std::filesystem::path& manifest_dir);

// Removes temporary artifact folders whose process is gone.
void remove_stale_temporaries(const ArtifactStore& store);

RunSummary run_local(const Graph& graph, const ArtifactStore& store, const RunOptions& options);

void print_summary(const RunSummary& summary, const ArtifactStore& store, OutputMode mode);

}  // namespace runner
