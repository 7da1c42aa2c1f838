#include "plan.h"

#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>

#include "common/rng.h"
#include "demos/demos.h"
#include "job_names.h"
#include "navstate.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const settings::Fields<RunSettings>& run_fields() {
  using settings::field;
  static const settings::Fields<RunSettings> f = {
      field("name", &RunSettings::name, "name of the run; the run folder is runs/NAME unless --out is given"),
      field("seed", &RunSettings::seed, "master seed; every random stream is derived from it", 0, 4294967295.0),
  };
  return f;
}

const settings::Fields<ScenesSettings>& scenes_fields() {
  using settings::field;
  static const settings::Fields<ScenesSettings> f = {
      field("dir", &ScenesSettings::dir, "folder of scene files, relative to the manifest").path(),
      field("use", &ScenesSettings::use, "scene names (file stems) this run uses"),
  };
  return f;
}


fs::path scene_file(const ScenesSettings& scenes, const std::string& name) { return fs::path(scenes.dir) / (name + ".toml"); }

std::string no_scene_file(const Manifest& m, const fs::path& file) {
  const std::string key = settings::key_of("scenes", scenes_fields(), &ScenesSettings::use);
  const ManifestValue& v = m.values().at(key);
  return v.file + (v.line ? ":" + std::to_string(v.line) : "") + ": " + key + ": no scene file " +
         file.lexically_normal().string();
}

}  // namespace

const settings::Fields<ControllerSettings>& controller_fields() {
  using settings::field;
  using C = ControllerSettings;
  static const settings::Fields<C> f = {
      field("demonstrations", &C::demonstrations,
            "learn from the demonstration buffer with the BC loss (false: plain TD3, the VAE-ND configuration)"),
      field("goal_distance", &C::goal_distance, "d_G in the state (false: the VAE-NG ablation)"),
      field("human_detection", &C::human_detection,
            "k_H, d_H, delta-alpha_H at evaluation (false: VAE-HU, human detection off)"),
      field("camera_hfov_deg", &C::camera_hfov_deg,
            "the controller's camera field of view, with its own sim datasets, VAE and demonstration buffer "
            "(VAE-FOV-120: 120; 0: sim.camera_hfov_deg)", 0.0, 170.0),
      field("predictor", &C::predictor,
            "append the predictor's next human pose to the state (S-LSTM, the LSTM-HP configuration; needs "
            "sim.dataset_every = 1)"),
      field(kMemoryLagSteps, &C::memory_lag_steps,
            "append the latent of this many steps before and the last command to the state (not the paper's, "
            "whose state is one frame; 0: the paper's state)", 0, 50)
          .the_papers_default(),
      field("time_left", &C::time_left,
            "append the share of the episode's step budget (train.max_steps) left to the state (not the paper's, "
            "whose state cannot see the timeout coming; false: the paper's state)")
          .the_papers_default(),
      field("obstacle_memory_steps", &C::obstacle_memory_steps,
            "append the nearest obstacle in each of 8 sectors around the robot over the depth frames of this many "
            "steps before and now, placed by odometry (not the paper's, whose state is one frame; 0: the paper's "
            "state)", 0, 50)
          .the_papers_default(),
      field("train_as", &C::train_as,
            "evaluate the controller trained under this other name instead of training one (VAE-HU: VAE-HA)"),
  };
  return f;
}

// reward.collision and reward.timeout are the training's and the
// demonstrations' (read_general_settings copies them over).
const settings::Fields<RewardSettings>& reward_fields() {
  using settings::field;
  using R = RewardSettings;
  using P = world2d::RewardParams;
  static const settings::Fields<R> f = {
      field("collision", &R::training, &P::collision,
            "reward on a collision, in training and demonstrations (paper: -c/2, c = 10)", -1000.0, 0.0)
          .the_papers_default(),
      field("goal", &R::training, &P::goal, "reward on reaching the goal in training (paper: +c/2)", 0.0, 1000.0)
          .the_papers_default(),
      field("goal_demonstration", &R::demonstration, &P::goal,
            "reward on reaching the goal in the demonstration buffer (paper: +c, higher than in training)", 0.0,
            1000.0)
          .the_papers_default(),
      field("demonstration_state_bonus", &R::demonstration, &P::demonstration_state_bonus,
            "reward on every demonstration state (paper: +c/100)", 0.0, 1000.0)
          .the_papers_default(),
      field("timeout", &R::training, &P::timeout,
            "reward on a timeout, in training and demonstrations (paper: -c/4)", -1000.0, 0.0)
          .the_papers_default(),
  };
  return f;
}

void general_keys(Schema& schema) {
  settings::append_keys(schema, "run", run_fields());
  settings::append_keys(schema, "scenes", scenes_fields());
  settings::append_keys(schema, "controllers.*", controller_fields());
  settings::append_keys(schema, "reward", reward_fields());
}

