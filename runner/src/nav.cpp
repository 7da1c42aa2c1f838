#include "nav.h"

#include <cmath>
#include <cstdio>

#include "common/hash.h"
#include "episode_logging.h"
#include "graph.h"
#include "demos/demos.h"
#include "plan.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

NavSpec nav_spec_from_params(const json& p, const fs::path& manifest_dir) {
  NavSpec n;
  for (const json& ref : p.at("scenes")) n.scenes.push_back(load_scene_ref(ref, manifest_dir));
  n.human_modes = p.at("human_modes").get<std::vector<int>>();
  n.seed = p.at("seed").get<uint64_t>();
  n.controller = p.at("controller").get<std::string>();
  n.state.goal_distance = p.at("goal_distance").get<bool>();
  n.state.human_detection = p.at("human_detection").get<bool>();
  n.state.predicted_pose = p.value("predictor", false);  // absent from S-VAE jobs, whose keys stay as they were
  n.state.latent = p.at("latent").get<int>();
  n.camera_hfov_deg = p.at("camera_hfov_deg").get<double>();
  n.max_steps = p.at("max_steps").get<int>();
  n.reward = reward_from_params(p.at("reward"));
  return n;
}

std::vector<ScenarioDemo> scenario_demos_from_params(const json& refs, const NavSpec& nav, const fs::path& manifest_dir) {
  std::vector<ScenarioDemo> out;
  for (const json& d : refs) {
    const fs::path file = planned_file(d, manifest_dir);
    const demos::Demonstration demo = demos::load_demonstration(file.string());
    ScenarioDemo sd;
    sd.scenario = d.at("scenario").get<std::string>();
    sd.file = d.at("file").get<std::string>();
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
    out.push_back(std::move(sd));
  }
  return out;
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

// The streams of one controller's training: named by controller and seed index.
std::string train_purpose(const TrainSpec& s, const char* what) {
  return "train/" + s.nav.controller + "/" + what;
}

}  // namespace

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
  s.td3 = td3_config_from_params(p.at("td3"));
  s.td3.state_dim = s.nav.state.dim();
  s.td3.seed = common::stream_key(s.nav.seed, "train/" + s.nav.controller + "/agent");
  s.steps = p.at("steps").get<int>();
  s.warmup_steps = p.at("warmup_steps").get<int>();
  s.scene_change_every = p.at("scene_change_every").get<int>();
  if (p.contains("replay_demos")) s.replay_demos = scenario_demos_from_params(p.at("replay_demos"), s.nav, manifest_dir);
  return s;
}

