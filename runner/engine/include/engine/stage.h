// Stage kinds: what a job can be. Each kind has a code version (part of
// every job key: bump it when the stage's output changes) and a function that
// fills the job's temporary artifact folder. A stage may read only its job's
// parameters and its inputs' artifacts, never the clock or global state.
// The engine knows no stage: the pipeline hands it a StageTable.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "engine/graph.h"

namespace runner {

// Reports a job's progress to the process that runs it (through the file
// descriptor in PERNAV_PROGRESS_FD), throttled; standalone it prints to stderr.
class Progress {
 public:
  Progress();
  void start(const std::string& unit, int64_t total);  // e.g. "episodes", 40
  void update(int64_t done);
  void finish();

 private:
  void send(int64_t done, bool force);
  int fd_ = -1;
  std::string unit_;
  int64_t total_ = 0;
  int64_t last_sent_ns_ = 0;
};

struct StageContext {
  const Job& job;
  std::filesystem::path out_dir;      // the temporary artifact folder to fill
  std::filesystem::path manifest_dir;  // the manifest's folder; relative paths in params start here
  std::map<std::string, std::filesystem::path> inputs;  // input job name -> artifact folder
  Progress& progress;
  // The artifact folder of the one input of the given stage kind (throws if not exactly one).
  std::filesystem::path input_of(const std::string& stage) const;
};

struct StageKind {
  std::string name;
  int version;
  std::string doc;
  void (*run)(StageContext&);
};

using StageTable = std::vector<StageKind>;

const StageKind* find_stage(const StageTable& stages, const std::string& name);
// Every kind's code version, what a Graph needs for its keys.
std::map<std::string, int> stage_versions(const StageTable& stages);

// Runs one job file (`runner job FILE`) with the kind of the table it names:
// fills a temporary folder, writes meta.json with the hash of every output,
// renames it into place.
void execute_job_file(const std::filesystem::path& job_file, const StageTable& stages);

}  // namespace runner
