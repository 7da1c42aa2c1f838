// User demonstrations (docs/design.md section 4, paper section IV-B): a drawn robot
// path, a speed along it and the human's timed trajectory, driven in the
// simulator with analytically computed (v, omega) and checked for collisions.
// Units: metres, seconds, radians; world frame as in world2d.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "world2d/world2d.h"

namespace demos {

using world2d::Action;
using world2d::Pose2;
using world2d::TimedPoint;
using world2d::Vec2;

// ---- Limits the driving keeps ----------------------------------------------------
// Linear acceleration limit of the speed profile (the Kobuki manages about 1).
inline constexpr double kMaxAccel_mps2 = 0.5;
// The speed profile keeps kappa * v below this share of |omega| <= pi, so the
// lag compensation and the feedback have room before the robot's limit.
inline constexpr double kOmegaBudget_rps = 0.6 * world2d::kMaxAngular_rps;
// A drawn path may not turn tighter than this (a cusp would stall the robot).
inline constexpr double kMinTurnRadius_m = 0.05;
// The driven trajectory must stay this close to the drawn path.
inline constexpr double kMaxPathDeviation_m = 0.10;
// Human speeds above this are not walking: the file is rejected.
inline constexpr double kMaxHumanSpeed_mps = 2.0;
// The sampling step of the replayed human trajectory (one physics sub-step).
inline constexpr double kHumanSampleDt_s = world2d::kControlDt_s / world2d::kPhysicsSubsteps;

// A file that is malformed: what() reads "FILE:LINE: KEY: problem". Also a
// demonstration that is rejected after driving: "FILE: t=T s (step K): problem".
class DemonstrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// ---- The drawn robot path: a centripetal Catmull-Rom spline -------------------
// Passes through every control point; alpha = 1/2 knot spacing (no cusps or
// self-intersections inside a segment); end tangents from reflected phantom
// points. Tangent-continuous (C1 in the knot parameter); curvature may jump
// at control points. Parameterized here by arc length s in [0, length_m()].
// Invariant: >= 2 points, consecutive points >= 1 mm apart, |r'| > 0.
class PathSpline {
 public:
  PathSpline() = default;
  // Throws std::invalid_argument naming the offending point.
  static PathSpline through(std::vector<Vec2> points);

  const std::vector<Vec2>& points() const { return points_; }
  size_t segment_count() const { return coeff_.size(); }
  double length_m() const { return knot_s_.empty() ? 0.0 : knot_s_.back(); }
  // Arc length at control point i (0 for the first, length_m() for the last).
  double arc_length_at_point(size_t i) const { return knot_s_.at(i); }

  Vec2 position_at(double s_m) const;
  double heading_at(double s_m) const;    // of the tangent, (-pi, pi]
  double curvature_at(double s_m) const;  // 1/m, > 0 turning left

  // Segment-local evaluation, u in [0, 1] from point i to point i + 1.
  Vec2 position(size_t segment, double u) const;
  Vec2 derivative(size_t segment, double u) const;
  Vec2 second_derivative(size_t segment, double u) const;
  // (segment, u) of an arc length, to 1e-9 m.
  std::pair<size_t, double> locate(double s_m) const;

  // Points every <= step_m along the path (both ends included).
  std::vector<Vec2> sampled(double step_m) const;

 private:
  struct Cubic {
    Vec2 a, b, c, d;  // a u^3 + b u^2 + c u + d
  };
  static constexpr int kTableIntervals = 32;
  double interval_length(size_t segment, double u0, double u1) const;
  std::vector<Vec2> points_;
  std::vector<Cubic> coeff_;
  std::vector<double> knot_s_;  // arc length at each control point
  std::vector<double> table_s_;  // per segment, kTableIntervals + 1 entries
};

// ---- The human's timed trajectory -----------------------------------------------
// A cubic Hermite spline through (t, x, y) with the times as knots; the
// tangent at an inner point is the time-weighted mean of the neighbouring
// secants (Catmull-Rom for uneven knots), zero at both ends (the human starts
// and ends standing) and zero next to a segment where the human stands still,
// so a pause does not overshoot. Invariant: >= 2 points, strictly increasing
// t >= 0.
class HumanSpline {
 public:
  HumanSpline() = default;
  static HumanSpline through(std::vector<TimedPoint> points);  // std::invalid_argument
  const std::vector<TimedPoint>& points() const { return points_; }
  double start_s() const { return points_.front().t_s; }
  double end_s() const { return points_.back().t_s; }
  Vec2 position_at(double t_s) const;  // held at the end points outside the span
  Vec2 velocity_at(double t_s) const;
  // Samples every kHumanSampleDt_s from 0 to end_s(), for world2d mode 5.
  world2d::HumanTrajectory sampled() const;

