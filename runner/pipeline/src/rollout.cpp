#include "rollout.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/hash.h"

namespace runner {

std::vector<float> obstacle_scan(std::span<const float> depth_m, const raycast::CameraSpec& camera) {
  const int w = camera.width, h = camera.height;
  const double tan_half_v = std::tan(camera.hfov_deg * std::numbers::pi / 360.0) * h / w;
  std::vector<float> nearest(size_t(w), float(camera.max_range_m));
  for (int row = 0; row < h; ++row) {
    // The ray's rise per metre of depth, as the camera casts it.
    const double up = (1.0 - 2.0 * (row + 0.5) / h) * tan_half_v;
    for (int col = 0; col < w; ++col) {
      const float z = depth_m[size_t(row) * size_t(w) + size_t(col)];
      const double height_m = camera.mount_height_m + z * up;
      if (height_m < kObstacleFloorMargin_m || height_m > kObstacleMaxHeight_m) continue;
      nearest[size_t(col)] = std::min(nearest[size_t(col)], z);
    }
  }
  return nearest;
}

uint64_t observation_hash(const Observation& obs) {
  uint64_t h = common::xxh64(obs.depth_m.data(), obs.depth_m.size() * sizeof(float), 0);
  const double det[3] = {double(obs.human.k_H), obs.human.d_H_m, obs.human.delta_alpha_H_rad};
  h = common::xxh64(det, sizeof det, h);
  const double goal[2] = {obs.goal.distance_m, obs.goal.bearing_rad};
  return common::xxh64(goal, sizeof goal, h);
}

void observe(const world2d::Episode& episode, raycast::DepthCamera& camera, Observation& obs) {
  const world2d::Pose2 pose = episode.robot_pose();
  const raycast::HumanInView human{episode.human_present(), episode.human_position().x, episode.human_position().y};
  obs.depth_m.resize(size_t(camera.pixel_count()));
  camera.render(pose, human, obs.depth_m);
  obs.human = camera.detect_human(pose, human);
  obs.goal = episode.relative_goal();
  obs.odometry = pose;
}

EpisodeRecord rollout(world2d::Episode& episode, raycast::DepthCamera& camera, const world2d::Scene& scene,
                      int index, uint64_t rng_key, const world2d::EpisodeSpec& spec, const Controller& controller,
                      const StepHook& hook, const StartHook& on_start) {
  episode.reset(scene, common::Rng(rng_key), spec);
  EpisodeRecord rec;
  rec.index = index;
  rec.rng_key = rng_key;
  rec.human_mode = spec.human_mode;
  rec.start = episode.start();
  rec.goal = episode.goal();
  if (on_start) on_start(rec);
  Observation obs;
  while (!episode.done()) {
    observe(episode, camera, obs);
    const world2d::Pose2 pose = episode.robot_pose();

    StepRecord step;
    step.t_s = episode.time_s();
    step.robot = pose;
    step.human_present = episode.human_present();
    step.human = episode.human_position();
    step.detection = obs.human;
    step.goal = obs.goal;
    step.observation_hash = observation_hash(obs);
    step.action = controller(episode, obs);
    const world2d::StepResult result = episode.step(step.action);
    step.reward = result.reward;
    rec.return_sum += result.reward;
    if (result.done()) rec.collided_with = result.collided_with;
    if (hook) hook(step, obs);
    rec.steps.push_back(step);
  }
  rec.final_robot = episode.robot_pose();
  rec.final_human = episode.human_position();
  rec.outcome = episode.termination();
  return rec;
}

}  // namespace runner
