#include "navstate.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace runner {

std::vector<float> predictor_step(bool seen, double d_H_m, double delta_alpha_H_rad, const world2d::Action& last_action,
                                  std::span<const float> latent) {
  const auto [a0, a1] = to_normalized(last_action);
  std::vector<float> step = {seen ? float(d_H_m) : -1.0f, seen ? float(delta_alpha_H_rad) : 0.0f, float(a0), float(a1)};
  step.insert(step.end(), latent.begin(), latent.end());
  return step;
}

void predictor_input(const std::deque<std::vector<float>>& steps, int history, std::span<float> column) {
  const size_t n = steps.front().size();
  const int pad = history - int(steps.size());
  for (int t = 0; t < history; ++t) {
    const std::vector<float>& s = steps[size_t(std::max(0, t - pad))];
    std::copy(s.begin(), s.end(), column.begin() + long(size_t(t) * n));
  }
}

void write_goal(const StateSpec& spec, const world2d::Polar& goal, std::span<float> state) {
  size_t i = size_t(spec.latent);
  if (spec.goal_distance) state[i++] = float(goal.distance_m) / spec.distance_scale_m;
  state[i] = float(goal.bearing_rad) / float(std::numbers::pi);
}

StateBuilder::StateBuilder(learn::BetaVae& vae, const StateSpec& spec, const learn::Predictor* predictor)
    : vae_(vae), spec_(spec), predictor_(predictor) {
  if (spec.predicted_pose && !predictor) throw std::invalid_argument("StateBuilder: S-LSTM needs the predictor");
  if (predictor && predictor->config().latent != spec.latent) {
    throw std::invalid_argument("StateBuilder: the predictor's latent size " + std::to_string(predictor->config().latent) +
                                " is not the state's " + std::to_string(spec.latent));
  }
}

std::vector<float> StateBuilder::next(const Observation& obs, const world2d::Action& last_action) {
  learn::MatF frame(vae_.frame_size(), 1);
  learn::depth_input(vae_.config(), obs.depth_m, std::span<float>(frame.data(), size_t(frame.size())));
  const learn::MatF latent = vae_.encode(frame);
  std::vector<float> s(latent.data(), latent.data() + latent.size());
  s.resize(s.size() + (spec_.goal_distance ? 2 : 1));
  write_goal(spec_, obs.goal, s);
  const float pi = float(std::numbers::pi);
  const bool seen = spec_.human_detection && obs.human.k_H == 1;
  s.push_back(seen ? 1.0f : 0.0f);
  s.push_back((seen ? float(obs.human.d_H_m) : -1.0f) / spec_.distance_scale_m);
  s.push_back(seen ? float(obs.human.delta_alpha_H_rad) / pi : 0.0f);
  if (spec_.predicted_pose) append_predicted_pose(seen, obs, last_action, latent, s);
  if (spec_.memory_lag_steps > 0) append_memory(latent, last_action, s);
  if (spec_.obstacle_memory_steps > 0) append_obstacle_memory(obs, s);
  if (spec_.time_budget_steps > 0) s.push_back(std::max(0.0f, 1.0f - float(steps_) / float(spec_.time_budget_steps)));
  ++steps_;
  return s;
}

void StateBuilder::append_memory(const learn::MatF& latent, const world2d::Action& last_action, std::vector<float>& s) {
  const bool first = past_latents_.empty();
  past_latents_.emplace_back(latent.data(), latent.data() + latent.size());
  if (int(past_latents_.size()) > spec_.memory_lag_steps + 1) past_latents_.pop_front();
  const std::vector<float>& lagged = past_latents_.front();
  s.insert(s.end(), lagged.begin(), lagged.end());
  const auto [a0, a1] = to_normalized(first ? world2d::Action{} : last_action);
  s.push_back(float(a0));
  s.push_back(float(a1));
}

namespace {

// The obstacle scan's hits of one frame, in the odometry frame.
std::vector<world2d::Vec2> placed_hits(const Observation& obs, const raycast::CameraSpec& camera) {
  const std::vector<float> scan = obstacle_scan(obs.depth_m, camera);
  const double tan_half_h = std::tan(camera.hfov_deg * std::numbers::pi / 360.0);
  const world2d::Pose2& pose = obs.odometry;
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  std::vector<world2d::Vec2> hits;
  for (size_t col = 0; col < scan.size(); ++col) {
    const double z = scan[col];
    if (z >= camera.max_range_m) continue;
    // Column 0 is the leftmost, that is +y in the robot's frame.
    const double left = (1.0 - 2.0 * (double(col) + 0.5) / double(scan.size())) * tan_half_h * z;
    hits.push_back({pose.x + c * z - s * left, pose.y + s * z + c * left});
  }
  return hits;
}

}  // namespace

void StateBuilder::append_obstacle_memory(const Observation& obs, std::vector<float>& s) {
  past_scans_.push_back(placed_hits(obs, spec_.camera));
  if (int(past_scans_.size()) > spec_.obstacle_memory_steps + 1) past_scans_.pop_front();
  const world2d::Pose2& pose = obs.odometry;
  const double c = std::cos(pose.yaw), sn = std::sin(pose.yaw);
  const double sector_rad = 2.0 * std::numbers::pi / kObstacleSectors;
  std::array<float, kObstacleSectors> nearest;
  nearest.fill(1.0f);
  for (const std::vector<world2d::Vec2>& frame : past_scans_) {
    for (const world2d::Vec2& p : frame) {
      const double dx = p.x - pose.x, dy = p.y - pose.y;
      const double range_m = std::hypot(dx, dy);
      if (range_m >= kObstacleMemoryRange_m) continue;
      // The bearing in the robot's frame, from -pi (behind) counter-clockwise.
      const double bearing = std::atan2(-sn * dx + c * dy, c * dx + sn * dy);
      const int k = std::clamp(int((bearing + std::numbers::pi) / sector_rad), 0, kObstacleSectors - 1);
      nearest[size_t(k)] = std::min(nearest[size_t(k)], float(range_m / kObstacleMemoryRange_m));
    }
  }
  s.insert(s.end(), nearest.begin(), nearest.end());
}

void StateBuilder::append_predicted_pose(bool seen, const Observation& obs, const world2d::Action& last_action,
                                         const learn::MatF& latent, std::vector<float>& s) {
  const float pi = float(std::numbers::pi);
  const learn::PredictorConfig& c = predictor_->config();
  window_.push_back(predictor_step(seen, obs.human.d_H_m, obs.human.delta_alpha_H_rad,
                                   window_.empty() ? world2d::Action{} : last_action,
                                   std::span<const float>(latent.data(), size_t(latent.size()))));
  if (int(window_.size()) > c.history) window_.pop_front();
  learn::MatF input(c.input_size(), 1);
  predictor_input(window_, c.history, std::span<float>(input.data(), size_t(input.size())));
  const learn::Prediction p = predictor_->predict(input);
  s.push_back(p.pose(0, 0) / spec_.distance_scale_m);
  s.push_back(p.pose(1, 0) / pi);
}

}  // namespace runner
