#include "plan.h"

#include <algorithm>
#include <map>
#include <stdexcept>

#include "common/rng.h"
#include "demos/demos.h"
#include "job_names.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
fs::path scene_file(const Manifest& m, const std::string& name) {
  return fs::path(m.get<std::string>("scenes.dir")) / (name + ".toml");
}
std::string no_scene_file(const Manifest& m, const fs::path& file) {
  const ManifestValue& v = m.values().at("scenes.use");
  return v.file + (v.line ? ":" + std::to_string(v.line) : "") + ": scenes.use: no scene file " + file.lexically_normal().string();
}
}  // namespace

void missing_scenes(const Manifest& m, std::vector<std::string>& problems) {
  // Alone, or for the default scene list, planning reports it (scene_ref), at the same line.
  if (problems.empty() || !m.has("scenes.use") || !m.has("scenes.dir")) return;
  if (m.values().at("scenes.use").file == "default") return;
  // A scenes.dir that failed validation left its default here, which may not exist: its own error says it.
  if (!fs::is_directory(m.dir() / m.get<std::string>("scenes.dir"))) return;
  for (const std::string& name : m.get<std::vector<std::string>>("scenes.use")) {
    const fs::path file = m.dir() / scene_file(m, name);
    if (!fs::is_regular_file(file)) problems.push_back(no_scene_file(m, file));
  }
}

json scene_ref(const Manifest& m, const std::string& name) {
  const fs::path rel = scene_file(m, name);
  const fs::path file = m.dir() / rel;
  if (!fs::is_regular_file(file)) throw ManifestError({no_scene_file(m, file)});
  return {{"name", name}, {"file", rel.lexically_normal().string()}, {"sha256", sha256_file(file)}};
}

fs::path planned_file(const json& ref, const fs::path& manifest_dir) {
  const fs::path file = manifest_dir / ref.at("file").get<std::string>();
  if (sha256_file(file) != ref.at("sha256").get<std::string>()) {
    throw std::runtime_error(file.string() + ": file changed since the job was planned (its hash is in the job key)");
  }
  return file;
}

world2d::Scene load_scene_ref(const json& ref, const fs::path& manifest_dir) {
  return world2d::load_scene(planned_file(ref, manifest_dir).string());
}

DrivenFile drive_demonstration(const json& ref, const fs::path& manifest_dir) {
  DrivenFile d;
  d.file = planned_file(ref, manifest_dir);
  d.demo = demos::load_demonstration(d.file.string());
  d.scene = load_scene_ref(ref.at("scene"), manifest_dir);
  d.driven = demos::drive(d.demo, d.scene);
  demos::check(d.demo, d.driven, d.scene);
  return d;
}

json demonstration_refs(const Manifest& m, const std::vector<std::string>& wanted, const std::string& key) {
  json refs = json::array();
  if (m.get<std::string>("demos.index").empty()) return refs;
  const fs::path index = m.path("demos.index");
  std::vector<demos::Scenario> scenarios;
  try {
    scenarios = demos::load_index(index.string());
  } catch (const std::exception& e) {
    throw ManifestError({m.file().string() + ": demos.index: " + e.what()});
  }
  for (const std::string& w : wanted) {
    if (std::none_of(scenarios.begin(), scenarios.end(), [&](const auto& s) { return s.name == w; })) {
      const auto& v = m.values().at(key);
      throw ManifestError({v.file + ":" + std::to_string(v.line) + ": " + key + ": no scenario named '" + w +
                           "' in " + index.string()});
    }
  }
  for (const demos::Scenario& sc : scenarios) {
    if (!wanted.empty() && std::find(wanted.begin(), wanted.end(), sc.name) == wanted.end()) continue;
    for (const std::string& f : sc.files) {
      const fs::path file = index.parent_path() / f;
      refs.push_back({{"file", fs::relative(file, m.dir()).lexically_normal().string()},
                      {"sha256", sha256_file(file)},
                      {"scenario", sc.name},
                      {"scene", scene_ref(m, sc.scene)}});
    }
  }
  return refs;
}

