#include "nav.h"

#include <cmath>
#include <cstdio>

#include "common/hash.h"
#include "episode_logging.h"
#include "engine/graph.h"
#include "demos/demos.h"
#include "plan.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

StateSpec state_spec_from_params(const json& p) {
  StateSpec state;
  state.goal_distance = p.at("goal_distance").get<bool>();
  state.latent = p.at("latent").get<int>();
  state.predicted_pose = p.value("predictor", false);  // absent from S-VAE jobs, whose keys stay as they were
  state.memory_lag_steps = p.value(kMemoryLagSteps, 0);
  state.time_budget_steps = p.value(kTimeBudgetSteps, 0);
  state.obstacle_memory_steps = p.value(kObstacleMemorySteps, 0);
  if (state.obstacle_memory_steps > 0) state.camera.hfov_deg = p.at("camera_hfov_deg").get<double>();
  return state;
}

namespace {

NavSpec nav_spec_from_params(const json& p, const fs::path& manifest_dir) {
  NavSpec n;
  for (const json& ref : p.at("scenes")) n.scenes.push_back(load_scene_ref(ref, manifest_dir));
  n.human_modes = p.at("human_modes").get<std::vector<int>>();
  n.seed = p.at("seed").get<uint64_t>();
  n.controller = p.at("controller").get<std::string>();
  n.state = state_spec_from_params(p);
  n.state.human_detection = p.at("human_detection").get<bool>();
  n.camera_hfov_deg = p.at("camera_hfov_deg").get<double>();
  n.max_steps = p.at("max_steps").get<int>();
  n.reward = reward_from_params(p.at("reward"));
  return n;
}

std::vector<ScenarioDemo> scenario_demos_from_params(const json& refs, const NavSpec& nav, const fs::path& manifest_dir) {
  std::vector<ScenarioDemo> out;
  for (const json& d : refs) {
    out.push_back(scenario_demo(planned_file(d, manifest_dir), d.at("file").get<std::string>(),
                                d.at("scenario").get<std::string>(), nav));
  }
  return out;
}

}  // namespace

ScenarioDemo scenario_demo(const fs::path& file, const std::string& planned_name, const std::string& scenario,
                           const NavSpec& nav) {
  const demos::Demonstration demo = demos::load_demonstration(file.string());
  ScenarioDemo sd;
  sd.scenario = scenario;
  sd.file = planned_name;
  for (size_t i = 0; i < nav.scenes.size(); ++i) {
    if (nav.scenes[i].name == demo.scene) sd.scene = int(i);
  }
  sd.spec = demos::episode_spec(demo, nav.max_steps);
  sd.spec.reward = nav.reward;
  sd.drawn_path = demo.path.sampled(0.05);
  if (demo.static_human) sd.human_path = {*demo.static_human};
  if (sd.spec.human_trajectory) {
    for (const auto& tp : sd.spec.human_trajectory->points) sd.human_path.push_back({tp.x, tp.y});
  }
  return sd;
}

// A start around the demonstrated one, clear of obstacles (the paper
// randomizes the start and keeps the goal); the demonstrated start if 50
// draws find none.
world2d::Pose2 jittered_start(const world2d::Scene& scene, const world2d::Pose2& demo_start, uint64_t key) {
  constexpr double kJitter_m = 0.25, kJitter_rad = 0.3;
  common::Rng rng(key);
  for (int attempt = 0; attempt < 50; ++attempt) {
    world2d::Pose2 p = demo_start;
    p.x += rng.uniform(-kJitter_m, kJitter_m);
    p.y += rng.uniform(-kJitter_m, kJitter_m);
    p.yaw = world2d::wrap_angle(p.yaw + rng.uniform(-kJitter_rad, kJitter_rad));
    if (world2d::distance_to_obstacles(scene, {p.x, p.y}) > world2d::kRobotRadius_m + world2d::kSampleMargin_m) {
      return p;
    }
  }
  return demo_start;
}

world2d::RewardParams reward_from_params(const json& r) {
  return {r.at("collision").get<double>(), r.at("goal").get<double>(), r.at("timeout").get<double>(),
          r.at("demonstration_state_bonus").get<double>()};
}

raycast::CameraSpec camera_spec(const NavSpec& nav) {
  raycast::CameraSpec c;
  c.hfov_deg = nav.camera_hfov_deg;
  return c;
}

world2d::EpisodeSpec episode_spec(const NavSpec& nav, const PlannedEpisode& e) {
  world2d::EpisodeSpec spec;
  spec.human_mode = world2d::HumanMode(e.human_mode);
  spec.max_steps = nav.max_steps;
  spec.reward = nav.reward;
  return spec;
}

TrainSpec train_spec_from_params(const json& p, const fs::path& manifest_dir) {
  TrainSpec s;
  s.nav = nav_spec_from_params(p, manifest_dir);
  settings::read_params(p.at("td3"), td3_params(), s.td3);
  s.td3.state_dim = s.nav.state.dim();
  s.td3.seed = common::stream_key(s.nav.seed, "train/" + s.nav.controller + "/agent");
  settings::read_params(p, train_loop_params(), static_cast<TrainLoop&>(s));
  if (p.contains("replay_demos")) s.replay_demos = scenario_demos_from_params(p.at("replay_demos"), s.nav, manifest_dir);
  s.validation = validation_from_params(p);
  return s;
}

