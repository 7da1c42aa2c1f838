#include "engine/stage.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <unistd.h>

#include "common/hash.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

const StageKind* find_stage(const StageTable& stages, const std::string& name) {
  for (const StageKind& k : stages) {
    if (k.name == name) return &k;
  }
  return nullptr;
}

std::map<std::string, int> stage_versions(const StageTable& stages) {
  std::map<std::string, int> versions;
  for (const StageKind& k : stages) versions[k.name] = k.version;
  return versions;
}

fs::path StageContext::input_of(const std::string& stage) const {
  fs::path found;
  int count = 0;
  for (const auto& [name, dir] : inputs) {
    if (name.rfind(stage + "/", 0) == 0 || name == stage) {
      found = dir;
      ++count;
    }
  }
  if (count != 1) {
    throw std::runtime_error("job " + job.name + " has " + std::to_string(count) + " inputs of stage " + stage +
                             ", expected one");
  }
  return found;
}

void execute_job_file(const fs::path& job_file, const StageTable& stages) {
  const json spec = json::parse(read_file(job_file));
  Job job;
  job.stage = spec.at("stage").get<std::string>();
  job.name = spec.at("name").get<std::string>();
  job.params = spec.at("params");
  job.inputs = spec.at("inputs").get<std::vector<std::string>>();
  job.key = spec.at("key").get<std::string>();
  const StageKind* kind = find_stage(stages, job.stage);
  if (!kind) throw std::runtime_error(job_file.string() + ": unknown stage kind " + job.stage);
  if (spec.at("version").get<int>() != kind->version) {
    throw std::runtime_error(job_file.string() + ": written for version " + spec.at("version").dump() +
                             " of stage " + job.stage + ", this runner has version " +
                             std::to_string(kind->version));
  }

  const fs::path final_dir = spec.at("artifact_dir").get<std::string>();
  const fs::path tmp_dir = final_dir.parent_path() / (".tmp-" + final_dir.filename().string() + "-" +
                                                      std::to_string(::getpid()));
  fs::remove_all(tmp_dir);
  fs::create_directories(tmp_dir);

  Progress progress;
  StageContext ctx{job, tmp_dir, spec.at("manifest_dir").get<std::string>(), {}, progress};
  for (const auto& [name, dir] : spec.at("input_dirs").items()) ctx.inputs[name] = dir.get<std::string>();

  const auto t0 = std::chrono::steady_clock::now();
  kind->run(ctx);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Every file the stage wrote is an output; the content hash covers their
  // names and hashes only, so timings never change it.
  const ArtifactFiles files = hash_artifact_files(tmp_dir);
  json meta = {{"key", job.key},
               {"stage", job.stage},
               {"stage_version", kind->version},
               {"name", job.name},
               {"params", job.params},
               {"inputs", spec.at("input_keys")},
               {"outputs", files.outputs},
               {"content_hash", files.content_hash},
               {"wall_s", wall_s}};
  write_file_atomic(tmp_dir / "meta.json", meta.dump(2) + "\n");

  std::error_code ec;
  fs::rename(tmp_dir, final_dir, ec);
  if (ec) {
    // Another process finished the same job first; its artifact is as good.
    fs::remove_all(tmp_dir);
    if (!fs::exists(final_dir / "meta.json")) throw std::runtime_error("cannot rename " + tmp_dir.string() +
                                                                      " to " + final_dir.string() + ": " +
                                                                      ec.message());
  }
}

}  // namespace runner