Planner::Planner(const Manifest& manifest, Graph& graph)
    : m(manifest),
      g(graph),
      seed(m.get<int64_t>("run.seed")),
      scenes(m.get<std::vector<std::string>>("scenes.use")),
      controllers(m.tables("controllers")),
      sim_fov(m.get<double>("sim.camera_hfov_deg")),
      fovs({sim_fov}),
      scene_refs(json::array()) {
  for (const std::string& name : controllers) {
    if (std::find(fovs.begin(), fovs.end(), own_fov(name)) == fovs.end()) fovs.push_back(own_fov(name));
  }
  for (const std::string& scene : scenes) scene_refs.push_back(scene_ref(m, scene));
}

double Planner::own_fov(const std::string& controller) const {
  const double f = m.get<double>("controllers." + controller + ".camera_hfov_deg");
  return f > 0 ? f : sim_fov;
}

bool Planner::predicts(const std::string& controller) const {
  return m.get<bool>("controllers." + controller + ".predictor");
}

std::string Planner::trained_as(const std::string& controller) const {
  const std::string trained = m.get<std::string>("controllers." + controller + ".train_as");
  return trained.empty() ? controller : trained;
}

std::vector<std::string> Planner::state_inputs(const std::string& trained) const {
  std::vector<std::string> inputs = {vae_jobs.at(own_fov(trained))};
  if (predicts(trained)) inputs.push_back(predictor_jobs.at(own_fov(trained)));
  return inputs;
}

json Planner::nav_params(const std::string& name, const std::string& trained, uint64_t job_seed) const {
  const std::string c = "controllers." + trained + ".";
  json p = {{"seed", job_seed},
            {"controller", trained},
            {"scenes", scene_refs},
            {"goal_distance", m.get<bool>(c + "goal_distance")},
            {"human_detection", m.get<bool>("controllers." + name + ".human_detection")},
            {"latent", m.get<int>("vae.latent")},
            {"camera_hfov_deg", own_fov(trained)},
            {"max_steps", m.get<int>("train.max_steps")},
            {"reward", training_reward()}};
  if (predicts(trained)) p["predictor"] = true;  // only then: S-VAE job keys stay as they were
  return p;
}

json Planner::training_reward() const {
  return {{"collision", m.get<double>("reward.collision")},
          {"goal", m.get<double>("reward.goal")},
          {"timeout", m.get<double>("reward.timeout")},
          {"demonstration_state_bonus", 0.0}};
}

std::string Planner::demos_job(const std::string& controller) const {
  const double fov = own_fov(controller);
  return std::string("demos/") +
         (m.get<bool>("controllers." + controller + ".goal_distance") ? "with_goal_distance" : "without_goal_distance") +
         (fov == sim_fov ? "" : "/" + job_names::fov_tag(fov)) + (predicts(controller) ? "/predicted_pose" : "");
}

ManifestError Planner::error_at(const std::string& key, const std::string& problem) const {
  const auto& v = m.values().at(key);
  return ManifestError({v.file + ":" + std::to_string(v.line) + ": " + key + ": " + problem});
}

Graph plan(const Manifest& m) {
  Graph g(stage_versions(stage_table()));
  Planner p(m, g);
  // The stages of one camera (datactl, sim, vae, predictor), camera by camera.
  for (double fov : p.fovs) {
    for (const PipelineStage& stage : pipeline_stages()) {
      if (stage.plan_per_camera) stage.plan_per_camera(p, fov);
    }
  }
  p.demo_files = demonstration_refs(m, m.get<std::vector<std::string>>("demos.use"), "demos.use");
  // Every demonstration's scene must be one the run loads.
  for (const json& d : p.demo_files) {
    const std::string scene = d.at("scene").at("name").get<std::string>();
    if (std::find(p.scenes.begin(), p.scenes.end(), scene) == p.scenes.end()) {
      throw ManifestError({m.file().string() + ": scenes.use: the demonstration " + d.at("file").get<std::string>() +
                           " is in scene '" + scene + "', which scenes.use does not list"});
    }
  }
  // The stages over every camera (demos, train, eval, analysis).
  for (const PipelineStage& stage : pipeline_stages()) {
    if (stage.plan) stage.plan(p);
  }
  return g;
}

}  // namespace runner