 private:
  std::vector<TimedPoint> points_;
  std::vector<Vec2> tangent_;  // m/s
};

// ---- The file -------------------------------------------------------------------
struct Demonstration {
  std::string source_path;
  std::string scene;        // scene name, experiments/scenes/<scene>.toml
  std::string scenario;     // the scene configuration it belongs to
  std::string description;  // one line: the preference it shows
  PathSpline path;
  double cruise_speed_mps = 0.4;  // (0, 0.5]
  double start_delay_s = 0.0;     // the robot stands still this long first
  std::optional<Vec2> static_human;       // a standing human, or
  std::optional<HumanSpline> human;       // a walking one (exactly one is set)

  Pose2 start_pose() const;  // path start, tangent heading
  Vec2 goal() const;         // path end
  bool human_is_static() const { return static_human.has_value(); }
};

// Throws DemonstrationError "FILE:LINE: KEY: problem" (format: demos/README.md).
Demonstration load_demonstration(const std::string& path);
Demonstration parse_demonstration(const std::string& toml_text, const std::string& source_name);

// ---- Time parameterization: the speed along the path ---------------------------
// v(s) = min(cruise, kOmegaBudget_rps / |kappa(s)|), limited by +-kMaxAccel_mps2,
// starting and ending at rest; on a 5 mm grid with constant acceleration in
// each cell, so s(t) is exact and piecewise quadratic.
class SpeedProfile {
 public:
  static SpeedProfile plan(const PathSpline& path, double cruise_mps, double start_delay_s = 0.0);
  double duration_s() const { return t_.back(); }  // includes the start delay
  double length_m() const { return s_.back(); }
  double s_at(double t_s) const;  // clamped to [0, length]
  double v_at(double t_s) const;

