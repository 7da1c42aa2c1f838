// Speed profile, flat-output commands, and driving a demonstration in world2d.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "common/hash.h"
#include "demos/demos.h"
#include "vec.h"

namespace demos {

namespace {

constexpr double kProfileStep_m = 0.005;
constexpr double kDt_s = world2d::kControlDt_s;

std::string fixed(double v, int digits = 2) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}

}  // namespace

// ---- Speed profile -------------------------------------------------------------

SpeedProfile SpeedProfile::plan(const PathSpline& path, double cruise_mps, double start_delay_s) {
  const double L = path.length_m();
  const int n = std::max(1, static_cast<int>(std::ceil(L / kProfileStep_m)));
  const double h = L / n;
  SpeedProfile p;
  p.s_.resize(static_cast<size_t>(n) + 1);
  p.v_.resize(p.s_.size());
  p.t_.resize(p.s_.size());
  for (int i = 0; i <= n; ++i) {
    const double s = L * i / n;
    // The curvature at the cell's ends and middle: a kink between grid points
    // would otherwise be driven at full speed.
    double kappa = std::abs(path.curvature_at(s));
    if (i > 0) kappa = std::max(kappa, std::abs(path.curvature_at(s - 0.5 * h)));
    if (i < n) kappa = std::max(kappa, std::abs(path.curvature_at(s + 0.5 * h)));
    p.s_[i] = s;
    p.v_[i] = std::min(cruise_mps, kappa > 0.0 ? kOmegaBudget_rps / kappa : cruise_mps);
  }
  p.v_.front() = 0.0;
  p.v_.back() = 0.0;
  for (int i = 0; i < n; ++i) p.v_[i + 1] = std::min(p.v_[i + 1], std::sqrt(p.v_[i] * p.v_[i] + 2.0 * kMaxAccel_mps2 * h));
  for (int i = n; i > 0; --i) p.v_[i - 1] = std::min(p.v_[i - 1], std::sqrt(p.v_[i] * p.v_[i] + 2.0 * kMaxAccel_mps2 * h));
  p.t_[0] = start_delay_s;
  for (int i = 0; i < n; ++i) {
    const double vm = p.v_[i] + p.v_[i + 1];
    // v^2 linear in s inside a cell (constant acceleration): dt = 2h / (v0 + v1).
    p.t_[i + 1] = p.t_[i] + (vm > 0.0 ? 2.0 * h / vm : 0.0);
  }
  return p;
}

double SpeedProfile::s_at(double t_s) const {
  if (t_s <= t_.front()) return 0.0;
  if (t_s >= t_.back()) return s_.back();
  const size_t i = static_cast<size_t>(std::upper_bound(t_.begin(), t_.end(), t_s) - t_.begin()) - 1;
  const double dt = t_[i + 1] - t_[i];
  if (!(dt > 0.0)) return s_[i + 1];
  const double a = (v_[i + 1] - v_[i]) / dt;
  const double tau = t_s - t_[i];
  return std::min(s_[i + 1], s_[i] + v_[i] * tau + 0.5 * a * tau * tau);
}

double SpeedProfile::v_at(double t_s) const {
  if (t_s <= t_.front() || t_s >= t_.back()) return 0.0;
  const size_t i = static_cast<size_t>(std::upper_bound(t_.begin(), t_.end(), t_s) - t_.begin()) - 1;
  const double dt = t_[i + 1] - t_[i];
  if (!(dt > 0.0)) return v_[i + 1];
  return v_[i] + (v_[i + 1] - v_[i]) * (t_s - t_[i]) / dt;
}

// ---- Flat outputs ----------------------------------------------------------------

