// Environment steps per second as training sees them (docs/design.md section 8:
// >= 800 /s on one core): world2d physics and the walking human, the depth
// frame, human detection, and the VAE encoding of the state. Also each part
// alone, so the budget is visible. Prints medians of 5 repeats.
//   env_bench [--steps N] [--scene NAME]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "learn/vae.h"
#include "navstate.h"
#include "rollout.h"

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

template <class F>
double rate(int n, F&& body) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) body(i);
  return n / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  int steps = 2000;
  std::string scene_name = "living_room";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--steps")) steps = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--scene")) scene_name = argv[i + 1];
  }
  const world2d::Scene scene =
      world2d::load_scene_by_name(std::string(PERNAV_SOURCE_DIR) + "/experiments/scenes", scene_name);
  raycast::DepthCamera camera(scene);
  learn::BetaVae vae(learn::VaeConfig{});
  runner::StateSpec state_spec;
  runner::StateBuilder states(vae, state_spec);
  world2d::Episode episode;
  common::Rng actions(1, "bench/actions");
  int episode_index = 0;
  auto reset = [&] {
    world2d::EpisodeSpec spec;
    spec.human_mode = world2d::HumanMode::towards_robot;
    episode.reset(scene, common::Rng(1, "bench/episode", uint64_t(episode_index++)), spec);
  };
  runner::Observation obs;
  obs.depth_m.resize(size_t(camera.pixel_count()));

  auto full_step = [&](int) {
    if (episode.done()) reset();
    const world2d::Pose2 pose = episode.robot_pose();
    const raycast::HumanInView human{episode.human_present(), episode.human_position().x, episode.human_position().y};
    camera.render(pose, human, obs.depth_m);
    obs.human = camera.detect_human(pose, human);
    obs.goal = episode.relative_goal();
    const std::vector<float> s = states.next(obs, world2d::Action{});
    (void)s;
    episode.step(world2d::from_normalized(actions.uniform(-1, 1), actions.uniform(-1, 1)));
  };
  auto world_step = [&](int) {
    if (episode.done()) reset();
    episode.step(world2d::from_normalized(actions.uniform(-1, 1), actions.uniform(-1, 1)));
  };
  auto render_only = [&](int i) {
    const world2d::Pose2 pose{2.0 + 0.001 * (i % 100), 2.5, 0.3};
    camera.render(pose, {true, 4.0, 3.0 + 0.001 * (i % 50)}, obs.depth_m);
  };
  auto encode_only = [&](int) { (void)states.next(obs, world2d::Action{}); };
  // S-LSTM adds the predictor over the episode's last 5 steps to every state.
  const learn::Predictor predictor(learn::PredictorConfig{});
  runner::StateSpec lstm_spec;
  lstm_spec.predicted_pose = true;
  runner::StateBuilder lstm_states(vae, lstm_spec, &predictor);
  auto lstm_state = [&](int) { (void)lstm_states.next(obs, world2d::Action{}); };

  const std::vector<std::pair<const char*, std::function<void(int)>>> cases = {
      {"environment step (physics, human, depth, detection, VAE state)", full_step},
      {"  world2d step only (physics, walking human)", world_step},
      {"  depth frame only (human moving)", render_only},
      {"  VAE state only (encode batch 1 + polar terms)", encode_only},
      {"  S-LSTM state only (VAE state + predictor, batch 1)", lstm_state}};
  std::printf("env_bench: scene %s, %d steps per repeat, median of 5 repeats, one thread\n", scene_name.c_str(),
              steps);
  for (const auto& [name, body] : cases) {
    reset();
    body(0);
    std::vector<double> rates;
    for (int r = 0; r < 5; ++r) rates.push_back(rate(steps, body));
    std::printf("%-66s %10.0f /s\n", name, median(rates));
  }
  return 0;
}
