// The simulated 2D world (docs/design.md section 2): scene loading, the free-space
// grid and its A* planner, and the Episode (Box2D world, robot, human, reward).
// Units: metres, seconds, radians; world frame x right, y up, yaw CCW.
#pragma once

#include <cstdint>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "common/rng.h"
#include "world2d/scene.h"

namespace world2d {

// ---- Fixed quantities of the paper's setup --------------------------------
inline constexpr double kControlDt_s = 0.1;
inline constexpr int kPhysicsSubsteps = 4;  // 4 x 25 ms inside a control step
inline constexpr int kMaxEpisodeSteps = 150;  // N_ep
inline constexpr double kRobotRadius_m = 0.18;  // Kobuki Turtlebot 2
inline constexpr double kHumanRadius_m = 0.25;
inline constexpr double kHumanHeight_m = 1.75;
inline constexpr double kMaxLinear_mps = 0.5;
inline constexpr double kMaxAngular_rps = std::numbers::pi;
// Commanded (v, omega) are tracked with a first-order lag of this time
// constant (exact discretisation per sub-step): the Kobuki cannot jump in speed.
inline constexpr double kVelocityLag_s = 0.1;
// Start and goal keep this clearance (beyond the robot radius) from obstacles.
inline constexpr double kSampleMargin_m = 0.1;

// ---- Scenes ----------------------------------------------------------------
// Reads a scene file (format in world2d/README.md). Throws SceneError
// "FILE:LINE: KEY: problem" on any malformed, unknown or missing entry.
Scene load_scene(const std::string& path);
// Reads scenes_dir/name.toml and checks that its `name` matches.
Scene load_scene_by_name(const std::string& scenes_dir, const std::string& name);
// The names of the *.toml files of a folder, sorted.
std::vector<std::string> list_scene_names(const std::string& scenes_dir);
// The same scene with every piece of furniture removed (ablation); its name
// gets the suffix "/without_furniture" so that logs and caches tell them apart.
Scene without_furniture(const Scene& scene);
// A stable content hash of the geometry (names, vertices, heights).
uint64_t scene_hash(const Scene& scene);

bool point_in_polygon(const Polygon& polygon, Vec2 p);  // boundary counts as inside
// The first room containing p, or nullptr.
const Room* room_containing(const Scene& scene, Vec2 p);
// Distance from p to the nearest wall or furniture footprint (0 inside one).
double distance_to_obstacles(const Scene& scene, Vec2 p);

// ---- Free space and A* -------------------------------------------------------
struct GridCell {
  int ix = 0;
  int iy = 0;
  friend bool operator==(GridCell, GridCell) = default;
};

// Cells of the scene's outline whose centre is farther than `inflation_m` from
// every wall and furniture footprint. Invariant: free_.size() == width*height.
class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  static OccupancyGrid build(const Scene& scene, double inflation_m,
                             double resolution_m = 0.05);
  int width() const { return width_; }
  int height() const { return height_; }
  double resolution_m() const { return resolution_m_; }
  double inflation_m() const { return inflation_m_; }
  Vec2 origin() const { return origin_; }  // lower-left corner of cell (0,0)
  bool in_bounds(GridCell c) const {
    return c.ix >= 0 && c.iy >= 0 && c.ix < width_ && c.iy < height_;
  }
  bool is_free(GridCell c) const {
    return in_bounds(c) && free_[static_cast<size_t>(c.iy) * width_ + c.ix] != 0;
  }
  bool is_free_at(Vec2 p) const { return is_free(cell_of(p)); }
  GridCell cell_of(Vec2 p) const;
  Vec2 center_of(GridCell c) const;
  // Marks every cell whose centre lies within radius_m of center as occupied
  // (a moving obstacle such as the human, for re-planning).
  void block_disc(Vec2 center, double radius_m);
  // The free cell nearest to p within max_distance_m, if any.
  std::optional<GridCell> nearest_free(Vec2 p, double max_distance_m) const;

 private:
  int width_ = 0;
  int height_ = 0;
  double resolution_m_ = 0.05;
  double inflation_m_ = 0.0;
  Vec2 origin_;
  std::vector<uint8_t> free_;
};

// 8-connected A* (octile costs, no cutting of blocked corners). Returns the
// cells from `from` to `to` inclusive, or an empty vector if either is not
// free or they are not connected. Deterministic tie-breaking. Paths longer
// than max_length_m are not searched for (bounds the cost of a failure).
std::vector<GridCell> astar(const OccupancyGrid& grid, GridCell from, GridCell to,
                            double max_length_m = 1e300);
// A* between points (snapping each to the nearest free cell within 0.5 m),
// shortened by line-of-sight over free cells. Starts at `from`, ends at `to`;
// empty if there is no path (of grid length <= max_length_m).
std::vector<Vec2> plan_path(const OccupancyGrid& grid, Vec2 from, Vec2 to,
                            double max_length_m = 1e300);

// ---- Actions, reward, termination -------------------------------------------
struct Action {
  double v_mps = 0.0;
  double omega_rps = 0.0;
};
// Maps the policy's [-1, 1]^2 (clipped) onto [0, 0.5] m/s x [-pi, pi] rad/s.
Action from_normalized(double a0, double a1);
// Clips to the robot's limits; a negative v (reversing) becomes 0.
Action clip_action(Action a);

