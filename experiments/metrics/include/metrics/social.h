// Outcome rates and social-navigation metrics over evaluation episodes
// (paper Sec. V, docs/design.md section 5). Plain structs in, plain structs out.
//
// Definitions (also in experiments/metrics/README.md):
// - Rates: share of episodes per outcome, with the Wilson score interval at
//   95 % (z = 1.959963984540054). Collisions are split by what was hit.
// - Path length: sum of the robot's step lengths |p_{k+1} - p_k| (m).
// - Time to goal: t_last - t_first of a successful episode (s); none else.
// - Distance to the human: surface to surface (clearance), i.e. the
//   centre-to-centre distance minus the robot's and the human's radius
//   (0.18 m and 0.25 m by default), at steps where the human is present.
//   The minimum centre-to-centre distance is reported too.
// - Personal-space intrusions (Hall's proxemic zones): share of the steps
//   with the human present whose clearance is < 0.45 m (intimate) or
//   < 1.2 m (personal; includes intimate).
// - Path irregularity (Guzzi et al. 2013, as in social-navigation
//   benchmarks): the total heading change sum_k |wrap(yaw_{k+1} - yaw_k)|
//   beyond the one turn needed to face the goal from the start,
//   |wrap(atan2(goal - p_0) - yaw_0)|, per metre of path (rad/m); clamped
//   at 0, and 0 for a path shorter than 1 mm.
// - Jerk: the third derivative of position by third divided differences
//   of four consecutive samples (any spacing; at dt it is
//   (p3 - 3 p2 + 3 p1 - p0) / dt^3); mean of its norm (m/s^3) over the
//   episode; none for fewer than 4 samples.
// Bad input (empty robot trajectory, non-finite values, time not strictly
// increasing, a human trajectory of another length than the robot's):
// std::invalid_argument naming the episode index and the sample.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace metrics {

struct RobotSample {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
};

struct HumanSample {
  bool present = false;
  double x_m = 0.0;
  double y_m = 0.0;
};

enum class Outcome { success, collision, timeout };
enum class CollisionWith { none, wall, furniture, human };
const char* to_string(Outcome o);
Outcome outcome_from_string(const std::string& name);  // the inverse of to_string; throws std::invalid_argument
const char* to_string(CollisionWith c);

struct EpisodeRecord {
  std::vector<RobotSample> robot;  // one per control step, from the start state
  std::vector<HumanSample> human;  // empty (no human) or one per robot sample
  Outcome outcome = Outcome::timeout;
  CollisionWith collided_with = CollisionWith::none;  // set iff outcome == collision
  double goal_x_m = 0.0;
  double goal_y_m = 0.0;
  double robot_radius_m = 0.18;
  double human_radius_m = 0.25;
};

struct EpisodeMetrics {
  double path_length_m = 0.0;
  std::optional<double> time_to_goal_s;       // successful episodes only
  std::size_t steps_with_human = 0;
  std::optional<double> min_clearance_m;      // surface to surface; human present at some step
  std::optional<double> min_centre_distance_m;
  double intimate_share = 0.0;                // of steps_with_human; 0 if none
  double personal_share = 0.0;
  double path_irregularity_rad_per_m = 0.0;
  std::optional<double> mean_jerk_m_per_s3;   // at least 4 samples
};

inline constexpr double kIntimateZone_m = 0.45;
inline constexpr double kPersonalZone_m = 1.2;

// `index` only names the episode in error messages.
EpisodeMetrics episode_metrics(const EpisodeRecord& e, std::size_t index = 0);

struct Rate {
  std::size_t count = 0;
  std::size_t total = 0;
  double rate = 0.0;
  double lo95 = 0.0;  // Wilson score interval
  double hi95 = 0.0;
};
// std::invalid_argument if total == 0 or count > total.
Rate wilson_rate(std::size_t count, std::size_t total);

// Mean and spread of one metric over the episodes where it is defined.
struct Stat {
  std::size_t n = 0;  // 0: all other fields 0
  double mean = 0.0;
  double stddev = 0.0;  // sample standard deviation (n - 1); 0 for n = 1
  double min = 0.0;
  double max = 0.0;
};
Stat stat_of(const std::vector<double>& values);

struct EpisodeSummary {
  std::size_t episodes = 0;
  Rate success, collision, timeout;
  Rate collision_wall, collision_furniture, collision_human;  // of all episodes
  Stat path_length_m;        // all episodes
  Stat path_length_success_m;
  Stat time_to_goal_s;       // successful episodes
  Stat min_clearance_m;      // episodes with the human present
  Stat intimate_share, personal_share;  // episodes with the human present
  Stat path_irregularity_rad_per_m;
  Stat mean_jerk_m_per_s3;
};

// std::invalid_argument for no episodes, or for bad input in one (named).
EpisodeSummary summarize(const std::vector<EpisodeRecord>& episodes);

}  // namespace metrics
