#include "plan.h"

#include <algorithm>
#include <stdexcept>

#include "common/rng.h"
#include "demos/demos.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A scene enters a job by name, path (relative to the manifest) and content hash.
json scene_ref(const Manifest& m, const std::string& name) {
  const fs::path rel = fs::path(m.get<std::string>("scenes.dir")) / (name + ".toml");
  const fs::path file = m.dir() / rel;
  if (!fs::is_regular_file(file)) {
    throw ManifestError({m.file().string() + ": scenes.use: no scene file " + file.string()});
  }
  return {{"name", name}, {"file", rel.lexically_normal().string()}, {"sha256", sha256_file(file)}};
}

// The reward terms (paper Sec. III-D) as the episodes of each kind see them.
json training_reward(const Manifest& m) {
  return {{"collision", m.get<double>("reward.collision")},
          {"goal", m.get<double>("reward.goal")},
          {"timeout", m.get<double>("reward.timeout")},
          {"demonstration_state_bonus", 0.0}};
}
json demonstration_reward(const Manifest& m) {
  return {{"collision", m.get<double>("reward.collision")},
          {"goal", m.get<double>("reward.goal_demonstration")},
          {"timeout", m.get<double>("reward.timeout")},
          {"demonstration_state_bonus", m.get<double>("reward.demonstration_state_bonus")}};
}

}  // namespace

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

