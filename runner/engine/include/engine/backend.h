// Running a job graph. Every job is a separate process (`runner job FILE`),
// so the same job files serve the local backend and a cluster backend, and a
// job's result cannot depend on what runs beside it.
#pragma once

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "engine/graph.h"

namespace CLI {
class App;
}

namespace runner {

enum class OutputMode { kAuto, kTty, kPlain, kQuiet, kJson };

enum class Backend { kLocal, kSlurm };

// How the Slurm backend submits its arrays (runner/README.md, "Slurm backend").
// Empty strings leave the cluster's default.
struct SlurmOptions {
  std::string partition, account;
  std::string time_limit;  // sbatch --time, e.g. "2:00:00"
  std::string mem;         // sbatch --mem, e.g. "4G"
  int cpus_per_task = 1;
  std::vector<std::string> sbatch_args;  // passed to sbatch as they are
  std::vector<std::string> setup;        // shell lines a task runs first: module load, a venv
  std::string runner_command;            // how a task starts the runner, e.g. "apptainer exec IMG runner";
                                         // empty: this runner's absolute path
  double poll_s = 5.0;                   // seconds between squeue calls
  bool leave_running = false;            // an interrupted runner leaves its tasks queued (no scancel)
  int retries = 2;                       // times a job whose task was lost with its node is resubmitted
};

struct RunOptions {
  int jobs = 0;  // processes at once; 0 = number of cores (slurm: tasks of an array at once; 0 = no limit)
  OutputMode output = OutputMode::kAuto;
  std::filesystem::path manifest_dir;  // the manifest's folder
  Backend backend = Backend::kLocal;
  SlurmOptions slurm;
  // The graph's group in the run index (RunIndex): runner tune names each
  // candidate's, so the index keeps every candidate's jobs; "" for a run.
  std::string index_group;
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

// Removes temporary artifact folders whose process is gone, except those of
// the artifact folders named in `being_written` (KEY16): Slurm tasks still
// running on other nodes, whose pids mean nothing on this host.
void remove_stale_temporaries(const ArtifactStore& store, const std::set<std::string>& being_written = {});

RunSummary run_local(const Graph& graph, const ArtifactStore& store, const RunOptions& options);

// Submits the jobs to Slurm as job arrays, in waves of ready jobs, from a run
// folder on a file system the nodes share; same results as run_local.
RunSummary run_slurm(const Graph& graph, const ArtifactStore& store, const RunOptions& options);

// The backend options.backend names.
inline RunSummary run_graph(const Graph& graph, const ArtifactStore& store, const RunOptions& options) {
  return options.backend == Backend::kSlurm ? run_slurm(graph, store, options) : run_local(graph, store, options);
}

// --backend and the --slurm-* options, for every command that runs a graph.
void add_backend_options(CLI::App* cmd, RunOptions& options);

void print_summary(const RunSummary& summary, const ArtifactStore& store, OutputMode mode);

}  // namespace runner
