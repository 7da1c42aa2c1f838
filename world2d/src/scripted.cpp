#include "world2d/scripted.h"

#include <algorithm>
#include <cmath>

#include "geometry.h"

namespace world2d {

using namespace geom;

namespace {
double length(const std::vector<Vec2>& path) {
  double l = 0.0;
  for (size_t i = 1; i < path.size(); ++i) l += norm(path[i] - path[i - 1]);
  return l;
}
}  // namespace

ScriptedController::ScriptedController(ScriptedParams params) : params_(params) {}

void ScriptedController::replan(const Episode& ep, bool with_human) {
  if (grid_scene_hash_ != ep.scene_hash() || grid_.width() == 0) {
    grid_ = OccupancyGrid::build(ep.scene(), kRobotRadius_m + params_.clearance_m);
    grid_scene_hash_ = ep.scene_hash();
  }
  const Pose2 p = ep.robot_pose();
  // The plan without the human changes slowly; it is renewed at the slow rate
  // only, so that re-planning round a near human costs one A* search.
  if (base_plan_.empty() || ep.step_index() == 0 || ep.step_index() < base_plan_step_ ||
      ep.step_index() - base_plan_step_ >= params_.replan_every_steps || norm(ep.goal() - base_goal_) > 1e-9) {
    base_plan_ = plan_path(grid_, {p.x, p.y}, ep.goal());
    base_plan_step_ = ep.step_index();
    base_goal_ = ep.goal();
  }
  std::vector<Vec2> plan = base_plan_;
  if (with_human && !plan.empty()) {
    // Keep well clear of the human if that costs little; otherwise pass closer
    // rather than take a long detour (another door, round the house).
    const Vec2 h = ep.human_position(), v = ep.human_velocity();
    const double base_length = length(plan);
    for (const double extra : {params_.human_block_m, 0.5 * params_.human_block_m, 0.06}) {
      OccupancyGrid g = grid_;
      for (int i = 0; i <= 4; ++i) {  // where the human is and walks to
        const double t = params_.human_predict_s * i / 4.0;
        g.block_disc(h + t * v, kHumanRadius_m + kRobotRadius_m + extra);
      }
      // Round a standing human the tightest pass is taken whatever its length:
      // the straight plan runs through the human and waiting would not help.
      const bool standing = norm(v) < 0.05;
      const bool any_length = extra == 0.06 && standing;
      // Grid paths run up to ~8% longer than their shortened form.
      const double bound = any_length ? 1e300 : 1.1 * (base_length + params_.max_detour_m) + 0.5;
      std::vector<Vec2> around = plan_path(g, {p.x, p.y}, ep.goal(), bound);
      if (!around.empty() && (any_length || length(around) <= base_length + params_.max_detour_m)) {
        plan = std::move(around);
        break;
      }
    }
  }
  // Without any plan, head straight for the goal; the safety slow-down still acts.
  if (plan.empty()) plan = {{p.x, p.y}, ep.goal()};
  path_ = std::move(plan);
  progress_ = 0;
  last_plan_step_ = ep.step_index();
}

Action ScriptedController::act(const Episode& ep) {
  const Pose2 pose = ep.robot_pose();
  const Vec2 pos{pose.x, pose.y};
  const Vec2 goal = ep.goal();
  const bool human_near = ep.human_present() && norm(ep.human_position() - pos) < 3.0;
  if (ep.step_index() == 0 || norm(goal - goal_) > 1e-9 || path_.empty() ||
      ep.step_index() - last_plan_step_ >=
          (human_near ? params_.replan_near_human_steps : params_.replan_every_steps)) {
    goal_ = goal;
    replan(ep, human_near);
  }
  // Progress along the path: the segment nearest to the robot, never backwards.
  size_t best = progress_;
  double best_d = 1e300;
  for (size_t i = progress_; i + 1 < path_.size(); ++i) {
    const double d = distance_to_segment(pos, path_[i], path_[i + 1]);
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  progress_ = best;
  // Look-ahead point: walk the path from the projection on segment `best`.
  Vec2 target = path_.back();
  if (progress_ + 1 < path_.size()) {
    Vec2 from = closest_on_segment(pos, path_[progress_], path_[progress_ + 1]);
    double left = params_.lookahead_m;
    for (size_t i = progress_; i + 1 < path_.size(); ++i) {
      const Vec2 a = i == progress_ ? from : path_[i];
      const double len = norm(path_[i + 1] - a);
      if (len >= left) {
        target = a + (left / len) * (path_[i + 1] - a);
        break;
      }
      left -= len;
    }
  }
  const Polar rel = relative_polar(pose, target);
  Action a;
  a.omega_rps = params_.heading_gain * rel.bearing_rad;
  const double err = std::abs(rel.bearing_rad);
  a.v_mps = err > params_.turn_in_place_rad ? 0.0 : kMaxLinear_mps * std::cos(err);
  const double clearance = distance_to_obstacles(ep.scene(), pos) - kRobotRadius_m;
  a.v_mps *= std::clamp(clearance / params_.slow_clearance_m, 0.5, 1.0);
  if (ep.human_present()) {
    // Slow down only for a human in the swept lane ahead; one beside the
    // lane is passed at speed (the plan already keeps clear of it).
    const Polar h = relative_polar(pose, ep.human_position());
    const double ahead = h.distance_m * std::cos(h.bearing_rad);
    const double lateral = std::abs(h.distance_m * std::sin(h.bearing_rad));
    const double gap = ahead - kHumanRadius_m - kRobotRadius_m;
    if (ahead > 0.0 && lateral < kHumanRadius_m + kRobotRadius_m + 0.04 && gap < params_.human_slow_m) {
      a.v_mps *= std::clamp((gap - 0.08) / params_.human_slow_m, 0.0, 1.0);
    }
  }
  const double d_goal = norm(goal - pos);
  a.v_mps = std::min(a.v_mps, 0.25 + d_goal);
  return clip_action(a);
}

}  // namespace world2d
