// The controller's state (paper Sec. III-C): S-VAE = (l_t, d_G, delta-alpha_G,
// k_H, d_H, delta-alpha_H); VAE-NG drops d_G; human detection off (VAE-HU at
// evaluation) reads as "not seen". Distances are divided by the 6 m depth
// range and angles by pi, so every input is of order one; the "not seen"
// d_H of -1 m becomes -1/6. S-LSTM (LSTM-HP) appends the predictor's
// d_H^{t+1}, delta-alpha_H^{t+1}, scaled alike; it depends on the episode's
// last steps, so a StateBuilder follows one episode at a time.
//
// Not the paper's: with memory_lag_steps = K > 0 the state also holds the
// latent of K steps before and the last command, because the furniture the
// one-frame policies clip has mostly left the view a few steps before. At
// K = 5 it did not lift VAE-HA (docs/diagnosis.md, sixth round); beside the
// time left, K = 1 and K = 5 halve its furniture collisions alike at 60,000
// steps (ninth round): what acts is the last command, the robot's own
// lagging motion, not what left the view. At 120,000 steps VAE-HA's success
// holds (0.80 against 0.79). An episode's first K steps repeat its first
// latent; before its first command the command is the zero one.
//
// Not the paper's either: with time_budget_steps = T > 0 the state ends with
// the share of the episode's step budget left, max(0, 1 - t/T) at its t-th
// observation (t from 0). The paper's episodes end at the budget with a
// timeout penalty, which the one-frame state cannot see coming: a robot that
// stands still beside furniture sees the same state until the timeout
// (docs/diagnosis.md, eighth round). With the time left the task is Markov
// again (Pardo et al., "Time Limits in Reinforcement Learning", ICML 2018).
//
// Not the paper's either: with obstacle_memory_steps = M > 0 the state holds,
// before the time left, the nearest obstacle in each of kObstacleSectors
// equal sectors around the robot (the first centred behind it, counter-
// clockwise), over the obstacle scans (rollout.h) of this episode's last M + 1
// frames, each placed by the odometry of its frame; divided by
// kObstacleMemoryRange_m and capped at 1. Most furniture the 87-degree
// policies clip is out of view at the contact but was in view a few steps
// before (docs/diagnosis.md, fifth round), which one frame cannot hold; at
// M = 10 it did not lift VAE-HA (ninth round). The human is in the scans
// too, so a walking human leaves a trail for M steps.
#pragma once

#include <array>
#include <deque>
#include <span>
#include <vector>

#include "learn/predictor.h"
#include "learn/vae.h"
#include "rollout.h"

namespace runner {

inline constexpr int kObstacleSectors = 8;
// Collisions follow from furniture within about 0.5 m; farther obstacles are
// the latent's.
inline constexpr double kObstacleMemoryRange_m = 2.0;

struct StateSpec {
  bool goal_distance = true;    // false: VAE-NG
  bool human_detection = true;  // false: VAE-HU at evaluation
  bool predicted_pose = false;  // true: S-LSTM (LSTM-HP)
  int memory_lag_steps = 0;     // > 0: l_{t-K} and a_{t-1} appended (not the paper's)
  int time_budget_steps = 0;    // > 0: the budget's share left appended (not the paper's)
  int obstacle_memory_steps = 0;  // > 0: the obstacle memory appended (not the paper's)
  raycast::CameraSpec camera{};   // the frames' camera: the obstacle memory's bearings
  // d_G and d_H are divided by it (the paper's depth range); the depth frame
  // goes in as its VAE encodes depth (learn::depth_input).
  float distance_scale_m = 6.0f;
  int latent = 32;
  int dim() const {
    return latent + (goal_distance ? 5 : 4) + (predicted_pose ? 2 : 0) + (memory_lag_steps > 0 ? latent + 2 : 0) +
           (obstacle_memory_steps > 0 ? kObstacleSectors : 0) + (time_budget_steps > 0 ? 1 : 0);
  }
};
// The job parameter of StateSpec::memory_lag_steps (and the manifest key of
// controllers.NAME's); absent at 0, so that the paper's state keeps its keys.
inline constexpr const char* kMemoryLagSteps = "memory_lag_steps";
// The job parameter of StateSpec::time_budget_steps; absent at 0 likewise.
inline constexpr const char* kTimeBudgetSteps = "time_budget_steps";
// The job parameter of StateSpec::obstacle_memory_steps (and the manifest key
// of controllers.NAME's); absent at 0 likewise.
inline constexpr const char* kObstacleMemorySteps = "obstacle_memory_steps";

// Writes the goal's part of a state (d_G if the spec has it, delta-alpha_G),
// scaled as the state holds it. Hindsight relabelling rewrites it in place.
void write_goal(const StateSpec& spec, const world2d::Polar& goal, std::span<float> state);

// One step of the predictor's window, as learn::Predictor lays it out:
// d_H, delta-alpha_H in metres and radians ("not seen": -1 m, 0 rad, the
// state's convention), the normalized action that led to this observation
// (before an episode's first: the zero command, the robot stands), the latent.
std::vector<float> predictor_step(bool seen, double d_H_m, double delta_alpha_H_rad, const world2d::Action& last_action,
                                  std::span<const float> latent);
// The predictor's input column from an episode's last steps (oldest first, at
// most `history`): an episode's first steps have a shorter past, which is
// padded by repeating its oldest step, in training and in control alike.
void predictor_input(const std::deque<std::vector<float>>& steps, int history, std::span<float> column);

// The state of each step of one episode. reset() at every episode start;
// next() once per observation, in order.
class StateBuilder {
 public:
  // `predictor` is needed (and used) only when spec.predicted_pose.
  StateBuilder(learn::BetaVae& vae, const StateSpec& spec, const learn::Predictor* predictor = nullptr);
  void reset() {
    window_.clear();
    past_latents_.clear();
    past_scans_.clear();
    steps_ = 0;
  }
  // last_action: the command that led to `obs` (any value at an episode's
  // first observation, where the robot has not moved yet).
  std::vector<float> next(const Observation& obs, const world2d::Action& last_action);

 private:
  void append_predicted_pose(bool seen, const Observation& obs, const world2d::Action& last_action,
                             const learn::MatF& latent, std::vector<float>& s);
  void append_memory(const learn::MatF& latent, const world2d::Action& last_action, std::vector<float>& s);
  void append_obstacle_memory(const Observation& obs, std::vector<float>& s);

  learn::BetaVae& vae_;
  StateSpec spec_;
  const learn::Predictor* predictor_;
  std::deque<std::vector<float>> window_;  // this episode's last predictor steps, oldest first
  std::deque<std::vector<float>> past_latents_;  // this episode's last memory_lag_steps + 1 latents, oldest first
  // This episode's last obstacle_memory_steps + 1 scans' hits, in the odometry frame, oldest first.
  std::deque<std::vector<world2d::Vec2>> past_scans_;
  int steps_ = 0;  // observations since reset()
};

}  // namespace runner
