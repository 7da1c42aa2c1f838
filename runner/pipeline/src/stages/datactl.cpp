// The `datactl` stage: the TD3 obstacle-avoidance controller that records
// the depth datasets (datactl.h says why its state is what it is). Outputs as
// a train job's: agent.ckpt, training.csv, episodes.csv, episodes.mcap.
#include "datactl.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/hash.h"
#include "engine/graph.h"
#include "plan.h"
#include "sim.h"
#include "job_names.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

std::vector<float> datactl_state(const Observation& obs, const raycast::CameraSpec& camera, const DatactlState& st) {
  const std::vector<float> scan = obstacle_scan(obs.depth_m, camera);
  std::vector<float> s(size_t(st.bins), 1.0f);
  for (size_t col = 0; col < scan.size(); ++col) {
    float& bin = s[col * size_t(st.bins) / scan.size()];
    bin = std::min(bin, std::min(scan[col], st.range_m) / st.range_m);
  }
  s.push_back(float(obs.goal.distance_m) / st.range_m);
  s.push_back(float(obs.goal.bearing_rad / std::numbers::pi));
  return s;
}

DatactlSpec datactl_spec_from_params(const json& p, const fs::path& manifest_dir) {
  DatactlSpec d;
  NavSpec& n = d.train.nav;
  for (const json& ref : p.at("scenes")) n.scenes.push_back(load_scene_ref(ref, manifest_dir));
  n.human_modes = p.at("human_modes").get<std::vector<int>>();
  n.seed = p.at("seed").get<uint64_t>();
  n.controller = "datactl";
  n.camera_hfov_deg = p.at("camera_hfov_deg").get<double>();
  n.max_steps = p.at("max_steps").get<int>();
  n.reward = reward_from_params(p.at("reward"));
  d.state.bins = p.at("bins").get<int>();
  settings::read_params(p.at("td3"), td3_params(), d.train.td3);
  d.train.td3.state_dim = d.state.dim();
  d.train.td3.seed = common::stream_key(n.seed, "datactl/agent");
  settings::read_params(p, train_loop_params(), static_cast<TrainLoop&>(d.train));
  return d;
}

Controller datactl_controller(learn::Td3Agent& agent, const DatactlSpec& spec) {
  const raycast::CameraSpec camera = camera_spec(spec.train.nav);
  return [&agent, camera, state = spec.state](const world2d::Episode&, const Observation& obs) {
    const std::vector<float> a = agent.act(datactl_state(obs, camera, state), nullptr);
    return world2d::from_normalized(a[0], a[1]);
  };
}

TrainedDatactl load_datactl(const fs::path& dir, const fs::path& manifest_dir) {
  TrainedDatactl t{datactl_spec_from_params(json::parse(read_file(dir / "meta.json")).at("params"), manifest_dir),
                   nullptr};
  t.agent = std::make_unique<learn::Td3Agent>(t.spec.train.td3);
  t.agent->load(dir / "agent.ckpt");
  return t;
}

DatactlRates evaluate_datactl(const DatactlSpec& spec, uint64_t seed, int episodes, const Controller& controller) {
  DatactlRates rates;
  for (const world2d::Scene& scene : spec.train.nav.scenes) {
    for (int mode : spec.train.nav.human_modes) {
      SimSpec sim;
      sim.scene = scene;
      sim.seed = seed;
      sim.human_mode = mode;
      sim.max_steps = spec.train.nav.max_steps;
      sim.camera_hfov_deg = spec.train.nav.camera_hfov_deg;
      for (int k = 0; k < episodes; ++k) {
        const world2d::Termination outcome = simulate_one(sim, k, {}, controller).outcome;
        ++rates.episodes;
        rates.success += outcome == world2d::Termination::goal;
        rates.collision += outcome == world2d::Termination::collision;
        rates.timeout += outcome == world2d::Termination::timeout;
      }
    }
  }
  return rates;
}

void run_datactl_stage(StageContext& ctx) {
  const DatactlSpec spec = datactl_spec_from_params(ctx.job.params, ctx.manifest_dir);
  learn::Td3Agent agent(spec.train.td3);
  const raycast::CameraSpec camera = camera_spec(spec.train.nav);
  train_agent(
      ctx, spec.train, agent, [&](const Observation& obs, const world2d::Action&, bool) { return datactl_state(obs, camera, spec.state); },
      [&](const StepRecord& step, const world2d::Episode& episode) {
        return spec.train.progress_reward * (step.goal.distance_m - episode.relative_goal().distance_m);
      });
}

