// Rolling out one episode: world2d steps, the depth camera renders and
// detects, a controller picks the action. Every job kind that runs episodes
// (sim, dataset, training, evaluation, replay) goes through here, so a
// replayed episode re-creates exactly what the job did.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "pipeline/observation.h"
#include "raycast/raycast.h"
#include "world2d/world2d.h"

namespace runner {

// The band of heights a pixel's hit must lie in to be an obstacle: below it
// is floor, above it ceiling or out of the robot's way.
inline constexpr double kObstacleFloorMargin_m = 0.05;
inline constexpr double kObstacleMaxHeight_m = 1.9;

// The depth frame as a 1D laser scan: per column (left to right), the least
// z-depth of the column's pixels whose hit lies in the obstacle band (its
// height follows from the pixel's ray and depth); camera.max_range_m where
// none does. Else the floor in the lower rows would be the nearest thing in
// every column.
std::vector<float> obstacle_scan(std::span<const float> depth_m, const raycast::CameraSpec& camera);

// The policy's normalized action in [-1, 1]^2 for a command: the inverse of
// world2d::from_normalized.
inline std::pair<double, double> to_normalized(const world2d::Action& a) {
  return {a.v_mps / world2d::kMaxLinear_mps * 2.0 - 1.0, a.omega_rps / world2d::kMaxAngular_rps};
}

struct StepRecord {
  double t_s = 0.0;  // time of the observation
  world2d::Pose2 robot;
  bool human_present = false;
  world2d::Vec2 human;
  raycast::HumanDetection detection;
  world2d::Polar goal;
  world2d::Action action;  // what the controller chose after this observation
  double reward = 0.0;     // for that action
  uint64_t observation_hash = 0;
};

struct EpisodeRecord {
  int index = 0;
  uint64_t rng_key = 0;
  world2d::HumanMode human_mode = world2d::HumanMode::absent;
  world2d::Pose2 start;
  world2d::Vec2 goal;
  std::vector<StepRecord> steps;
  world2d::Pose2 final_robot;
  world2d::Vec2 final_human;
  world2d::Termination outcome = world2d::Termination::none;
  world2d::Collision collided_with;
  double return_sum = 0.0;
};

using Controller = std::function<world2d::Action(const world2d::Episode&, const Observation&)>;
// Called after each step with the observation that led to it (e.g. to keep depth frames).
using StepHook = std::function<void(const StepRecord&, const Observation&)>;
// Called once after the reset, with the episode's start, goal, mode and key.
using StartHook = std::function<void(const EpisodeRecord&)>;

// Resets `episode` with (scene, rng key, spec) and runs it to its end; the
// record (and what the start hook sees) carries the episode's index in its job.
EpisodeRecord rollout(world2d::Episode& episode, raycast::DepthCamera& camera, const world2d::Scene& scene,
                      int index, uint64_t rng_key, const world2d::EpisodeSpec& spec, const Controller& controller,
                      const StepHook& hook = {}, const StartHook& on_start = {});

}  // namespace runner