learn::Td3Config td3_config_from_params(const json& t) {
  learn::Td3Config c;
  c.hidden = t.at("hidden").get<std::vector<int>>();
  c.lr_actor = t.at("lr_actor").get<double>();
  c.lr_critic = t.at("lr_critic").get<double>();
  c.gamma = t.at("gamma").get<double>();
  c.tau = t.at("tau").get<double>();
  c.policy_delay = t.at("policy_delay").get<int>();
  c.target_noise = t.at("target_noise").get<double>();
  c.exploration_noise = t.at("exploration_noise").get<double>();
  c.lambda_rl = t.at("lambda_rl").get<double>();
  c.lambda_bc = t.at("lambda_bc").get<double>();
  c.batch_experience = t.at("batch_experience").get<int>();
  c.batch_demo = t.at("batch_demo").get<int>();
  c.replay_capacity = t.at("replay_capacity").get<size_t>();
  return c;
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

std::unique_ptr<learn::BetaVae> load_vae(const fs::path& vae_dir) {
  const json vae_params = json::parse(read_file(vae_dir / "meta.json")).at("params");
  learn::VaeConfig config;
  config.seed = vae_params.at("seed").get<uint64_t>();
  config.beta = vae_params.at("beta").get<double>();
  config.lr = vae_params.at("lr").get<double>();
  config.latent = vae_params.at("latent").get<int>();
  auto vae = std::make_unique<learn::BetaVae>(config);
  vae->load(vae_dir / "vae.ckpt");
  return vae;
}

namespace {

world2d::Action to_action(const std::vector<float>& a) { return world2d::from_normalized(a[0], a[1]); }

json episode_summary(const EpisodeRecord& r, const NavSpec& nav, const PlannedEpisode& e) {
  json robot = json::array(), yaw = json::array(), human = json::array(), in_view = json::array();
  for (const auto& s : r.steps) {
    robot.push_back({s.robot.x, s.robot.y});
    yaw.push_back(s.robot.yaw);
    if (s.human_present) human.push_back({s.human.x, s.human.y});
    in_view.push_back(s.detection.k_H == 1);
  }
  robot.push_back({r.final_robot.x, r.final_robot.y});
  yaw.push_back(r.final_robot.yaw);
  in_view.push_back(false);
  return {{"episode", r.index},
          {"scene", nav.scenes[size_t(e.scene)].name},
          {"human_mode", e.human_mode},
          {"rng_key", common::to_hex(r.rng_key)},
          {"start", {r.start.x, r.start.y, r.start.yaw}},
          {"goal", {r.goal.x, r.goal.y}},
          {"outcome", outcome_name(r.outcome)},
          {"collided_with", world2d::to_string(r.collided_with.kind)},
          {"steps", r.steps.size()},
          {"return", r.return_sum},
          {"robot", robot},
          {"robot_yaw", yaw},
          {"human", human},
          {"human_in_view", in_view}};
}

}  // namespace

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

void run_train_stage(StageContext& ctx) {
  const TrainSpec spec = train_spec_from_params(ctx.job.params, ctx.manifest_dir);
  std::unique_ptr<learn::BetaVae> vae = load_vae(ctx.input_of("vae"));
  const auto predictor = spec.nav.state.predicted_pose ? load_predictor(ctx.input_of("predictor")) : nullptr;
  StateBuilder states(*vae, spec.nav.state, predictor.get());
  learn::Td3Agent agent(spec.td3);
  // The static demonstration buffer, when the controller learns from demonstrations.
  for (const auto& [name, dir] : ctx.inputs) {
    if (name.rfind("demos/", 0) != 0) continue;
    const DemoBuffer demos = read_demo_buffer(dir / "demos.bin");
    if (demos.state_dim != spec.td3.state_dim) {
      throw std::runtime_error(dir.string() + "/demos.bin: state size " + std::to_string(demos.state_dim) +
                               ", the controller's is " + std::to_string(spec.td3.state_dim));
    }
    const size_t d = size_t(demos.state_dim);
    for (size_t i = 0; i < demos.rewards.size(); ++i) {
      agent.add_demonstration({std::span<const float>(&demos.states[i * d], d),
                               std::span<const float>(&demos.actions[i * 2], 2), demos.rewards[i],
                               std::span<const float>(&demos.next_states[i * d], d), demos.dones[i] != 0});
    }
    std::printf("train %s: %zu demonstration transitions\n", spec.nav.controller.c_str(), demos.rewards.size());
  }
  train_agent(ctx, spec, agent, [&](const Observation& obs, const world2d::Action& last, bool episode_start) {
    if (episode_start) states.reset();
    return states.next(obs, last);
  });
}

void train_agent(StageContext& ctx, const TrainSpec& spec, learn::Td3Agent& agent, const StateFunction& state_of,
                 const RewardShaping& shaping) {
  const auto cameras = make_cameras(spec.nav);
  world2d::Episode episode;
  EpisodeLogger logger(ctx.out_dir / "episodes.mcap", job_description(ctx), spec.nav.controller);
  common::Rng explore(spec.nav.seed, train_purpose(spec, "exploration"));
  common::Rng warmup(spec.nav.seed, train_purpose(spec, "warmup"));

  std::string curve = "step,episode,critic_loss,actor_loss,bc_loss,q_mean,return_mean_20\n";
  std::string episodes_csv = "episode,scene,human_mode,outcome,collided_with,steps,return,total_steps\n";
  std::vector<double> returns;
  int total = 0;
  learn::Td3UpdateStats last;
  ctx.progress.start("steps", spec.steps);
  for (int k = 0; total < spec.steps; ++k) {
    const PlannedEpisode pe = train_episode(spec, k);
    const world2d::Scene& scene = spec.nav.scenes[size_t(pe.scene)];
    // The transition of the last step waits for its next state (the next
    // observation) unless the step ended the episode.
    std::vector<float> state, action;
    float reward = 0.0f;
    auto controller = [&](const world2d::Episode&, const Observation& obs) {
      // An episode's first observation: no action led to it.
      std::vector<float> next = state_of(obs, action.empty() ? world2d::Action{} : to_action(action), state.empty());
      if (!state.empty()) agent.add_experience({state, action, reward, next, false});
      action = total < spec.warmup_steps ? agent.random_action(warmup) : agent.act(next, &explore);
      state = std::move(next);
      return to_action(action);
    };
    EpisodeRecord r = rollout(
        episode, *cameras[size_t(pe.scene)], scene, k, pe.key, train_episode_spec(spec, pe), controller,
        [&](const StepRecord& step, const Observation& obs) {
          logger.step(step, obs, false);
          reward = float(step.reward + (shaping ? shaping(step, episode) : 0.0));
          if (episode.done()) agent.add_experience({state, action, reward, state, true});
          ++total;
          if (total > spec.warmup_steps) {
            last = agent.update();
            if (agent.updates() % 100 == 0) {
              char row[200];
              const double mean20 = returns.empty() ? NAN : [&] {
                double sum = 0;
                const size_t n = std::min<size_t>(20, returns.size());
                for (size_t i = returns.size() - n; i < returns.size(); ++i) sum += returns[i];
                return sum / double(n);
              }();
              std::snprintf(row, sizeof row, "%d,%d,%.9g,%.9g,%.9g,%.9g,%.9g\n", total, k, last.critic_loss,
                            last.actor_loss, last.bc_loss, last.q_mean, mean20);
              curve += row;
              logger.training({"td3", "critic_loss", uint64_t(agent.updates()), last.critic_loss});
              if (last.actor_updated) logger.training({"td3", "actor_loss", uint64_t(agent.updates()), last.actor_loss});
            }
          }
          ctx.progress.update(std::min(total, spec.steps));
        },
        [&](const EpisodeRecord& head) { logger.begin(head, scene, "train"); });
    logger.end(r);
    returns.push_back(r.return_sum);
    char row[200];
    std::snprintf(row, sizeof row, "%d,%s,%d,%s,%s,%zu,%.6f,%d\n", k, scene.name.c_str(), pe.human_mode,
                  outcome_name(r.outcome), world2d::to_string(r.collided_with.kind), r.steps.size(), r.return_sum,
                  total);
    episodes_csv += row;
  }
  logger.close();
  agent.save(ctx.out_dir / "agent.ckpt");
  write_file_atomic(ctx.out_dir / "training.csv", curve);
  write_file_atomic(ctx.out_dir / "episodes.csv", episodes_csv);
  std::printf("train %s: %d steps, %zu episodes, %lld updates, weight hash %s\n", spec.nav.controller.c_str(), total,
              returns.size(), (long long)agent.updates(), common::to_hex(agent.weight_hash()).c_str());
  ctx.progress.finish();
}

void run_eval_stage(StageContext& ctx) {
  const EvalSpec spec = eval_spec_from_params(ctx.job.params, ctx.manifest_dir);
  std::unique_ptr<learn::BetaVae> vae = load_vae(ctx.input_of("vae"));
  const std::unique_ptr<learn::Td3Agent> agent = load_agent(ctx.input_of("train"), ctx.manifest_dir);
  const auto cameras = make_cameras(spec.nav);
  world2d::Episode episode;
  EpisodeLogger logger(ctx.out_dir / "episodes.mcap", job_description(ctx), spec.nav.controller);
  const auto predictor = spec.nav.state.predicted_pose ? load_predictor(ctx.input_of("predictor")) : nullptr;
  const Controller policy = policy_controller(*agent, *vae, spec.nav.state, predictor.get());
  const int n = eval_episode_count(spec);
  json summaries = json::array();
  ctx.progress.start("episodes", n);
  for (int k = 0; k < n; ++k) {
    PlannedEpisode pe;
    const world2d::EpisodeSpec ep_spec = eval_episode_spec(spec, k, pe);
    const world2d::Scene& scene = spec.nav.scenes[size_t(pe.scene)];
    EpisodeRecord r = rollout(
        episode, *cameras[size_t(pe.scene)], scene, k, pe.key, ep_spec, policy,
        [&](const StepRecord& step, const Observation& obs) { logger.step(step, obs, false); },
        [&](const EpisodeRecord& head) { logger.begin(head, scene, "eval"); });
    logger.end(r);
    json summary = episode_summary(r, spec.nav, pe);
    if (!spec.demos.empty()) {
      const ScenarioDemo& d = spec.demos[size_t(k / spec.episodes_per_demo)];
      summary["scenario"] = d.scenario;
      summary["demonstration"] = d.file;
    }
    summaries.push_back(std::move(summary));
    ctx.progress.update(k + 1);
  }
  logger.close();
  write_file_atomic(ctx.out_dir / "episodes.json", summaries.dump() + "\n");
  int goals = 0;
  for (const auto& e : summaries) goals += e.at("outcome") == "success";
  std::printf("eval %s (trained as %s): %d episodes, %d reached the goal\n",
              ctx.job.params.value("evaluated_as", spec.nav.controller).c_str(), spec.nav.controller.c_str(), n, goals);
  ctx.progress.finish();
}

}  // namespace runner
