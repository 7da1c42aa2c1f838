#include "metrics/social.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace metrics {

namespace {

[[noreturn]] void fail(std::size_t episode, const std::string& what) {
  throw std::invalid_argument("metrics: episode " + std::to_string(episode) + ": " + what);
}

double wrap(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);
  return a;
}

void check(const EpisodeRecord& e, std::size_t index) {
  if (e.robot.empty()) fail(index, "the robot trajectory is empty");
  for (std::size_t k = 0; k < e.robot.size(); ++k) {
    const RobotSample& s = e.robot[k];
    if (!std::isfinite(s.t_s) || !std::isfinite(s.x_m) || !std::isfinite(s.y_m) ||
        !std::isfinite(s.yaw_rad)) {
      fail(index, "robot sample " + std::to_string(k) + " has a non-finite value");
    }
    if (k > 0 && !(s.t_s > e.robot[k - 1].t_s)) {
      fail(index, "robot sample " + std::to_string(k) + ": time does not increase");
    }
  }
  if (!e.human.empty() && e.human.size() != e.robot.size()) {
    fail(index, "human trajectory has " + std::to_string(e.human.size()) +
                    " samples, the robot's has " + std::to_string(e.robot.size()));
  }
  for (std::size_t k = 0; k < e.human.size(); ++k) {
    if (e.human[k].present && (!std::isfinite(e.human[k].x_m) || !std::isfinite(e.human[k].y_m))) {
      fail(index, "human sample " + std::to_string(k) + " has a non-finite value");
    }
  }
  if (!std::isfinite(e.goal_x_m) || !std::isfinite(e.goal_y_m)) fail(index, "goal is not finite");
  if (!(e.robot_radius_m >= 0.0) || !(e.human_radius_m >= 0.0)) {
    fail(index, "radii must be finite and non-negative");
  }
  if ((e.outcome == Outcome::collision) != (e.collided_with != CollisionWith::none)) {
    fail(index, "collided_with must be set exactly for collision outcomes");
  }
}

}  // namespace

const char* to_string(Outcome o) {
  switch (o) {
    case Outcome::success: return "success";
    case Outcome::collision: return "collision";
    case Outcome::timeout: return "timeout";
  }
  return "?";
}

Outcome outcome_from_string(const std::string& name) {
  for (Outcome o : {Outcome::success, Outcome::collision, Outcome::timeout}) {
    if (name == to_string(o)) return o;
  }
  throw std::invalid_argument("'" + name + "' is not an outcome (success, collision, timeout)");
}

const char* to_string(CollisionWith c) {
  switch (c) {
    case CollisionWith::none: return "none";
    case CollisionWith::wall: return "wall";
    case CollisionWith::furniture: return "furniture";
    case CollisionWith::human: return "human";
  }
  return "?";
}

EpisodeMetrics episode_metrics(const EpisodeRecord& e, std::size_t index) {
  check(e, index);
  EpisodeMetrics m;
  const auto& r = e.robot;
  double heading_change = 0.0;
  for (std::size_t k = 1; k < r.size(); ++k) {
    m.path_length_m += std::hypot(r[k].x_m - r[k - 1].x_m, r[k].y_m - r[k - 1].y_m);
    heading_change += std::abs(wrap(r[k].yaw_rad - r[k - 1].yaw_rad));
  }
  if (e.outcome == Outcome::success) m.time_to_goal_s = r.back().t_s - r.front().t_s;

  const double needed =
      std::abs(wrap(std::atan2(e.goal_y_m - r[0].y_m, e.goal_x_m - r[0].x_m) - r[0].yaw_rad));
  if (m.path_length_m >= 1e-3) {
    m.path_irregularity_rad_per_m = std::max(0.0, heading_change - needed) / m.path_length_m;
  }

  std::size_t intimate = 0, personal = 0;
  for (std::size_t k = 0; k < e.human.size(); ++k) {
    if (!e.human[k].present) continue;
    ++m.steps_with_human;
    const double centre = std::hypot(r[k].x_m - e.human[k].x_m, r[k].y_m - e.human[k].y_m);
    const double clearance = centre - e.robot_radius_m - e.human_radius_m;
    m.min_centre_distance_m = std::min(m.min_centre_distance_m.value_or(INFINITY), centre);
    m.min_clearance_m = std::min(m.min_clearance_m.value_or(INFINITY), clearance);
    if (clearance < kIntimateZone_m) ++intimate;
    if (clearance < kPersonalZone_m) ++personal;
  }
  if (m.steps_with_human > 0) {
    m.intimate_share = static_cast<double>(intimate) / static_cast<double>(m.steps_with_human);
    m.personal_share = static_cast<double>(personal) / static_cast<double>(m.steps_with_human);
  }

  if (r.size() >= 4) {
    // Third divided difference times 3! is the third derivative.
    double sum = 0.0;
    for (std::size_t k = 0; k + 3 < r.size(); ++k) {
      double t[4], x[4], y[4];
      for (int q = 0; q < 4; ++q) {
        t[q] = r[k + q].t_s;
        x[q] = r[k + q].x_m;
        y[q] = r[k + q].y_m;
      }
      for (int level = 1; level < 4; ++level) {
        for (int q = 3; q >= level; --q) {
          x[q] = (x[q] - x[q - 1]) / (t[q] - t[q - level]);
          y[q] = (y[q] - y[q - 1]) / (t[q] - t[q - level]);
        }
      }
      sum += 6.0 * std::hypot(x[3], y[3]);
    }
    m.mean_jerk_m_per_s3 = sum / static_cast<double>(r.size() - 3);
  }
  return m;
}