void read_general_settings(const Manifest& m, PipelineSettings& s) {
  settings::read(m, "run", run_fields(), s.run);
  settings::read(m, "scenes", scenes_fields(), s.scenes);
  for (const std::string& name : m.tables("controllers")) {
    settings::read(m, "controllers." + name, controller_fields(), s.controllers[name]);
  }
  settings::read(m, "reward", reward_fields(), s.reward);
  s.reward.demonstration.collision = s.reward.training.collision;
  s.reward.demonstration.timeout = s.reward.training.timeout;
}

PipelineSettings PipelineSettings::read(const Manifest& m) {
  PipelineSettings s;
  read_general_settings(m, s);
  read_sim_settings(m, s.sim);
  read_datactl_settings(m, s.datactl);
  read_vae_settings(m, s.vae);
  read_predictor_settings(m, s.predictor);
  read_demos_settings(m, s.demos);
  read_train_settings(m, s.train);
  read_eval_settings(m, s.eval);
  read_analysis_settings(m, s.analysis);
  return s;
}

json reward_params(const world2d::RewardParams& r) {
  return {{"collision", r.collision},
          {"goal", r.goal},
          {"timeout", r.timeout},
          {"demonstration_state_bonus", r.demonstration_state_bonus}};
}

fs::path default_run_folder(const Manifest& m) {
  RunSettings run;
  settings::read(m, "run", run_fields(), run);
  return fs::path("runs") / run.name;
}

void missing_scenes(const Manifest& m, std::vector<std::string>& problems) {
  // Alone, or for the default scene list, planning reports it (scene_ref), at the same line.
  const std::string use_key = settings::key_of("scenes", scenes_fields(), &ScenesSettings::use);
  const std::string dir_key = settings::key_of("scenes", scenes_fields(), &ScenesSettings::dir);
  if (problems.empty() || !m.has(use_key) || !m.has(dir_key)) return;
  if (!m.is_set(use_key)) return;
  ScenesSettings scenes;
  settings::read(m, "scenes", scenes_fields(), scenes);
  // A scenes.dir that failed validation left its default here, which may not exist: its own error says it.
  if (!fs::is_directory(m.dir() / scenes.dir)) return;
  for (const std::string& name : scenes.use) {
    const fs::path file = m.dir() / scene_file(scenes, name);
    if (!fs::is_regular_file(file)) problems.push_back(no_scene_file(m, file));
  }
}

json scene_ref(const Manifest& m, const ScenesSettings& scenes, const std::string& name) {
  const fs::path rel = scene_file(scenes, name);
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

json demonstration_refs(const Manifest& m, const ScenesSettings& scenes, const std::vector<std::string>& wanted,
                        const std::string& key) {
  json refs = json::array();
  const std::string index_key = settings::key_of("demos", demos_fields(), &DemosSettings::index);
  if (m.get<std::string>(index_key).empty()) return refs;
  const fs::path index = m.path(index_key);
  std::vector<demos::Scenario> scenarios;
  try {
    scenarios = demos::load_index(index.string());
  } catch (const std::exception& e) {
    throw ManifestError({m.file().string() + ": " + index_key + ": " + e.what()});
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
                      {"scene", scene_ref(m, scenes, sc.scene)}});
    }
  }
  return refs;
}

Planner::Planner(const Manifest& manifest, Graph& graph, const ControllerFocus* focus_on)
    : m(manifest),
      s(PipelineSettings::read(manifest)),
      g(graph),
      seed(s.run.seed),
      scenes(s.scenes.use),
      controllers(m.tables("controllers")),
      sim_fov(s.sim.camera_hfov_deg),
      fovs({sim_fov}),
      scene_refs(json::array()),
      focus(focus_on) {
  if (focus) {
    // Manifest order, as in the whole plan.
    const std::string trained = trained_as(focus->controller);
    std::erase_if(controllers, [&](const std::string& c) { return c != focus->controller && c != trained; });
  }
  for (const std::string& name : controllers) {
    if (std::find(fovs.begin(), fovs.end(), own_fov(name)) == fovs.end()) fovs.push_back(own_fov(name));
  }
  for (const std::string& scene : scenes) scene_refs.push_back(scene_ref(m, s.scenes, scene));
}

const ControllerSettings& Planner::controller(const std::string& name) const { return s.controllers.at(name); }

double Planner::own_fov(const std::string& name) const {
  const double f = controller(name).camera_hfov_deg;
  return f > 0 ? f : sim_fov;
}

bool Planner::predicts(const std::string& name) const { return controller(name).predictor; }

