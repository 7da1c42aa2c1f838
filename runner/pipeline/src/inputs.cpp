// check_job_inputs(): the files the jobs read, tried before any job starts.
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "pipeline/pipeline.h"
#include "plan.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The planned files ({file, sha256, ...}) in a job's parameters: a scene
// reference names its scene, a demonstration's names its scenario.
void collect_refs(const json& j, std::map<std::string, json>& scenes, std::map<std::string, json>& demonstrations) {
  if (j.is_object() && j.contains("file") && j.contains("sha256") && j.at("file").is_string()) {
    const std::string file = j.at("file").get<std::string>();
    if (j.contains("scenario") && j.contains("scene")) demonstrations.emplace(file, j);
    else if (j.contains("name")) scenes.emplace(file, j);
  }
  if (j.is_structured()) {
    for (const json& item : j) collect_refs(item, scenes, demonstrations);
  }
}

// A problem that starts with manifest_dir/FILE (a path through "..") named by
// the file's own path instead.
std::string shown(const std::string& problem, const fs::path& manifest_dir, const std::string& file) {
  const std::string raw = (manifest_dir / file).string();
  if (problem.rfind(raw, 0) != 0) return problem;
  std::error_code ec;
  const fs::path real = fs::weakly_canonical(raw, ec);
  return ec ? problem : real.string() + problem.substr(raw.size());
}

}  // namespace

void check_job_inputs(const Graph& graph, const fs::path& manifest_dir) {
  std::map<std::string, json> scenes, demonstrations;
  for (const Job& job : graph.jobs()) collect_refs(job.params, scenes, demonstrations);
  std::vector<std::string> problems;
  std::set<std::string> bad_scenes;
  for (const auto& [file, ref] : scenes) {
    try {
      load_scene_ref(ref, manifest_dir);
    } catch (const std::exception& e) {
      problems.push_back(shown(e.what(), manifest_dir, file));
      bad_scenes.insert(file);
    }
  }
  for (const auto& [file, ref] : demonstrations) {
    if (bad_scenes.count(ref.at("scene").at("file").get<std::string>())) continue;  // its scene's error says it
    try {
      drive_demonstration(ref, manifest_dir);
    } catch (const std::exception& e) {
      problems.push_back(shown(e.what(), manifest_dir, file));
    }
  }
  if (!problems.empty()) throw ManifestError(problems);
}

}  // namespace runner
