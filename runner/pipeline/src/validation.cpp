#include "validation.h"

#include <cmath>
#include <cstdio>

#include "common/rng.h"
#include "nav.h"

namespace runner {

ValidationSpec validation_from_params(const nlohmann::json& p) {
  ValidationSpec v;
  if (!p.contains("validation")) return v;
  const nlohmann::json& j = p.at("validation");
  v.every_steps = j.at("every_steps").get<int>();
  v.episodes = j.at("episodes").get<int>();
  v.per_demo = j.at("per_demo").get<int>();
  v.seed = j.at("seed").get<uint64_t>();
  return v;
}

std::string validation_header() {
  return "step,episode,split,episodes,success,collision,timeout,mean_speed_mps,mean_return,critic_loss,actor_loss,"
         "bc_loss,q_mean\n";
}

namespace {

struct Tally {
  int episodes = 0, success = 0, collision = 0, timeout = 0;
  double speed_sum = 0, return_sum = 0;

  void add(const EpisodeRecord& r) {
    ++episodes;
    success += r.outcome == world2d::Termination::goal;
    collision += r.outcome == world2d::Termination::collision;
    timeout += r.outcome == world2d::Termination::timeout;
    double path_m = 0;
    for (size_t i = 0; i < r.steps.size(); ++i) {
      const world2d::Pose2& a = r.steps[i].robot;
      const world2d::Pose2& b = i + 1 < r.steps.size() ? r.steps[i + 1].robot : r.final_robot;
      path_m += std::hypot(b.x - a.x, b.y - a.y);
    }
    if (!r.steps.empty()) speed_sum += path_m / (double(r.steps.size()) * world2d::kControlDt_s);
    return_sum += r.return_sum;
  }
};

std::string row(int step, int episode, const char* split, const Tally& t, const learn::Td3UpdateStats& last) {
  const double n = std::max(1, t.episodes);
  char buf[320];
  std::snprintf(buf, sizeof buf, "%d,%d,%s,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.6g,%.6g,%.6g,%.6g\n", step, episode, split,
                t.episodes, t.success / n, t.collision / n, t.timeout / n, t.speed_sum / n, t.return_sum / n,
                last.critic_loss, last.actor_loss, last.bc_loss, last.q_mean);
  return buf;
}

}  // namespace

std::string validate(const TrainSpec& spec, const std::vector<std::unique_ptr<raycast::DepthCamera>>& cameras,
                     learn::Td3Agent& agent, const PolicyState& state_of, int step, int episode,
                     const learn::Td3UpdateStats& last) {
  const ValidationSpec& v = spec.validation;
  world2d::Episode world;
  std::vector<float> action;
  const Controller policy = [&](const world2d::Episode& e, const Observation& obs) {
    const bool start = e.step_index() == 0;
    const world2d::Action previous = start ? world2d::Action{} : world2d::from_normalized(action[0], action[1]);
    action = agent.act(state_of(obs, previous, start), nullptr);
    return world2d::from_normalized(action[0], action[1]);
  };
  Tally random, scenario;
  for (size_t s = 0; s < spec.nav.scenes.size(); ++s) {
    for (int mode : v.human_modes) {
      const std::string purpose = "validation/" + spec.nav.scenes[s].name + "/mode" + std::to_string(mode);
      for (int i = 0; i < v.episodes; ++i) {
        PlannedEpisode pe;
        pe.scene = int(s);
        pe.human_mode = mode;
        pe.key = common::stream_key(v.seed, purpose, uint64_t(i));
        random.add(rollout(world, *cameras[s], spec.nav.scenes[s], i, pe.key, episode_spec(spec.nav, pe), policy));
      }
    }
  }
  for (const ScenarioDemo& d : spec.replay_demos) {
    for (int j = 0; j < v.per_demo; ++j) {
      const uint64_t key = common::stream_key(v.seed, "validation-scenario/" + d.file, uint64_t(j));
      world2d::EpisodeSpec es = d.spec;
      es.start = jittered_start(spec.nav.scenes[size_t(d.scene)], *d.spec.start, key);
      scenario.add(rollout(world, *cameras[size_t(d.scene)], spec.nav.scenes[size_t(d.scene)], j, key, es, policy));
    }
  }
  return row(step, episode, "random", random, last) +
         (scenario.episodes > 0 ? row(step, episode, "scenario", scenario, last) : std::string());
}

}  // namespace runner