 private:
  std::vector<double> s_, v_, t_;
};

// The flat-output commands of one control step: v_k = (s(t_k+1) - s(t_k)) / dt,
// omega_k = (theta(t_k+1) - theta(t_k)) / dt, i.e. the exact means over the step.
// Integrating them as arcs puts the robot on the path's heading at every
// step boundary. One entry per step until the profile ends.
std::vector<Action> analytic_commands(const PathSpline& path, const SpeedProfile& profile);
// Exact unicycle integration (arcs) of zero-order-held commands from `start`:
// the pose after each step.
std::vector<Pose2> integrate_commands(Pose2 start, const std::vector<Action>& commands,
                                      double dt_s = world2d::kControlDt_s);

// ---- Driving in the simulator -----------------------------------------------------
struct DriveOptions {
  int max_steps = world2d::kMaxEpisodeSteps;
  // Tracking feedback (Kanayama form) on the error (e_x, e_y, e_th), in the
  // robot frame, to the timed reference at the start of the step:
  // v = v_r cos(e_th) + k_x e_x, omega = omega_r + v_r (k_y e_y + k_th sin(e_th)),
  // where (v_r, omega_r) is the analytic command of the NEXT step: world2d's
  // first-order lag (tau = one step) delays what is commanded by about a step.
  double k_x_per_s = 1.0;
  double k_y_per_m2 = 16.0;
  double k_theta_per_m = 8.0;
  bool feedback = true;
  double max_path_deviation_m = kMaxPathDeviation_m;
};

// One control step, state before it and result after it.
struct DrivenStep {
  int index = 0;
  double t_s = 0.0;           // at the start of the step
  Pose2 robot;                // before the step
  bool human_present = false;
  Vec2 human;                 // before the step
  Vec2 goal;
  Action analytic;            // the flat-output (v, omega) of this step
  Action command;             // sent: from_normalized(normalized) exactly
  double normalized[2] = {0.0, 0.0};  // in [-1, 1]^2
  double reward = 0.0;
  bool done = false;
  world2d::Termination termination = world2d::Termination::none;
  world2d::Collision collided_with;
  Pose2 robot_after;
  Vec2 human_after;
  double path_deviation_m = 0.0;  // of robot_after from the drawn path
};

struct DrivenDemonstration {
  std::string source_path;
  world2d::EpisodeSpec spec;  // reset an Episode with this and episode_rng()
  std::vector<DrivenStep> steps;
  world2d::Termination termination = world2d::Termination::none;  // none: ran out of steps
  world2d::Collision collided_with;
  double max_path_deviation_m = 0.0;
  double max_path_deviation_t_s = 0.0;
  double min_human_distance_m = 0.0;  // centre to centre
  double profile_duration_s = 0.0;
  std::vector<Action> commands() const;  // per step, what the runner feeds an Episode
};

// The EpisodeSpec of a demonstration: its start and goal, human mode 3 (static)
// or 5 (replay of the sampled human spline), RewardParams::demonstration().
world2d::EpisodeSpec episode_spec(const Demonstration& demo, int max_steps = world2d::kMaxEpisodeSteps);
// The rng of the reset; nothing is sampled for a demonstration, but the key is
// fixed so that replays are identical by construction.
common::Rng episode_rng(const Demonstration& demo);

// Drives the demonstration in a world2d::Episode until it ends. Throws
// DemonstrationError only if the episode cannot even start (robot or human
// placed inside something); judging the result is check()'s job.
DrivenDemonstration drive(const Demonstration& demo, const world2d::Scene& scene,
                          const DriveOptions& options = {});

// Empty if the demonstration is acceptable, else why it is rejected:
// "FILE: t=T s (step K): problem". Rejected: a collision (names what was hit),
// not reaching the goal, a command outside the robot's limits, a deviation
// from the drawn path above the bound, a human overlapping the furniture or
// walking faster than kMaxHumanSpeed_mps, start and goal closer than 1.5 m.
std::string rejection(const Demonstration& demo, const DrivenDemonstration& driven,
                      const world2d::Scene& scene, const DriveOptions& options = {});
// Throws DemonstrationError with rejection()'s message if it is not empty.
void check(const Demonstration& demo, const DrivenDemonstration& driven,
           const world2d::Scene& scene, const DriveOptions& options = {});

// ---- The index of scenarios -------------------------------------------------------
struct Scenario {
  std::string name;
  std::string scene;
  std::string title;
  std::string description;
  bool human_static = true;
  bool showcased = false;  // one of the paper's four (Fig. 8 rows 1-4)
  std::string obstacle;    // optional: the furniture the preference passes (personas)
  std::vector<std::string> files;  // relative to the index's folder
};
// Reads experiments/demonstrations/index.toml; errors "FILE:LINE: KEY: problem".
// A persona's index may add top-level `persona` and `persona_description`
// (one-line strings, not returned) and a per-scenario `obstacle`; files may be
// relative paths out of the folder ("../../couch_static_1.toml").
std::vector<Scenario> load_index(const std::string& path);

struct ScenarioDemonstrations {
  Scenario scenario;
  std::vector<Demonstration> demonstrations;  // in the index's order
};
// The index and every file it lists (paths relative to the index's folder).
// Throws DemonstrationError naming the file when a file's scene, scenario or
// kind of human disagrees with its index entry.
std::vector<ScenarioDemonstrations> load_all(const std::string& index_path);

// ---- Pictures ---------------------------------------------------------------------
// An SVG of the floor plan with each demonstration's drawn path (orange, control
// points as dots), driven trajectory (blue), start (black dot), goal (star) and
// human (red: a dot when static, a line with 1 s ticks when walking).
std::string scenario_svg(const world2d::Scene& scene, const std::string& title,
                         const std::vector<Demonstration>& demos,
                         const std::vector<DrivenDemonstration>& driven);
// Writes to a temporary name and renames; throws std::runtime_error naming the file.
void write_file_atomically(const std::string& path, const std::string& content);

}  // namespace demos