DatactlSettings::DatactlSettings() {
  loop.steps = 20000;
  td3.lr_actor = 1e-3;
  td3.lr_critic = 1e-3;
  td3.lambda_rl = 1.0;
  td3.lambda_bc = 0.0;
  td3.batch_demo = 0;
}

namespace {

const settings::Fields<DatactlSettings>& datactl_fields() {
  using settings::field;
  using D = DatactlSettings;
  using L = TrainLoop;
  using T = learn::Td3Config;
  static const settings::Fields<D> f = {
      field("steps", &D::loop, &L::steps,
            "environment steps of the TD3 data controller's training (sim.controller = td3)", 1, 100000000),
      field("warmup_steps", &D::loop, &L::warmup_steps, "random-action steps before the first update (paper: 5e3)",
            0, 100000000),
      field("scene_change_every", &D::loop, &L::scene_change_every, "episodes between scene changes (paper: 50)", 1,
            1000000),
      field("max_steps", &D::max_steps, "N_ep of the data controller's training episodes", 1, 100000),
      field("bins", &D::bins, "column bins of the depth frame; each gives its nearest obstacle to the state", 1, 128),
      field("progress_reward", &D::progress_reward,
            "reward per metre of progress towards the goal, added to the terminal rewards in the data controller's "
            "training (0: the terminal rewards only)", 0.0, 1000.0),
      field("collision_reward", &D::reward, &world2d::RewardParams::collision,
            "reward on a collision in the data controller's training (reward.collision is the navigation "
            "controller's)", -1000.0, 0.0),
      field("goal_reward", &D::reward, &world2d::RewardParams::goal,
            "reward on reaching the goal in the data controller's training", 0.0, 1000.0),
      field("timeout_reward", &D::reward, &world2d::RewardParams::timeout,
            "reward on a timeout in the data controller's training", -1000.0, 0.0),
      field("hidden", &D::td3, &T::hidden, "hidden layer sizes of actor and critics", 1, 4096),
      field("lr_actor", &D::td3, &T::lr_actor,
            "actor learning rate (Table I's 1e-4 and 8e-4 are the navigation controller's: at this budget they learn "
            "far slower, runner/README.md)", 1e-8, 1.0),
      field("lr_critic", &D::td3, &T::lr_critic, "critic learning rate", 1e-8, 1.0),
      field("gamma", &D::td3, &T::gamma, "discount (paper Table I)", 0.0, 1.0),
      field("tau", &D::td3, &T::tau, "Polyak factor of the target networks", 0.0, 1.0),
      field("policy_delay", &D::td3, &T::policy_delay, "critic updates per actor update", 1, 100),
      field("target_noise", &D::td3, &T::target_noise, "target policy noise (paper Table I)", 0.0, 2.0),
      field("exploration_noise", &D::td3, &T::exploration_noise, "exploration noise (paper Table I)", 0.0, 2.0),
      field("batch", &D::td3, &T::batch_experience, "experience batch (paper: 64)", 1, 100000),
      field("replay_capacity", &D::td3, &T::replay_capacity, "experience buffer size (paper: 2e5)", 1, 100000000),
  };
  return f;
}

}  // namespace

void datactl_keys(Schema& schema) { settings::append_keys(schema, "datactl", datactl_fields()); }
void read_datactl_settings(const Manifest& m, DatactlSettings& s) { settings::read(m, "datactl", datactl_fields(), s); }

// One data controller per data source (sim.controller = "td3"), for the sim
// jobs of that camera and those scenes to drive with.
void plan_datactl(Planner& p, const DataSource& source) {
  const double fov = source.fov;
  const DatactlSettings& d = p.s.datactl;
  if (p.s.sim.episodes == 0 || p.s.sim.controller != "td3") return;
  Job job;
  job.stage = "datactl";
  job.name = fov == p.sim_fov ? "datactl" : "datactl/" + job_names::fov_tag(fov);
  if (!source.scene_set.empty()) job.name += "/" + job_names::scene_set_tag(source.scene_set);
  // The agent's settings go to td3 (as a train job's), the others stay outside.
  settings::write_params(d.loop, train_loop_params(), job.params);
  job.params["max_steps"] = d.max_steps;
  job.params["bins"] = d.bins;
  job.params["progress_reward"] = d.progress_reward;  // always: the datactl's shaping, unlike train's
  settings::write_params(d.td3, td3_params(), job.params["td3"]);
  job.params["seed"] = p.seed;
  job.params["scenes"] = p.scene_refs_of(source);
  job.params["human_modes"] = p.s.sim.human_modes;
  job.params["camera_hfov_deg"] = fov;
  job.params["reward"] = reward_params(d.reward);
  p.datactl_jobs[source] = p.g.add(std::move(job)).name;
}

}  // namespace runner
