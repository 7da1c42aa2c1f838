#include "plan.h"

#include <algorithm>
#include <map>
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
  const auto controllers = m.tables("controllers");
  // Every field of view a controller needs has its own sim datasets and VAE
  // (VAE-FOV-120); the sim jobs of sim.camera_hfov_deg keep the plain names.
  const double sim_fov = m.get<double>("sim.camera_hfov_deg");
  auto own_fov = [&](const std::string& name) {
    const double f = m.get<double>("controllers." + name + ".camera_hfov_deg");
    return f > 0 ? f : sim_fov;
  };
  std::vector<double> fovs = {sim_fov};
  for (const std::string& name : controllers) {
    if (std::find(fovs.begin(), fovs.end(), own_fov(name)) == fovs.end()) fovs.push_back(own_fov(name));
  }
  auto fov_tag = [](double fov) { return "fov" + json(fov).dump(); };
  // A predictor per field of view that an S-LSTM controller (LSTM-HP) uses,
  // or of sim.camera_hfov_deg when predictor.steps asks for one.
  auto predicts = [&](const std::string& controller) { return m.get<bool>("controllers." + controller + ".predictor"); };
  auto needs_predictor = [&](double fov) {
    if (fov == sim_fov && m.get<int>("predictor.steps") > 0) return true;
    return std::any_of(controllers.begin(), controllers.end(),
                       [&](const std::string& c) { return predicts(c) && own_fov(c) == fov; });
  };
  std::map<double, std::string> vae_jobs, predictor_jobs;
  // The TD3 data controller (sim.controller = "td3"): one per field of view,
  // for the sim jobs of that camera to drive with.
  auto datactl_job = [&](double fov, const std::string& name) {
    Job job;
    job.stage = "datactl";
    job.name = name;
    json scene_refs = json::array();
    for (const std::string& scene : scenes) scene_refs.push_back(scene_ref(m, scene));
    // The agent's keys go to td3 (as a train job's), the others stay outside.
    json td3 = m.subtree("datactl");
    for (const char* k : {"steps", "warmup_steps", "scene_change_every", "max_steps", "bins", "progress_reward"}) {
      job.params[k] = td3.at(k);
      td3.erase(k);
    }
    td3["batch_experience"] = td3.at("batch");
    td3.erase("batch");
    td3["lambda_rl"] = 1.0;  // plain TD3: no BC loss, no demonstration batch
    td3["lambda_bc"] = 0.0;
    td3["batch_demo"] = 0;
    job.params["td3"] = td3;
    job.params["seed"] = seed;
    job.params["scenes"] = scene_refs;
    job.params["human_modes"] = m.at("sim.human_modes");
    job.params["camera_hfov_deg"] = fov;
    job.params["reward"] = training_reward(m);
    return g.add(std::move(job)).name;
  };
  const bool td3_data = m.get<int>("sim.episodes") > 0 && m.get<std::string>("sim.controller") == "td3";
  for (double fov : fovs) {
    std::vector<std::string> sim_jobs;
    const std::string datactl = td3_data ? datactl_job(fov, fov == sim_fov ? "datactl" : "datactl/" + fov_tag(fov)) : "";
    if (m.get<int>("sim.episodes") > 0) {
      for (const std::string& scene : scenes) {
        for (int mode : m.get<std::vector<int>>("sim.human_modes")) {
          Job job;
          job.stage = "sim";
          job.name = "sim/" + (fov == sim_fov ? "" : fov_tag(fov) + "/") + scene + "/mode" + std::to_string(mode);
          job.params = {{"seed", seed},
                        {"scene", scene_ref(m, scene)},
                        {"human_mode", mode},
                        {"episodes", m.get<int>("sim.episodes")},
                        {"max_steps", m.get<int>("sim.max_steps")},
                        {"camera_hfov_deg", fov},
                        {"depth_every", m.get<int>("sim.depth_every")},
                        {"dataset_every", m.get<int>("sim.dataset_every")}};
          if (!datactl.empty()) {
            job.params["controller"] = "td3";  // only then: scripted jobs keep their keys
            job.inputs = {datactl};
          }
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
      job.name = "vae/" + fov_tag(fov);
      job.params = m.subtree("vae");
      job.params["seed"] = seed;
      job.inputs = sim_jobs;
      vae_jobs[fov] = g.add(std::move(job)).name;
    }
    if (needs_predictor(fov)) {
      if (m.get<int>("predictor.steps") == 0) {
        const std::string c = *std::find_if(controllers.begin(), controllers.end(), predicts);
        const auto& v = m.values().at("controllers." + c + ".predictor");
        throw ManifestError({v.file + ":" + std::to_string(v.line) + ": controllers." + c +
                             ".predictor: the controller needs a trained predictor (predictor.steps > 0)"});
      }
      if (!vae_jobs.count(fov)) {
        throw ManifestError({m.file().string() + ": predictor.steps: the predictor stage needs the vae stage "
                             "(vae.steps > 0)"});
      }
      if (m.get<int>("sim.dataset_every") != 1) {
        throw ManifestError({m.file().string() + ": sim.dataset_every: the predictor predicts the next 0.1 s step, "
                             "so it needs every step recorded (sim.dataset_every = 1)"});
      }
      Job job;
      job.stage = "predictor";
      job.name = "predictor/" + fov_tag(fov);
      job.params = m.subtree("predictor");
      job.params["seed"] = seed;
      job.params["latent"] = m.get<int>("vae.latent");
      job.inputs = sim_jobs;
      job.inputs.insert(job.inputs.begin(), vae_jobs.at(fov));
      predictor_jobs[fov] = g.add(std::move(job)).name;
    }
  }
  // The inputs of a controller's jobs that make its state: the VAE of its
  // field of view, and for S-LSTM the predictor.
  auto state_inputs = [&](const std::string& trained) {
    std::vector<std::string> inputs = {vae_jobs.at(own_fov(trained))};
    if (predicts(trained)) inputs.push_back(predictor_jobs.at(own_fov(trained)));
    return inputs;
  };

  // Controllers: one training per controller and seed (unless it evaluates
  // another's training), one evaluation per controller and seed.
  if (!controllers.empty() && vae_jobs.empty()) {
    throw ManifestError({m.file().string() + ": controllers: controllers need the vae stage (vae.steps > 0)"});
  }
  json scene_refs = json::array();
  for (const std::string& scene : scenes) scene_refs.push_back(scene_ref(m, scene));
  auto nav_params = [&](const std::string& name, const std::string& trained, uint64_t job_seed) {
    const std::string c = "controllers." + trained + ".";
    json p = {{"seed", job_seed},
              {"controller", trained},
              {"scenes", scene_refs},
              {"goal_distance", m.get<bool>(c + "goal_distance")},
              {"human_detection", m.get<bool>("controllers." + name + ".human_detection")},
              {"latent", m.get<int>("vae.latent")},
              {"camera_hfov_deg", own_fov(trained)},
              {"max_steps", m.get<int>("train.max_steps")},
              {"reward", training_reward(m)}};
    if (predicts(trained)) p["predictor"] = true;  // only then: S-VAE job keys stay as they were
    return p;
  };
  // Demonstration buffers, one per state space that a controller learning
  // from demonstrations uses (with or without d_G, S-VAE or S-LSTM, per field of view).
  const json demo_files =
      demonstration_refs(m, m.get<std::vector<std::string>>("demos.use"), "demos.use");
  // Every demonstration's scene must be one the run loads.
  for (const json& d : demo_files) {
    const std::string scene = d.at("scene").at("name").get<std::string>();
    if (std::find(scenes.begin(), scenes.end(), scene) == scenes.end()) {
      throw ManifestError({m.file().string() + ": scenes.use: the demonstration " + d.at("file").get<std::string>() +
                           " is in scene '" + scene + "', which scenes.use does not list"});
    }
  }
  auto demos_job = [&](const std::string& controller) -> std::string {
    const bool goal_distance = m.get<bool>("controllers." + controller + ".goal_distance");
    const double fov = own_fov(controller);
    const std::string name = std::string("demos/") + (goal_distance ? "with_goal_distance" : "without_goal_distance") +
                             (fov == sim_fov ? "" : "/" + fov_tag(fov)) +
                             (predicts(controller) ? "/predicted_pose" : "");
    if (g.find(name)) return name;
    Job job;
    job.stage = "demos";
    job.name = name;
    job.params = {{"files", demo_files},
                  {"goal_distance", goal_distance},
                  {"latent", m.get<int>("vae.latent")},
                  {"camera_hfov_deg", fov},
                  {"max_steps", m.get<int>("train.max_steps")},
                  {"reward", demonstration_reward(m)}};
    if (predicts(controller)) job.params["predictor"] = true;
    job.inputs = state_inputs(controller);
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
      const auto modes = m.get<std::vector<int>>("train.human_modes");
      if (std::find(modes.begin(), modes.end(), 5) != modes.end()) {
        if (demo_files.empty()) {
          const auto& v = m.values().at("train.human_modes");
          throw ManifestError({v.file + ":" + std::to_string(v.line) +
                               ": train.human_modes: mode 5 replays demonstrations; set demos.index"});
        }
        job.params["replay_demos"] = demo_files;
      }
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
      job.inputs = state_inputs(name);
      if (learns_from_demos && !demo_files.empty()) job.inputs.push_back(demos_job(name));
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
        job.inputs = state_inputs(trained);
        job.inputs.push_back("train/" + trained + "/seed" + std::to_string(i));
        g.add(std::move(job));
      }
    }
  }
  // Scenario evaluations (paper Fig. 5, 8) and their ablations (Fig. 8 D-H).
  const int per_demo = m.get<int>("eval.episodes_per_demo");
  const auto ablations = m.get<std::vector<std::string>>("eval.ablations");
  const auto ablated = m.get<std::vector<std::string>>("eval.ablation_controllers");
  if (!ablations.empty()) {
    for (const std::string& name : ablated) {
      if (std::find(controllers.begin(), controllers.end(), name) == controllers.end()) {
        const auto& v = m.values().at("eval.ablation_controllers");
        throw ManifestError({v.file + ":" + std::to_string(v.line) + ": eval.ablation_controllers: no controller named '" +
                             name + "'"});
      }
    }
  }
  if (per_demo > 0 && !demo_files.empty()) {
    for (const std::string& name : controllers) {
      std::string trained = m.get<std::string>("controllers." + name + ".train_as");
      if (trained.empty()) trained = name;
      std::vector<std::string> variants = {""};
      if (std::find(ablated.begin(), ablated.end(), name) != ablated.end()) {
        variants.insert(variants.end(), ablations.begin(), ablations.end());
      }
      for (int i = 0; i < seeds; ++i) {
        for (const std::string& ablation : variants) {
          Job job;
          job.stage = "eval";
          job.name = "eval/" + name + "/seed" + std::to_string(i) + "/scenarios" + (ablation.empty() ? "" : "/" + ablation);
          job.params = nav_params(name, trained, uint64_t(seed));
          job.params["evaluated_as"] = ablation.empty() ? name : name + "/" + ablation;
          job.params["human_modes"] = json::array();
          job.params["episodes"] = 0;
          job.params["scenario_demos"] = demo_files;
          job.params["episodes_per_demo"] = per_demo;
          if (!ablation.empty()) job.params["ablation"] = ablation;
          job.inputs = state_inputs(trained);
          job.inputs.push_back("train/" + trained + "/seed" + std::to_string(i));
          g.add(std::move(job));
        }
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