// docs/design.md section 3 with c_rew = 10.
struct RewardParams {
  double collision = -5.0;  // -c/2
  double goal = 5.0;        // +c/2 in training, +c in demonstration data
  double timeout = -2.5;    // -c/4
  double demonstration_state_bonus = 0.0;  // +c/100 on every demonstration state
  static RewardParams training(double c_rew = 10.0);
  static RewardParams demonstration(double c_rew = 10.0);
};

enum class Termination { none, collision, goal, timeout };
enum class CollisionKind { none, wall, furniture, human };

struct Collision {
  CollisionKind kind = CollisionKind::none;
  std::string furniture_name;  // set when kind == furniture
};

struct StepResult {
  double reward = 0.0;
  Termination termination = Termination::none;
  Collision collided_with;
  bool done() const { return termination != Termination::none; }
};

const char* to_string(Termination t);
const char* to_string(CollisionKind k);

// ---- The human ----------------------------------------------------------------
// Paper section IV-C, numbered as there.
enum class HumanMode : int {
  towards_robot = 1,  // A* path from the robot's goal towards its start
  random_walk = 2,    // random start to random goal in the robot's room
  static_human = 3,   // stands at a sampled or given spot
  absent = 4,
  replay = 5,         // follows a recorded timed trajectory
};
const char* to_string(HumanMode m);

struct TimedPoint {
  double t_s = 0.0;
  double x = 0.0;
  double y = 0.0;
};

// Time-stamped positions (strictly increasing t_s), linearly interpolated and
// held at the end points outside their time span.
struct HumanTrajectory {
  std::vector<TimedPoint> points;
  Vec2 position_at(double t_s) const;
  Vec2 velocity_at(double t_s) const;  // of the segment containing t_s
};

// Speed for modes 1-2: N(0.5, 0.3) m/s clipped to [0.2, 1.2].
double sample_human_speed(common::Rng& rng);

// ---- The episode ------------------------------------------------------------
struct EpisodeSpec {
  HumanMode human_mode = HumanMode::absent;
  std::optional<Pose2> start;             // else sampled
  std::optional<Vec2> goal;               // else sampled (needs start's room)
  std::optional<Vec2> static_human;       // mode 3; else sampled
  std::optional<HumanTrajectory> human_trajectory;  // mode 5 (required there)
  std::optional<double> human_speed_mps;  // modes 1-2; else sampled
  std::string room;                       // sample in this room; else any
  RewardParams reward = RewardParams::training();
  double goal_tolerance_m = 0.3;
  int max_steps = kMaxEpisodeSteps;
  double min_goal_distance_m = 1.5;  // 1.5 m < d_G < 6 m
  double max_goal_distance_m = 6.0;
};

// Robot-centric polar coordinates of a point: distance and bearing in (-pi, pi].
struct Polar {
  double distance_m = 0.0;
  double bearing_rad = 0.0;
};
Polar relative_polar(const Pose2& robot, Vec2 target);
double wrap_angle(double a);  // to (-pi, pi]

// One episode: a Box2D world built from the scene, the robot (dynamic disc),
// the human (kinematic disc), the step counter and the termination state.
// Invariant: after reset() the world, robot, human and goal are consistent and
// step() advances all of them by exactly one control step. Results depend only
// on (scene, rng key, spec, actions): the world is rebuilt on every reset.
class Episode {
 public:
  Episode();
  ~Episode();
  Episode(Episode&&) noexcept;
  Episode& operator=(Episode&&) noexcept;
  Episode(const Episode&) = delete;
  Episode& operator=(const Episode&) = delete;

  // Throws std::runtime_error if no valid start/goal/human placement is found
  // or the spec is inconsistent (e.g. replay without a trajectory).
  void reset(const Scene& scene, common::Rng rng, const EpisodeSpec& spec = {});
  // Advances one control step (dt = 0.1 s). Calling it after the episode
  // ended throws std::logic_error.
  StepResult step(Action command);

  const Scene& scene() const;
  uint64_t scene_hash() const;
  const EpisodeSpec& spec() const;
  Pose2 start() const;
  Vec2 goal() const;
  Pose2 robot_pose() const;
  Vec2 robot_velocity() const;  // world frame, m/s
  Action robot_speed() const;   // the tracked (v, omega) after the lag
  Polar relative_goal() const;  // (d_G, delta-alpha_G)
  HumanMode human_mode() const;
  bool human_present() const;
  Vec2 human_position() const;
  Vec2 human_velocity() const;
  double human_yaw() const;  // heading of walking (kept when standing)
  double human_speed_mps() const;  // desired speed (modes 1-2)
  const std::vector<Vec2>& human_path() const;  // waypoints (modes 1-2)
  int step_index() const;  // control steps taken
  double time_s() const;
  Termination termination() const;
  bool done() const { return termination() != Termination::none; }
  // The free-space grid inflated by robot radius + kSampleMargin_m, cached per
  // scene; start and goal are sampled on it.
  const OccupancyGrid& robot_grid() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace world2d