std::vector<Action> analytic_commands(const PathSpline& path, const SpeedProfile& profile) {
  const int steps = static_cast<int>(std::ceil(profile.duration_s() / kDt_s - 1e-9));
  std::vector<Action> out;
  out.reserve(static_cast<size_t>(steps));
  double s0 = profile.s_at(0.0), th0 = path.heading_at(s0);
  for (int k = 0; k < steps; ++k) {
    const double s1 = profile.s_at((k + 1) * kDt_s);
    const double th1 = path.heading_at(s1);
    out.push_back({(s1 - s0) / kDt_s, world2d::wrap_angle(th1 - th0) / kDt_s});
    s0 = s1;
    th0 = th1;
  }
  return out;
}

std::vector<Pose2> integrate_commands(Pose2 p, const std::vector<Action>& commands, double dt_s) {
  std::vector<Pose2> out;
  out.reserve(commands.size());
  for (const Action& a : commands) {
    const double dth = a.omega_rps * dt_s;
    if (std::abs(dth) < 1e-9) {
      p.x += a.v_mps * dt_s * std::cos(p.yaw);
      p.y += a.v_mps * dt_s * std::sin(p.yaw);
    } else {
      const double r = a.v_mps / a.omega_rps;
      p.x += r * (std::sin(p.yaw + dth) - std::sin(p.yaw));
      p.y -= r * (std::cos(p.yaw + dth) - std::cos(p.yaw));
    }
    p.yaw = world2d::wrap_angle(p.yaw + dth);
    out.push_back(p);
  }
  return out;
}

// ---- Episode ---------------------------------------------------------------------

world2d::EpisodeSpec episode_spec(const Demonstration& demo, int max_steps) {
  world2d::EpisodeSpec spec;
  spec.start = demo.start_pose();
  spec.goal = demo.goal();
  if (demo.static_human) {
    spec.human_mode = world2d::HumanMode::static_human;
    spec.static_human = *demo.static_human;
  } else {
    spec.human_mode = world2d::HumanMode::replay;
    spec.human_trajectory = demo.human->sampled();
  }
  spec.reward = world2d::RewardParams::demonstration();
  spec.max_steps = max_steps;
  return spec;
}

common::Rng episode_rng(const Demonstration& demo) {
  return common::Rng(0, "demonstration", common::xxh64(demo.scenario + "/" + demo.description));
}

std::vector<Action> DrivenDemonstration::commands() const {
  std::vector<Action> out;
  out.reserve(steps.size());
  for (const DrivenStep& s : steps) out.push_back(s.command);
  return out;
}