PlannedEpisode train_episode(const TrainSpec& s, int k) {
  PlannedEpisode e;
  e.scene = int((k / s.scene_change_every) % int(s.nav.scenes.size()));
  common::Rng mode_rng(s.nav.seed, train_purpose(s, "mode"), uint64_t(k));
  e.human_mode = s.nav.human_modes[mode_rng.below(s.nav.human_modes.size())];
  e.key = common::stream_key(s.nav.seed, train_purpose(s, "episode"), uint64_t(k));
  if (e.human_mode == int(world2d::HumanMode::replay)) {
    e.demo = int(mode_rng.below(s.replay_demos.size()));
    e.scene = s.replay_demos[size_t(e.demo)].scene;
  }
  return e;
}

world2d::EpisodeSpec train_episode_spec(const TrainSpec& s, const PlannedEpisode& e) {
  if (e.demo < 0) return episode_spec(s.nav, e);
  const ScenarioDemo& d = s.replay_demos[size_t(e.demo)];
  world2d::EpisodeSpec spec = d.spec;
  spec.start = jittered_start(s.nav.scenes[size_t(d.scene)], *d.spec.start, e.key);
  return spec;
}

EvalSpec eval_spec_from_params(const json& p, const fs::path& manifest_dir) {
  EvalSpec s;
  s.nav = nav_spec_from_params(p, manifest_dir);
  s.episodes = p.at("episodes").get<int>();
  if (p.contains("scenario_demos")) {
    s.episodes_per_demo = p.at("episodes_per_demo").get<int>();
    s.demos = scenario_demos_from_params(p.at("scenario_demos"), s.nav, manifest_dir);
  }
  s.ablation = p.value("ablation", "");
  if (s.ablation == "no_furniture" || s.ablation == "no_human_no_furniture") {
    for (world2d::Scene& scene : s.nav.scenes) scene = world2d::without_furniture(scene);
  }
  return s;
}

int eval_episode_count(const EvalSpec& s) {
  if (!s.demos.empty()) return int(s.demos.size()) * s.episodes_per_demo;
  return int(s.nav.scenes.size() * s.nav.human_modes.size()) * s.episodes;
}

world2d::EpisodeSpec eval_episode_spec(const EvalSpec& s, int k, PlannedEpisode& e) {
  if (s.demos.empty()) {
    e = eval_episode(s, k);
    return episode_spec(s.nav, e);
  }
  const ScenarioDemo& d = s.demos[size_t(k / s.episodes_per_demo)];
  const int j = k % s.episodes_per_demo;
  e.scene = d.scene;
  e.human_mode = int(d.spec.human_mode);
  e.key = common::stream_key(s.nav.seed, "eval-scenario/" + d.file, uint64_t(j));
  world2d::EpisodeSpec spec = d.spec;
  if (j > 0) spec.start = jittered_start(s.nav.scenes[size_t(d.scene)], *d.spec.start, e.key);
  if (!s.ablation.empty() && s.ablation != "no_furniture") {
    spec.static_human.reset();
    spec.human_trajectory.reset();
    spec.human_mode = s.ablation == "opposite_human" ? world2d::HumanMode::towards_robot : world2d::HumanMode::absent;
    e.human_mode = int(spec.human_mode);
  }
  return spec;
}

PlannedEpisode eval_episode(const EvalSpec& s, int k) {
  PlannedEpisode e;
  const int per_scene = int(s.nav.human_modes.size()) * s.episodes;
  e.scene = k / per_scene;
  e.human_mode = s.nav.human_modes[size_t((k % per_scene) / s.episodes)];
  const int i = k % s.episodes;
  e.key = common::stream_key(s.nav.seed, "eval/" + s.nav.scenes[size_t(e.scene)].name + "/mode" +
                                             std::to_string(e.human_mode),
                             uint64_t(i));
  return e;
}

world2d::Action to_action(const std::vector<float>& a) { return world2d::from_normalized(a[0], a[1]); }

std::string train_purpose(const TrainSpec& s, const char* what) {
  return "train/" + s.nav.controller + "/" + what;
}


std::vector<std::unique_ptr<raycast::DepthCamera>> make_cameras(const NavSpec& nav) {
  std::vector<std::unique_ptr<raycast::DepthCamera>> cameras;
  for (const auto& scene : nav.scenes) cameras.push_back(std::make_unique<raycast::DepthCamera>(scene, camera_spec(nav)));
  return cameras;
}

json job_description(const StageContext& ctx) {
  return {{"stage", ctx.job.stage}, {"name", ctx.job.name}, {"key", ctx.job.key}, {"params", ctx.job.params}};
}

std::unique_ptr<learn::Td3Agent> load_agent(const fs::path& train_dir, const fs::path& manifest_dir) {
  const TrainSpec trained =
      train_spec_from_params(json::parse(read_file(train_dir / "meta.json")).at("params"), manifest_dir);
  auto agent = std::make_unique<learn::Td3Agent>(trained.td3);
  agent->load(train_dir / "agent.ckpt");
  if (trained.validation.keep_best) {
    agent->load_actor(train_dir / kBestActorFile);
    const json best = json::parse(read_file(train_dir / kBestValidationFile));
    std::printf("policy: the actor of the best validation (step %llu, success %.3f over %llu episodes), not the last\n",
                (unsigned long long)best.at("step").get<uint64_t>(), best.at("success").get<double>(),
                (unsigned long long)best.at("episodes").get<uint64_t>());
  }
  return agent;
}

Controller policy_controller(learn::Td3Agent& agent, learn::BetaVae& vae, const StateSpec& state,
                             const learn::Predictor* predictor) {
  // Shared: a Controller is copied around, its episode's window with it.
  auto builder = std::make_shared<StateBuilder>(vae, state, predictor);
  auto last = std::make_shared<world2d::Action>();
  return [&agent, builder, last](const world2d::Episode& episode, const Observation& obs) {
    if (episode.step_index() == 0) builder->reset();
    *last = to_action(agent.act(builder->next(obs, *last), nullptr));
    return *last;
  };
}

}  // namespace runner
