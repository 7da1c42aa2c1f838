// What the robot perceives at one step, as every stage that runs episodes
// observes and hashes it (rollout.h); public so that the Python module and
// the runner observe with the same code and log the same hashes.
#pragma once

#include <cstdint>
#include <vector>

#include "raycast/raycast.h"
#include "world2d/world2d.h"

namespace runner {

// What the robot perceives at one step (before it acts).
struct Observation {
  std::vector<float> depth_m;  // clean frame
  raycast::HumanDetection human;
  world2d::Polar goal;
  // The robot's pose as drift-free wheel odometry would give it (the world's
  // pose). Only the obstacle memory reads it (navstate.h); not hashed, so
  // observation hashes stay as they were.
  world2d::Pose2 odometry;
};

// The hash of an observation: depth bytes, then detection, then goal.
uint64_t observation_hash(const Observation& obs);

// What the robot perceives in the episode's present state (also after its
// last step: the next state of a transition that a time limit cut off).
void observe(const world2d::Episode& episode, raycast::DepthCamera& camera, Observation& obs);

}  // namespace runner