DrivenDemonstration drive(const Demonstration& demo, const world2d::Scene& scene, const DriveOptions& o) {
  DrivenDemonstration out;
  out.source_path = demo.source_path;
  out.spec = episode_spec(demo, o.max_steps);
  const SpeedProfile profile = SpeedProfile::plan(demo.path, demo.cruise_speed_mps, demo.start_delay_s);
  out.profile_duration_s = profile.duration_s();
  const std::vector<Action> analytic = analytic_commands(demo.path, profile);
  const std::vector<Vec2> drawn = demo.path.sampled(0.01);

  // world2d finds contacts only once the physics has stepped, so a start
  // inside a piece of furniture is caught here.
  const Pose2 start = demo.start_pose();
  const double clearance = world2d::distance_to_obstacles(scene, {start.x, start.y});
  if (clearance <= world2d::kRobotRadius_m) {
    throw DemonstrationError(demo.source_path + ": t=0.00 s (step 0): cannot start: the robot at (" + fixed(start.x) +
                             ", " + fixed(start.y) + ") overlaps a wall or furniture (clearance " + fixed(clearance, 3) +
                             " m <= robot radius " + fixed(world2d::kRobotRadius_m) + " m)");
  }
  world2d::Episode ep;
  try {
    ep.reset(scene, episode_rng(demo), out.spec);
  } catch (const std::runtime_error& e) {
    throw DemonstrationError(demo.source_path + ": t=0.00 s (step 0): cannot start: " + e.what());
  }
  // world2d tracks commands with a first-order lag of time constant
  // kVelocityLag_s = one control step, which delays a smooth signal by about
  // that much (u = y + tau y' ~ y(t + tau)). So each step commands the
  // analytic value of the step ahead. (Inverting the lag exactly from the
  // measured speed is deadbeat and rings at the curvature jumps of the
  // spline's knots: commands alternating in sign, poor data for cloning.)
  static_assert(world2d::kVelocityLag_s == kDt_s, "the one-step lead assumes a lag of one control step");
  out.min_human_distance_m = 1e300;
  while (!ep.done()) {
    DrivenStep st;
    st.index = ep.step_index();
    st.t_s = ep.time_s();
    st.robot = ep.robot_pose();
    st.human_present = ep.human_present();
    st.human = ep.human_position();
    st.goal = ep.goal();
    const size_t k = static_cast<size_t>(st.index);
    st.analytic = k < analytic.size() ? analytic[k] : Action{0.0, 0.0};

    // The reference at the start of this step, in the robot's frame.
    const double s_ref = profile.s_at(st.t_s);
    const Vec2 r = demo.path.position_at(s_ref);
    const double th_r = demo.path.heading_at(s_ref);
    const Vec2 d = r - Vec2{st.robot.x, st.robot.y};
    const double cy = std::cos(st.robot.yaw), sy = std::sin(st.robot.yaw);
    const double e_x = cy * d.x + sy * d.y, e_y = -sy * d.x + cy * d.y;
    const double e_th = world2d::wrap_angle(th_r - st.robot.yaw);
    const Action lead = k + 1 < analytic.size() ? analytic[k + 1] : Action{0.0, 0.0};
    double v = lead.v_mps, w = lead.omega_rps;
    if (o.feedback) {
      v = lead.v_mps * std::cos(e_th) + o.k_x_per_s * e_x;
      w = lead.omega_rps + lead.v_mps * (o.k_y_per_m2 * e_y + o.k_theta_per_m * std::sin(e_th));
    }
    const Action wanted = world2d::clip_action({v, w});
    st.normalized[0] = std::clamp(2.0 * wanted.v_mps / world2d::kMaxLinear_mps - 1.0, -1.0, 1.0);
    st.normalized[1] = std::clamp(wanted.omega_rps / world2d::kMaxAngular_rps, -1.0, 1.0);
    st.command = world2d::from_normalized(st.normalized[0], st.normalized[1]);

    const world2d::StepResult res = ep.step(st.command);
    st.reward = res.reward;
    st.done = res.done();
    st.termination = res.termination;
    st.collided_with = res.collided_with;
    st.robot_after = ep.robot_pose();
    st.human_after = ep.human_position();
    st.path_deviation_m = distance_to_polyline({st.robot_after.x, st.robot_after.y}, drawn);
    if (st.path_deviation_m > out.max_path_deviation_m) {
      out.max_path_deviation_m = st.path_deviation_m;
      out.max_path_deviation_t_s = st.t_s + kDt_s;
    }
    if (st.human_present) {
      out.min_human_distance_m = std::min(out.min_human_distance_m,
                                          norm(Vec2{st.robot_after.x, st.robot_after.y} - st.human_after));
    }
    out.steps.push_back(st);
  }
  out.termination = ep.termination();
  out.collided_with = out.steps.empty() ? world2d::Collision{} : out.steps.back().collided_with;
  if (out.min_human_distance_m == 1e300) out.min_human_distance_m = -1.0;
  return out;
}

// ---- Judging -----------------------------------------------------------------------

