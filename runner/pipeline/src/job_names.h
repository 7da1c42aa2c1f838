// The names of the pipeline's jobs, written once: the planner names its jobs
// with these, and tune finds a controller's jobs by them. A name is unique in
// its graph, and `runner golden` compares artifacts by name, so changing one
// is a change of every golden file.
#pragma once

#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace runner::job_names {

// The tag of a camera's field of view, "fov87.0".
inline std::string fov_tag(double fov_deg) { return "fov" + nlohmann::json(fov_deg).dump(); }

// The tag of the jobs that read a scene set besides scenes.use (controllers.NAME.extra_scenes), "scenes_SET".
inline std::string scene_set_tag(const std::string& scene_set) { return "scenes_" + scene_set; }

// A controller's training with seed index i.
inline std::string train(const std::string& controller, int seed_index) {
  return "train/" + controller + "/seed" + std::to_string(seed_index);
}

// A controller's evaluation on random episodes with seed index i.
inline std::string eval(const std::string& controller, int seed_index) {
  return "eval/" + controller + "/seed" + std::to_string(seed_index);
}

// Its scenario evaluation, and with an ablation (empty: none) its scene changed.
inline std::string scenario_eval(const std::string& controller, int seed_index, const std::string& ablation = "") {
  return eval(controller, seed_index) + "/scenarios" + (ablation.empty() ? "" : "/" + ablation);
}

// Its evaluation on random episodes in the held-out scenes of eval.scenes.
inline std::string heldout_eval(const std::string& controller, int seed_index) {
  return eval(controller, seed_index) + "/held_out";
}

// runner tune's analysis of one training seed's evaluations.
inline std::string seed_analysis(int seed_index) { return "analysis/seed" + std::to_string(seed_index); }

// The seed index I of an evaluation job's name (eval/NAME/seedI[/...]): its
// training seed, which the analysis groups by (the jobs' params.seed is the
// master seed they all share).
inline int eval_seed_index(const std::string& job_name) {
  const std::string marker = "/seed";
  for (size_t at = job_name.find(marker); at != std::string::npos; at = job_name.find(marker, at + 1)) {
    const size_t digits = at + marker.size(), end = job_name.find('/', digits);
    const std::string index = job_name.substr(digits, end == std::string::npos ? end : end - digits);
    if (!index.empty() && index.find_first_not_of("0123456789") == std::string::npos) return std::stoi(index);
  }
  throw std::invalid_argument("job '" + job_name + "' has no seedI component");
}

}  // namespace runner::job_names