Rate wilson_rate(std::size_t count, std::size_t total) {
  if (total == 0) throw std::invalid_argument("metrics: wilson_rate over no episodes");
  if (count > total) throw std::invalid_argument("metrics: wilson_rate: count > total");
  constexpr double z = 1.959963984540054;
  const double n = static_cast<double>(total);
  const double p = static_cast<double>(count) / n;
  const double z2n = z * z / n;
  const double centre = (p + z2n / 2.0) / (1.0 + z2n);
  const double half = z / (1.0 + z2n) * std::sqrt(p * (1.0 - p) / n + z2n / (4.0 * n));
  Rate r;
  r.count = count;
  r.total = total;
  r.rate = p;
  r.lo95 = std::max(0.0, centre - half);
  r.hi95 = std::min(1.0, centre + half);
  if (count == 0) r.lo95 = 0.0;
  if (count == total) r.hi95 = 1.0;
  return r;
}

Stat stat_of(const std::vector<double>& v) {
  Stat s;
  s.n = v.size();
  if (v.empty()) return s;
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  double ss = 0.0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.stddev = v.size() > 1 ? std::sqrt(ss / static_cast<double>(v.size() - 1)) : 0.0;
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  return s;
}

EpisodeSummary summarize(const std::vector<EpisodeRecord>& episodes) {
  if (episodes.empty()) throw std::invalid_argument("metrics: summarize: no episodes");
  EpisodeSummary s;
  s.episodes = episodes.size();
  std::size_t success = 0, collision = 0, timeout = 0, wall = 0, furniture = 0, human = 0;
  std::vector<double> length, length_ok, ttg, clearance, intimate, personal, irregular, jerk;
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    const EpisodeRecord& e = episodes[i];
    const EpisodeMetrics m = episode_metrics(e, i);
    switch (e.outcome) {
      case Outcome::success: ++success; break;
      case Outcome::collision: ++collision; break;
      case Outcome::timeout: ++timeout; break;
    }
    if (e.collided_with == CollisionWith::wall) ++wall;
    if (e.collided_with == CollisionWith::furniture) ++furniture;
    if (e.collided_with == CollisionWith::human) ++human;
    length.push_back(m.path_length_m);
    if (m.time_to_goal_s) {
      ttg.push_back(*m.time_to_goal_s);
      length_ok.push_back(m.path_length_m);
    }
    if (m.min_clearance_m) {
      clearance.push_back(*m.min_clearance_m);
      intimate.push_back(m.intimate_share);
      personal.push_back(m.personal_share);
    }
    irregular.push_back(m.path_irregularity_rad_per_m);
    if (m.mean_jerk_m_per_s3) jerk.push_back(*m.mean_jerk_m_per_s3);
  }
  const std::size_t n = episodes.size();
  s.success = wilson_rate(success, n);
  s.collision = wilson_rate(collision, n);
  s.timeout = wilson_rate(timeout, n);
  s.collision_wall = wilson_rate(wall, n);
  s.collision_furniture = wilson_rate(furniture, n);
  s.collision_human = wilson_rate(human, n);
  s.path_length_m = stat_of(length);
  s.path_length_success_m = stat_of(length_ok);
  s.time_to_goal_s = stat_of(ttg);
  s.min_clearance_m = stat_of(clearance);
  s.intimate_share = stat_of(intimate);
  s.personal_share = stat_of(personal);
  s.path_irregularity_rad_per_m = stat_of(irregular);
  s.mean_jerk_m_per_s3 = stat_of(jerk);
  return s;
}

}  // namespace metrics