std::string rejection(const Demonstration& demo, const DrivenDemonstration& dr, const world2d::Scene& scene,
                      const DriveOptions& o) {
  const std::string& f = demo.source_path;
  auto at = [&](double t, int step) { return f + ": t=" + fixed(t) + " s (step " + std::to_string(step) + "): "; };
  if (demo.scene != scene.name) return f + ": scene '" + demo.scene + "' driven in scene '" + scene.name + "'";
  const Pose2 s = demo.start_pose();
  const Vec2 g = demo.goal();
  if (norm(g - Vec2{s.x, s.y}) <= 1.5) {
    return f + ": start and goal are " + fixed(norm(g - Vec2{s.x, s.y})) + " m apart (need > 1.5 m, as sampled goals)";
  }
  // The human is a kinematic body, so the physics would let it stand inside
  // the couch; a person cannot.
  const double human_clearance = world2d::kHumanRadius_m - 0.05;
  if (demo.static_human) {
    const double c = world2d::distance_to_obstacles(scene, *demo.static_human);
    if (c < human_clearance) {
      return f + ": the static human at (" + fixed(demo.static_human->x) + ", " + fixed(demo.static_human->y) +
             ") overlaps a wall or furniture (clearance " + fixed(c) + " m < " + fixed(human_clearance) + " m)";
    }
  } else {
    for (double t = 0.0; t <= demo.human->end_s() + 1e-9; t += 0.05) {
      const Vec2 p = demo.human->position_at(t);
      const double c = world2d::distance_to_obstacles(scene, p);
      if (c < human_clearance) {
        return f + ": t=" + fixed(t) + " s: the human at (" + fixed(p.x) + ", " + fixed(p.y) +
               ") overlaps a wall or furniture (clearance " + fixed(c) + " m < " + fixed(human_clearance) + " m)";
      }
      const double speed = norm(demo.human->velocity_at(t));
      if (speed > kMaxHumanSpeed_mps) {
        return f + ": t=" + fixed(t) + " s: the human moves at " + fixed(speed) + " m/s (limit " +
               fixed(kMaxHumanSpeed_mps) + " m/s)";
      }
    }
  }
  for (const DrivenStep& st : dr.steps) {
    const Action& a = st.command;
    if (!(a.v_mps >= 0.0 && a.v_mps <= world2d::kMaxLinear_mps && std::abs(a.omega_rps) <= world2d::kMaxAngular_rps)) {
      return at(st.t_s, st.index) + "command (" + fixed(a.v_mps, 3) + " m/s, " + fixed(a.omega_rps, 3) +
             " rad/s) outside the robot's limits";
    }
    if (st.termination == world2d::Termination::collision) {
      std::string what = world2d::to_string(st.collided_with.kind);
      if (st.collided_with.kind == world2d::CollisionKind::furniture) what += " '" + st.collided_with.furniture_name + "'";
      if (st.collided_with.kind == world2d::CollisionKind::human) {
        what += " at (" + fixed(st.human_after.x) + ", " + fixed(st.human_after.y) + ")";
      }
      return at(st.t_s + kDt_s, st.index) + "collision with " + what + ", robot at (" + fixed(st.robot_after.x) +
             ", " + fixed(st.robot_after.y) + ")";
    }
    if (st.path_deviation_m > o.max_path_deviation_m) {
      return at(st.t_s + kDt_s, st.index) + "the robot is " + fixed(st.path_deviation_m, 3) +
             " m off the drawn path (limit " + fixed(o.max_path_deviation_m, 3) + " m)";
    }
  }
  if (dr.termination != world2d::Termination::goal) {
    const double t = dr.steps.empty() ? 0.0 : dr.steps.back().t_s + kDt_s;
    const int k = dr.steps.empty() ? 0 : dr.steps.back().index;
    const Vec2 p = dr.steps.empty() ? Vec2{s.x, s.y} : Vec2{dr.steps.back().robot_after.x, dr.steps.back().robot_after.y};
    return at(t, k) + "the goal (" + fixed(g.x) + ", " + fixed(g.y) + ") is not reached (" +
           world2d::to_string(dr.termination) + ", robot " + fixed(norm(g - p)) + " m away; the profile needs " +
           fixed(dr.profile_duration_s) + " s)";
  }
  return {};
}

void check(const Demonstration& demo, const DrivenDemonstration& driven, const world2d::Scene& scene,
           const DriveOptions& options) {
  const std::string why = rejection(demo, driven, scene, options);
  if (!why.empty()) throw DemonstrationError(why);
}

}  // namespace demos