Graph plan(const Manifest& m) {
  Graph g;
  const int64_t seed = m.get<int64_t>("run.seed");
  const auto scenes = m.get<std::vector<std::string>>("scenes.use");
  std::vector<std::string> sim_jobs;
  std::string vae_job;

  if (m.get<int>("sim.episodes") > 0) {
    for (const std::string& scene : scenes) {
      for (int mode : m.get<std::vector<int>>("sim.human_modes")) {
        Job job;
        job.stage = "sim";
        job.name = "sim/" + scene + "/mode" + std::to_string(mode);
        job.params = {{"seed", seed},
                      {"scene", scene_ref(m, scene)},
                      {"human_mode", mode},
                      {"episodes", m.get<int>("sim.episodes")},
                      {"max_steps", m.get<int>("sim.max_steps")},
                      {"camera_hfov_deg", m.get<double>("sim.camera_hfov_deg")},
                      {"depth_every", m.get<int>("sim.depth_every")},
                      {"dataset_every", m.get<int>("sim.dataset_every")}};
        sim_jobs.push_back(g.add(std::move(job)).name);
      }
    }
  }
  if (m.get<int>("vae.steps") > 0) {
    if (sim_jobs.empty() || m.get<int>("sim.dataset_every") == 0) {
      throw ManifestError({m.file().string() + ": vae.steps: the vae stage needs sim episodes with a dataset "
                           "(sim.episodes > 0 and sim.dataset_every > 0)"});
    }
    Job job;
    job.stage = "vae";
    job.name = "vae/fov" + json(m.get<double>("sim.camera_hfov_deg")).dump();
    job.params = m.subtree("vae");
    job.params["seed"] = seed;
    job.inputs = sim_jobs;
    vae_job = g.add(std::move(job)).name;
  }

  // Controllers: one training per controller and seed (unless it evaluates
  // another's training), one evaluation per controller and seed.
  const auto controllers = m.tables("controllers");
  if (!controllers.empty() && vae_job.empty()) {
    throw ManifestError({m.file().string() + ": controllers: controllers need the vae stage (vae.steps > 0)"});
  }
  json scene_refs = json::array();
  for (const std::string& scene : scenes) scene_refs.push_back(scene_ref(m, scene));
  auto nav_params = [&](const std::string& name, const std::string& trained, uint64_t job_seed) {
    const std::string c = "controllers." + trained + ".";
    return json{{"seed", job_seed},
                {"controller", trained},
                {"scenes", scene_refs},
                {"goal_distance", m.get<bool>(c + "goal_distance")},
                {"human_detection", m.get<bool>("controllers." + name + ".human_detection")},
                {"latent", m.get<int>("vae.latent")},
                {"camera_hfov_deg", m.get<double>("sim.camera_hfov_deg")},
                {"max_steps", m.get<int>("train.max_steps")},
                {"reward", training_reward(m)}};
  };
  // Demonstration buffers, one per state space that a controller learning
  // from demonstrations uses (with or without d_G).
  const json demo_files =
      demonstration_refs(m, m.get<std::vector<std::string>>("demos.use"), "demos.use");
  auto demos_job = [&](bool goal_distance) -> std::string {
    const std::string name = std::string("demos/") + (goal_distance ? "with_goal_distance" : "without_goal_distance");
    if (g.find(name)) return name;
    Job job;
    job.stage = "demos";
    job.name = name;
    job.params = {{"files", demo_files},
                  {"goal_distance", goal_distance},
                  {"latent", m.get<int>("vae.latent")},
                  {"camera_hfov_deg", m.get<double>("sim.camera_hfov_deg")},
                  {"max_steps", m.get<int>("train.max_steps")},
                  {"reward", demonstration_reward(m)}};
    job.inputs = {vae_job};
    return g.add(std::move(job)).name;
  };

  const int seeds = m.get<int>("train.seeds");
  for (const std::string& name : controllers) {
    const std::string trained = m.get<std::string>("controllers." + name + ".train_as");
    if (!trained.empty() && std::find(controllers.begin(), controllers.end(), trained) == controllers.end()) {
      const auto& v = m.values().at("controllers." + name + ".train_as");
      throw ManifestError({v.file + ":" + std::to_string(v.line) + ": controllers." + name +
                           ".train_as: no controller named '" + trained + "'"});
    }
    if (!trained.empty()) continue;
    for (int i = 0; i < seeds; ++i) {
      Job job;
      job.stage = "train";
      job.name = "train/" + name + "/seed" + std::to_string(i);
      job.params = nav_params(name, name, common::stream_key(uint64_t(seed), "train-seed", uint64_t(i)));
      job.params["human_modes"] = m.at("train.human_modes");
      json td3 = m.subtree("train");
      // Keys that are not the agent's, or (seeds) not this job's at all.
      for (const char* k : {"seeds", "steps", "warmup_steps", "scene_change_every", "human_modes", "max_steps"}) {
        td3.erase(k);
      }
      const bool learns_from_demos = m.get<bool>("controllers." + name + ".demonstrations");
      if (!learns_from_demos) {
        td3["lambda_bc"] = 0.0;  // plain TD3 (VAE-ND): no BC loss, no demonstration batch
        td3["batch_demo"] = 0;
      }
      job.params["td3"] = td3;
      for (const char* k : {"steps", "warmup_steps", "scene_change_every"}) job.params[k] = m.at(std::string("train.") + k);
      job.inputs = {vae_job};
      if (learns_from_demos && !demo_files.empty()) {
        job.inputs.push_back(demos_job(m.get<bool>("controllers." + name + ".goal_distance")));
      }
      g.add(std::move(job));
    }
  }
  if (m.get<int>("eval.episodes") > 0) {
    for (const std::string& name : controllers) {
      std::string trained = m.get<std::string>("controllers." + name + ".train_as");
      if (trained.empty()) trained = name;
      for (int i = 0; i < seeds; ++i) {
        Job job;
        job.stage = "eval";
        job.name = "eval/" + name + "/seed" + std::to_string(i);
        // The master seed, not the training seed: every controller meets the same episodes.
        job.params = nav_params(name, trained, uint64_t(seed));
        job.params["evaluated_as"] = name;
        job.params["human_modes"] = m.at("eval.human_modes");
        job.params["episodes"] = m.at("eval.episodes");
        job.inputs = {vae_job, "train/" + trained + "/seed" + std::to_string(i)};
        g.add(std::move(job));
      }
    }
  }
  const int per_demo = m.get<int>("eval.episodes_per_demo");
  if (per_demo > 0 && !demo_files.empty()) {
    for (const json& d : demo_files) {
      const std::string scene = d.at("scene").at("name").get<std::string>();
      if (std::find(scenes.begin(), scenes.end(), scene) == scenes.end()) {
        throw ManifestError({m.file().string() + ": scenes.use: the demonstration " + d.at("file").get<std::string>() +
                             " is in scene '" + scene + "', which scenes.use does not list"});
      }
    }
    for (const std::string& name : controllers) {
      std::string trained = m.get<std::string>("controllers." + name + ".train_as");
      if (trained.empty()) trained = name;
      for (int i = 0; i < seeds; ++i) {
        Job job;
        job.stage = "eval";
        job.name = "eval/" + name + "/seed" + std::to_string(i) + "/scenarios";
        job.params = nav_params(name, trained, uint64_t(seed));
        job.params["evaluated_as"] = name;
        job.params["human_modes"] = json::array();
        job.params["episodes"] = 0;
        job.params["scenario_demos"] = demo_files;
        job.params["episodes_per_demo"] = per_demo;
        job.inputs = {vae_job, "train/" + trained + "/seed" + std::to_string(i)};
        g.add(std::move(job));
      }
    }
  }
  // The analysis reads every evaluation.
  std::vector<std::string> evals;
  for (const Job& j : g.jobs()) {
    if (j.stage == "eval") evals.push_back(j.name);
  }
  if (!evals.empty()) {
    Job job;
    job.stage = "analysis";
    job.name = "analysis";
    job.params = {{"frechet", "continuous"}};
    job.inputs = evals;
    g.add(std::move(job));
  }
  return g;
}

}  // namespace runner