std::string Planner::trained_as(const std::string& name) const {
  const std::string& trained = controller(name).train_as;
  return trained.empty() ? name : trained;
}

std::vector<std::string> Planner::state_inputs(const std::string& trained) const {
  std::vector<std::string> inputs = {vae_jobs.at(own_fov(trained))};
  if (predicts(trained)) inputs.push_back(predictor_jobs.at(own_fov(trained)));
  return inputs;
}

json Planner::state_params(const std::string& trained) const {
  const ControllerSettings& c = controller(trained);
  json p = {{"goal_distance", c.goal_distance}, {"latent", s.vae.config.latent}};
  // Only when set, so that the S-VAE state's job keys stay as they were.
  if (c.predictor) p["predictor"] = true;
  if (c.memory_lag_steps > 0) p[kMemoryLagSteps] = c.memory_lag_steps;
  if (c.time_left) p[kTimeBudgetSteps] = s.train.max_steps;
  if (c.obstacle_memory_steps > 0) p[kObstacleMemorySteps] = c.obstacle_memory_steps;
  return p;
}

json Planner::nav_params(const std::string& name, const std::string& trained, uint64_t job_seed) const {
  json p = {{"seed", job_seed},
            {"controller", trained},
            {"scenes", scene_refs},
            {"human_detection", controller(name).human_detection},
            {"camera_hfov_deg", own_fov(trained)},
            {"max_steps", s.train.max_steps},
            {"reward", training_reward()}};
  p.update(state_params(trained));
  return p;
}

json Planner::training_reward() const { return reward_params(s.reward.training); }

std::string Planner::demos_job(const std::string& controller) const {
  const double fov = own_fov(controller);
  const ControllerSettings& c = this->controller(controller);
  std::string name = std::string("demos/") + (c.goal_distance ? "with_goal_distance" : "without_goal_distance");
  if (fov != sim_fov) name += "/" + job_names::fov_tag(fov);
  if (predicts(controller)) name += "/predicted_pose";
  if (c.memory_lag_steps > 0) name += "/memory_lag_" + std::to_string(c.memory_lag_steps);
  if (c.time_left) name += "/time_left";
  if (c.obstacle_memory_steps > 0) name += "/obstacle_memory_" + std::to_string(c.obstacle_memory_steps);
  return name;
}

ManifestError Planner::error_at(const std::string& key, const std::string& problem) const {
  const auto& v = m.values().at(key);
  return ManifestError({v.file + ":" + std::to_string(v.line) + ": " + key + ": " + problem});
}

namespace {

void plan_stages(Planner& p) {
  const Manifest& m = p.m;
  // The stages of one camera (datactl, sim, vae, predictor), camera by camera.
  for (double fov : p.fovs) {
    for (const PipelineStage& stage : pipeline_stages()) {
      if (stage.plan_per_camera) stage.plan_per_camera(p, fov);
    }
  }
  p.demo_files = demonstration_refs(m, p.s.scenes, p.s.demos.use,
                                    settings::key_of("demos", demos_fields(), &DemosSettings::use));
  // Every demonstration's scene must be one the run loads.
  for (const json& d : p.demo_files) {
    const std::string scene = d.at("scene").at("name").get<std::string>();
    if (std::find(p.scenes.begin(), p.scenes.end(), scene) == p.scenes.end()) {
      throw ManifestError({m.file().string() + ": " + settings::key_of("scenes", scenes_fields(), &ScenesSettings::use) +
                           ": the demonstration " + d.at("file").get<std::string>() + " is in scene '" + scene +
                           "', which scenes.use does not list"});
    }
  }
  // The stages over every camera (demos, train, eval, analysis).
  for (const PipelineStage& stage : pipeline_stages()) {
    if (stage.plan) stage.plan(p);
  }
}

}  // namespace

Graph plan(const Manifest& m) {
  Graph g(stage_versions(stage_table()));
  Planner p(m, g);
  plan_stages(p);
  return g;
}

Graph plan_controller(const Manifest& m, const ControllerFocus& focus, std::vector<std::string>& analyses) {
  Graph planned(stage_versions(stage_table()));
  Planner p(m, planned, &focus);
  plan_stages(p);
  analyses = p.seed_analyses;
  // The jobs the analyses read, directly or not, in planning order.
  std::set<std::string> needed;
  std::vector<std::string> todo = analyses;
  while (!todo.empty()) {
    const std::string name = todo.back();
    todo.pop_back();
    if (!needed.insert(name).second) continue;
    for (const std::string& in : planned.at(name).inputs) todo.push_back(in);
  }
  Graph g(stage_versions(stage_table()));
  for (const Job& job : planned.jobs()) {
    if (needed.count(job.name)) g.add(job);
  }
  return g;
}

}  // namespace runner
