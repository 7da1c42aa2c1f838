// A scripted go-to-goal controller with obstacle avoidance from ground-truth
// geometry: A* on the inflated free-space grid (the human blocked out when
// near), pure-pursuit steering, slowing down near obstacles and the human.
// `runner sim` drives episodes with it to record the perception dataset.
#pragma once

#include <cstdint>
#include <vector>

#include "world2d/world2d.h"

namespace world2d {

struct ScriptedParams {
  double lookahead_m = 0.45;
  double clearance_m = 0.14;      // extra inflation beyond the robot radius
  double heading_gain = 2.5;      // omega = gain * heading error
  double turn_in_place_rad = 1.0; // rotate without driving above this error
  double slow_clearance_m = 0.10; // slow down when obstacles are this close
  double human_slow_m = 0.8;      // slow down when the human is this close ahead
  double human_block_m = 0.35;    // the human's disc is grown by this for re-planning
  int replan_every_steps = 10;
  int replan_near_human_steps = 2;  // when the human is within 3 m
  double human_predict_s = 1.0;     // block where the human will be
  double max_detour_m = 2.0;        // longest extra way round the human
};

class ScriptedController {
 public:
  explicit ScriptedController(ScriptedParams params = {});
  // The action for the episode's current state. Starts a new plan when the
  // episode was reset (step 0) or the goal changed.
  Action act(const Episode& episode);
  const std::vector<Vec2>& path() const { return path_; }

 private:
  void replan(const Episode& episode, bool with_human);
  ScriptedParams params_;
  uint64_t grid_scene_hash_ = 0;
  OccupancyGrid grid_;
  std::vector<Vec2> path_;
  size_t progress_ = 0;
  Vec2 goal_;
  int last_plan_step_ = -1000;
  std::vector<Vec2> base_plan_;  // without the human
  int base_plan_step_ = 0;
  Vec2 base_goal_;
};

}  // namespace world2d
