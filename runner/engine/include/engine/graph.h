// Jobs, their content keys and the artifact store (runner/README.md, "How a run works").
// A job is one stage instance; its key hashes everything that can change its
// result: the stage kind and code version, its parameters, and the keys of
// its inputs. Its artifact is a folder named by that key, written under a
// temporary name and renamed when complete, so a folder that exists is whole.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace runner {

struct Job {
  std::string stage;                // stage kind, e.g. "sim"
  std::string name;                 // unique in its graph, e.g. "sim/living_room/mode1"
  nlohmann::json params;            // everything that affects the result
  std::vector<std::string> inputs;  // names of the jobs it reads
  std::string key;                  // hex SHA-256, set by Graph::add
  int version = 0;                  // the stage kind's code version, set by Graph::add
};

// Jobs in dependency order: every job comes after its inputs.
class Graph {
 public:
  // The code version of every stage kind a job may be: part of each key.
  explicit Graph(std::map<std::string, int> stage_versions);
  // Computes the key; throws if the name repeats or an input is unknown.
  const Job& add(Job job);
  const std::vector<Job>& jobs() const { return jobs_; }
  const Job& at(const std::string& name) const;
  const Job* find(const std::string& name) const;
  // The targets and every job they read, directly or not, in this graph's
  // order and with the same keys: what a run of only those targets needs.
  // Throws std::out_of_range on an unknown name.
  Graph needed_by(const std::vector<std::string>& targets) const;

 private:
  std::map<std::string, int> stage_versions_;
  std::vector<Job> jobs_;
  std::map<std::string, size_t> by_name_;
};

// Where a run keeps its artifacts: RUN/artifacts/<stage>/<key prefix>/.
class ArtifactStore {
 public:
  explicit ArtifactStore(std::filesystem::path run_dir);
  const std::filesystem::path& run_dir() const { return run_dir_; }
  std::filesystem::path dir(const Job& job) const;
  std::filesystem::path job_file(const Job& job) const;
  std::filesystem::path log_file(const Job& job) const;

  enum class State { kMissing, kComplete, kDamaged };
  // Complete: meta.json names this key and every output file has its hash.
  // `problem` receives what is wrong with a damaged one.
  State check(const Job& job, std::string* problem = nullptr) const;
  // The content hash over the output files (not the timings), from meta.json.
  std::string content_hash(const Job& job) const;

 private:
  std::filesystem::path run_dir_;
};

// Writes text to path through a temporary file and a rename.
void write_file_atomic(const std::filesystem::path& path, const std::string& text);
std::string read_file(const std::filesystem::path& path);
std::string sha256_file(const std::filesystem::path& path);

// An artifact folder's files (every regular file but meta.json, relative
// path -> sha256) and the content hash over their names and hashes, as the
// job wrote them into meta.json; `runner golden` recomputes it from the files.
struct ArtifactFiles {
  nlohmann::json outputs = nlohmann::json::object();
  std::string content_hash;
};
ArtifactFiles hash_artifact_files(const std::filesystem::path& dir);

}  // namespace runner
