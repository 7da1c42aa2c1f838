// The planner of one persona demonstration: an A* search on the scene's
// occupancy grid through via points beside the person (at its position at
// the time of closest approach, on the requested side at the requested
// clearance) and beside the named obstacle, smoothed into spline control
// points, timed with the paper's speed profile, then driven, checked and
// measured. Candidates differ in the slack of the via and its shift along
// the passing; the first one that is accepted and shows the request wins.
#include <algorithm>
#include <cmath>
#include <sstream>

#include "common/rng.h"
#include "personas/personas.h"
#include "toml_text.h"

namespace personas {

using world2d::Vec2;

namespace {

Vec2 add(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
Vec2 sub(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
Vec2 scale(Vec2 a, double k) { return {a.x * k, a.y * k}; }
double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
double norm(Vec2 a) { return std::hypot(a.x, a.y); }
double dist(Vec2 a, Vec2 b) { return norm(sub(a, b)); }
Vec2 unit(Vec2 a, Vec2 fallback) {
  const double n = norm(a);
  return n > 1e-9 ? scale(a, 1.0 / n) : fallback;
}
Vec2 left_normal(Vec2 u) { return {-u.y, u.x}; }
bool same(const std::vector<Vec2>& a, const std::vector<Vec2>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (a[i].x != b[i].x || a[i].y != b[i].y) return false;
  }
  return true;
}



Vec2 human_at(const demos::Demonstration& d, double t_s) {
  return d.static_human ? *d.static_human : d.human->position_at(t_s);
}
Vec2 human_velocity(const demos::Demonstration& d, double t_s) {
  return d.static_human ? Vec2{} : d.human->velocity_at(t_s);
}

// Where, when and how fast (relative to the person) the timed path comes closest.
struct Approach {
  double t_s = 0.0;
  Vec2 person;
  Vec2 relative_dir;  // unit, of robot velocity minus person velocity
  double distance_m = 0.0;
};

Approach closest_approach(const demos::Demonstration& d, const demos::PathSpline& path, double cruise_mps) {
  const demos::SpeedProfile profile = demos::SpeedProfile::plan(path, cruise_mps, d.start_delay_s);
  Approach best;
  best.distance_m = 1e300;
  // The episode ends at the goal; the person may walk on, which is not a passing.
  for (double t = 0.0; t <= profile.duration_s() + 1e-9; t += 0.05) {
    const double s = profile.s_at(t);
    const Vec2 r = path.position_at(s), h = human_at(d, t);
    const double dd = dist(r, h);
    if (dd < best.distance_m) {
      const double th = path.heading_at(s);
      const Vec2 vr = scale(Vec2{std::cos(th), std::sin(th)}, std::max(profile.v_at(t), 0.05));
      best = {t, h, unit(sub(vr, human_velocity(d, t)), unit(sub(d.goal(), path.points().front()), {1, 0})), dd};
    }
  }
  return best;
}

// The polyline resampled every step_m (both ends kept).
std::vector<Vec2> resampled(const std::vector<Vec2>& line, double step_m) {
  std::vector<Vec2> out{line.front()};
  for (size_t i = 1; i < line.size(); ++i) {
    const double len = dist(line[i - 1], line[i]);
    const int n = std::max(1, static_cast<int>(std::ceil(len / step_m)));
    for (int k = 1; k <= n; ++k) out.push_back(add(line[i - 1], scale(sub(line[i], line[i - 1]), double(k) / n)));
  }
  return out;
}

// Iterated three-point averaging with pinned ends; a point that would leave
// the free space (`free`) keeps its last position.
template <class Free>
void smooth(std::vector<Vec2>& p, int passes, const Free& free) {
  for (int pass = 0; pass < passes; ++pass) {
    std::vector<Vec2> q = p;
    for (size_t i = 1; i + 1 < p.size(); ++i) {
      const Vec2 c = add(scale(p[i], 0.5), scale(add(p[i - 1], p[i + 1]), 0.25));
      if (free(c)) q[i] = c;
    }
    p = std::move(q);
  }
}

// Control points every ~spacing_m along a dense curve, rounded to 1 cm except
// the ends, which are the situation's start and goal exactly.
std::vector<Vec2> control_points(const std::vector<Vec2>& dense, double spacing_m) {
  std::vector<double> s{0.0};
  for (size_t i = 1; i < dense.size(); ++i) s.push_back(s.back() + dist(dense[i - 1], dense[i]));
  const double total = s.back();
  const int n = std::max(1, static_cast<int>(std::lround(total / spacing_m)));
  std::vector<Vec2> out{dense.front()};
  size_t j = 0;
  for (int k = 1; k < n; ++k) {
    const double target = total * k / n;
    while (j + 1 < s.size() && s[j + 1] < target) ++j;
    const double u = (target - s[j]) / std::max(1e-12, s[j + 1] - s[j]);
    const Vec2 p = add(dense[j], scale(sub(dense[j + 1], dense[j]), u));
    out.push_back({std::round(p.x * 100.0) / 100.0, std::round(p.y * 100.0) / 100.0});
  }
  out.push_back(dense.back());
  return out;
}

struct Candidate {
  double slack_m = 0.0;  // beyond the clearance, for the person's via
  double shift_m = 0.0;  // of the person's via along the relative motion
  double obstacle_margin_m = 0.15;  // beyond the robot radius, for the obstacle's via
  // A walking person: pass them this long after the closest approach of the
  // paper's timing (on the first placement only; later ones follow the route's
  // own closest approach). Where the paper meets the person in a door, the
  // other side exists only earlier or later.
  double passing_offset_s = 0.0;
  // A walking person's disc is also blocked over +-window_s around the passing
  // (conservative; where the person walks through a door it closes the door).
  double window_s = 0.0;
  // Without the via beside the person: the route only avoids the person's
  // blocked disc (a wide clearance behind a walking person does not fit a via
  // in the room; the timing, e.g. a longer start delay, makes the side).
  bool person_via = true;
};

std::vector<Candidate> candidates(bool walking) {
  std::vector<Candidate> out;
  const std::vector<double> offsets = walking ? std::vector<double>{0.0, -1.0, 1.0, -2.0, 2.0, -3.0, 3.0} : std::vector<double>{0.0};
  for (double window : walking ? std::vector<double>{0.0, 1.0} : std::vector<double>{0.0}) {
    for (double margin : {0.15, 0.35}) {
      for (double offset : offsets) {
        for (double slack : {0.1, 0.3}) {
          for (double shift : {0.0, 0.4, -0.4}) out.push_back({slack, shift, margin, offset, window});
        }
      }
    }
  }
  // Appended, so the candidates above keep their random streams.
  for (double window : walking ? std::vector<double>{0.0, 1.0} : std::vector<double>{0.0}) {
    for (double margin : {0.15, 0.35}) {
      for (double offset : offsets) out.push_back({0.0, 0.0, margin, offset, window, false});
    }
  }
  return out;
}

struct Context {
  const demos::Demonstration& paper;
  const world2d::Scene& scene;
  const ScenarioRequest& request;
  const PlanSettings& settings;
  world2d::OccupancyGrid search_grid;  // robot radius + inflation margin
  world2d::OccupancyGrid hard_grid;    // robot radius + hard margin
  double cruise_mps = 0.4;
  std::optional<Vec2> obstacle_centre;
  double clearance_m = 0.0;  // what the via and the blocked disc keep (0: none)
};

// The far extent of the obstacle from its centre towards `dir`.
double extent_towards(const world2d::Scene& scene, const std::string& name, Vec2 centre, Vec2 dir) {
  double e = 0.0;
  for (const auto& b : scene.furniture) {
    if (b.name != name) continue;
    for (const Vec2& v : b.footprint) e = std::max(e, dot(sub(v, centre), dir));
  }
  return e;
}

// One route S -> vias -> G for the current timing, or empty.
std::vector<Vec2> route(const Context& c, const std::vector<Vec2>& current, const Candidate& cand, double offset_s,
                        common::Rng& rng) {
  const Vec2 start = c.paper.path.points().front(), goal = c.paper.path.points().back();
  world2d::OccupancyGrid grid = c.search_grid;
  std::vector<std::pair<double, Vec2>> vias;  // (arc position on the current route, point)
  auto arc_of = [&](Vec2 p) {
    double best = 1e300, s = 0.0, at = 0.0;
    for (size_t i = 0; i < current.size(); ++i) {
      if (i > 0) s += dist(current[i - 1], current[i]);
      if (dist(current[i], p) < best) best = dist(current[i], p), at = s;
    }
    return at;
  };
  auto jitter = [&] { return Vec2{rng.uniform(-c.settings.jitter_m, c.settings.jitter_m), rng.uniform(-c.settings.jitter_m, c.settings.jitter_m)}; };
  const demos::PathSpline path = demos::PathSpline::through(current);
  Approach a = closest_approach(c.paper, path, c.cruise_mps);
  if (offset_s != 0.0 && c.paper.human) {
    const double t = std::clamp(a.t_s + offset_s, 0.0, c.paper.human->end_s());
    a.person = human_at(c.paper, t);
    a.t_s = t;
  }
  if (c.clearance_m > 0.0) {
    const double r = c.clearance_m + 0.05;
    if (dist(a.person, start) > r && dist(a.person, goal) > r) grid.block_disc(a.person, r);
    // A walking person occupies the disc along their way around the passing,
    // not only at its instant: block it over the candidate's window.
    if (c.paper.human && cand.window_s > 0.0) {
      for (double t = a.t_s - cand.window_s; t <= a.t_s + cand.window_s + 1e-9; t += 0.25) {
        const Vec2 h = human_at(c.paper, std::clamp(t, 0.0, c.paper.human->end_s()));
        if (dist(h, start) > r && dist(h, goal) > r) grid.block_disc(h, r);
      }
    }
  }
  if (c.request.person_side != Side::any && cand.person_via) {
    const Vec2 n = left_normal(a.relative_dir);
    const double off = c.clearance_m + cand.slack_m;
    const Vec2 side = c.request.person_side == Side::left ? scale(n, -off) : scale(n, off);
    vias.push_back({0.0, add(add(add(a.person, side), scale(a.relative_dir, cand.shift_m)), jitter())});
  }
  if (c.obstacle_centre) {
    // The robot's direction where the current route passes the obstacle.
    const Vec2 o = *c.obstacle_centre;
    size_t k = 0;
    for (size_t i = 0; i < current.size(); ++i) {
      if (dist(current[i], o) < dist(current[k], o)) k = i;
    }
    const Vec2 d = unit(sub(current[std::min(k + 1, current.size() - 1)], current[k > 0 ? k - 1 : 0]), {1, 0});
    const Vec2 toward = c.request.obstacle_side == Side::left ? scale(left_normal(d), -1.0) : left_normal(d);
    const double off = extent_towards(c.scene, c.request.obstacle, o, toward) + world2d::kRobotRadius_m + cand.obstacle_margin_m;
    vias.push_back({0.0, add(add(o, scale(toward, off)), jitter())});
  }
  for (auto& v : vias) {
    if (!grid.is_free_at(v.second)) {
      const auto cell = grid.nearest_free(v.second, 0.3);
      if (!cell) return {};
      v.second = grid.center_of(*cell);
    }
    v.first = arc_of(v.second);
  }
  std::stable_sort(vias.begin(), vias.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<Vec2> points{start};
  for (const auto& v : vias) points.push_back(v.second);
  points.push_back(goal);
  std::vector<Vec2> line{start};
  for (size_t i = 1; i < points.size(); ++i) {
    const std::vector<Vec2> leg = world2d::plan_path(grid, points[i - 1], points[i], 40.0);
    if (leg.empty()) return {};
    line.insert(line.end(), leg.begin() + 1, leg.end());
  }
  line.back() = goal;
  // A via the route runs to and straight back from turns it on the spot: no
  // smoothing makes that drivable, so the candidate is dropped.
  for (size_t i = 1; i + 1 < line.size(); ++i) {
    const Vec2 in = unit(sub(line[i], line[i - 1]), {1, 0}), out = unit(sub(line[i + 1], line[i]), {1, 0});
    if (dot(in, out) < -0.5) return {};
  }
  // Smooth within the hard free space and outside the person's disc.
  std::vector<Vec2> dense = resampled(line, 0.05);
  const double keep = c.clearance_m > 0.0 ? c.clearance_m : 0.0;
  smooth(dense, 150, [&](Vec2 p) { return c.hard_grid.is_free_at(p) && (keep == 0.0 || dist(p, a.person) >= keep || dist(a.person, start) <= keep + 0.05 || dist(a.person, goal) <= keep + 0.05); });
  // Drop points closer than 1 cm (the spline needs distinct points).
  std::vector<Vec2> cp = control_points(dense, c.settings.control_spacing_m);
  std::vector<Vec2> distinct{cp.front()};
  for (size_t i = 1; i < cp.size(); ++i) {
    if (dist(cp[i], distinct.back()) > 0.02) distinct.push_back(cp[i]);
    else if (i + 1 == cp.size()) distinct.back() = cp[i];
  }
  distinct.front() = start;
  distinct.back() = goal;
  if (distinct.size() < 2) return {};
  return distinct;
}

// Why the planned file does not show the request; empty if it does.
std::string unmet(const Context& c, const PlannedDemonstration& p) {
  std::ostringstream m;
  m.precision(3);
  if (c.request.person_side != Side::any) {
    const Side got = p.person.side == metrics::PassingSide::left    ? Side::left
                     : p.person.side == metrics::PassingSide::right ? Side::right
                                                                    : Side::any;
    if (got != c.request.person_side) {
      m << "passes the person " << metrics::to_string(p.person.side) << " (winding " << p.person.winding_rad
        << " rad), not " << to_string(c.request.person_side);
      return m.str();
    }
  }
  if (c.request.clearance_m && p.person.closest_m < *c.request.clearance_m) {
    m << "comes within " << p.person.closest_m << " m of the person (asked: " << *c.request.clearance_m << " m)";
    return m.str();
  }
  if (p.obstacle) {
    const bool ok = (c.request.obstacle_side == Side::left && p.obstacle->side == metrics::PassingSide::left) ||
                    (c.request.obstacle_side == Side::right && p.obstacle->side == metrics::PassingSide::right);
    if (!ok) {
      m << "passes the " << c.request.obstacle << " " << metrics::to_string(p.obstacle->side) << " (winding "
        << p.obstacle->winding_rad << " rad), not " << to_string(c.request.obstacle_side);
      return m.str();
    }
  }
  return "";
}

std::string demonstration_toml_of(const Context& c, const std::vector<Vec2>& path, const std::string& description,
                                  const std::vector<std::string>& header);

// Builds, drives, checks and measures a route: empty if it shows the request.
std::string judge(const Context& c, const std::vector<Vec2>& path, const std::string& description,
                  const std::vector<std::string>& header, PlannedDemonstration& p, int& rank) {
  p.toml = demonstration_toml_of(c, path, description, header);
  rank = 0;
  try {
    p.demo = demos::parse_demonstration(p.toml, c.paper.source_path);
  } catch (const demos::DemonstrationError& e) {
    return std::string("the smoothed path is not a valid drawing: ") + e.what();
  }
  rank = 1;
  try {
    p.driven = demos::drive(p.demo, c.scene);
  } catch (const demos::DemonstrationError& e) {
    return std::string("cannot be driven: ") + e.what();
  }
  const std::string why = demos::rejection(p.demo, p.driven, c.scene);
  if (!why.empty()) return "rejected when driven: " + why;
  rank = 2;
  const metrics::EpisodeRecord rec = record_of(p.driven);
  p.person = metrics::passing_of_person(rec);
  if (c.obstacle_centre) p.obstacle = metrics::passing_of_point(rec, c.obstacle_centre->x, c.obstacle_centre->y);
  return unmet(c, p);
}

}  // namespace

std::string demonstration_toml(const std::vector<std::string>& header, const std::string& scene,
                               const std::string& scenario, const std::string& description,
                               const std::vector<Vec2>& path, double cruise_speed_mps,
                               const demos::Demonstration& situation) {
  std::ostringstream o;
  for (const auto& h : header) o << "# " << h << "\n";
  o << "scene = " << toml_quoted(scene) << "\nscenario = " << toml_quoted(scenario) << "\ndescription = " << toml_quoted(description)
    << "\n\n[robot]\npath = [";
  for (size_t i = 0; i < path.size(); ++i) o << (i ? ", " : "") << "[" << toml_number(path[i].x) << ", " << toml_number(path[i].y) << "]";
  o << "]\ncruise_speed_mps = " << toml_number(cruise_speed_mps) << "\n";
  if (situation.start_delay_s > 0.0) o << "start_delay_s = " << toml_number(situation.start_delay_s) << "\n";
  o << "\n[human]\n";
  if (situation.static_human) {
    o << "position = [" << toml_number(situation.static_human->x) << ", " << toml_number(situation.static_human->y) << "]\n";
  } else {
    o << "# (t, x, y): a cubic Hermite spline in time, standing at both ends.\ntrajectory = [\n";
    for (const auto& p : situation.human->points()) o << "  [" << toml_number(p.t_s) << ", " << toml_number(p.x) << ", " << toml_number(p.y) << "],\n";
    o << "]\n";
  }
  return o.str();
}

namespace {
std::string demonstration_toml_of(const Context& c, const std::vector<Vec2>& path, const std::string& description,
                                  const std::vector<std::string>& header) {
  return demonstration_toml(header, c.paper.scene, c.paper.scenario, description, path, c.cruise_mps, c.paper);
}
}  // namespace

metrics::EpisodeRecord record_of(const demos::DrivenDemonstration& d) {
  metrics::EpisodeRecord e;
  auto robot = [](double t, const world2d::Pose2& p) { return metrics::RobotSample{t, p.x, p.y, p.yaw}; };
  for (const auto& st : d.steps) {
    e.robot.push_back(robot(st.t_s, st.robot));
    e.human.push_back({st.human_present, st.human.x, st.human.y});
  }
  if (!d.steps.empty()) {
    const auto& last = d.steps.back();
    e.robot.push_back(robot(last.t_s + world2d::kControlDt_s, last.robot_after));
    e.human.push_back({last.human_present, last.human_after.x, last.human_after.y});
  }
  bool any_human = false;
  for (const auto& h : e.human) any_human = any_human || h.present;
  if (!any_human) e.human.clear();
  switch (d.termination) {
    case world2d::Termination::goal: e.outcome = metrics::Outcome::success; break;
    case world2d::Termination::collision:
      e.outcome = metrics::Outcome::collision;
      e.collided_with = d.collided_with.kind == world2d::CollisionKind::wall        ? metrics::CollisionWith::wall
                        : d.collided_with.kind == world2d::CollisionKind::furniture ? metrics::CollisionWith::furniture
                                                                                    : metrics::CollisionWith::human;
      break;
    default: e.outcome = metrics::Outcome::timeout;
  }
  e.goal_x_m = d.spec.goal ? d.spec.goal->x : 0.0;
  e.goal_y_m = d.spec.goal ? d.spec.goal->y : 0.0;
  e.robot_radius_m = world2d::kRobotRadius_m;
  e.human_radius_m = world2d::kHumanRadius_m;
  return e;
}

Vec2 furniture_centre(const world2d::Scene& scene, const std::string& name) {
  for (const auto& b : scene.furniture) {
    if (b.name != name || b.footprint.empty()) continue;
    Vec2 c;
    for (const Vec2& v : b.footprint) c = add(c, v);
    return scale(c, 1.0 / double(b.footprint.size()));
  }
  throw PersonaError("scene " + scene.name + ": no furniture '" + name + "'");
}

PlannedDemonstration plan_demonstration(const demos::Demonstration& paper, const world2d::Scene& scene,
                                        const ScenarioRequest& request, const std::string& description,
                                        const std::vector<std::string>& header, const PlanSettings& settings,
                                        uint64_t stream) {
  const world2d::OccupancyGrid search_grid =
      world2d::OccupancyGrid::build(scene, world2d::kRobotRadius_m + settings.inflation_margin_m, settings.resolution_m);
  const world2d::OccupancyGrid hard_grid =
      world2d::OccupancyGrid::build(scene, world2d::kRobotRadius_m + settings.hard_margin_m, settings.resolution_m);
  const std::vector<Vec2> direct = world2d::plan_path(search_grid, paper.path.points().front(), paper.path.points().back(), 40.0);
  std::string best_reason = "no route from the start to the goal on the robot's grid";
  const std::vector<Candidate> cands = candidates(paper.human.has_value());
  const std::vector<double> delays = start_delays_to_try(request, paper.start_delay_s);
  bool any_route = false;
  int best_rank = -1;
  for (size_t di = 0; di < delays.size() && !direct.empty(); ++di) {
    // The situation is the paper's (start, goal, human); the wait is the robot's.
    demos::Demonstration situation = paper;
    situation.start_delay_s = delays[di];
    Context c{situation, scene, request, settings, search_grid, hard_grid,
              request.cruise_speed_mps.value_or(paper.cruise_speed_mps), {}, 0.0};
    if (!request.obstacle.empty()) c.obstacle_centre = furniture_centre(scene, request.obstacle);
    c.clearance_m = request.clearance_m.value_or(request.person_side != Side::any ? 0.55 : 0.0);
    for (size_t ci = 0; ci < cands.size(); ++ci) {
      // The paper's delay keeps the streams it always had; other delays get their own.
      common::Rng rng(settings.seed, "personas/" + request.scenario, stream * 1000 + ci + di * 1000000);
      // Start from the paper's own path: its timing is the situation's. Each
      // re-placement is driven and judged; the first that shows the request wins.
      std::vector<Vec2> current = paper.path.points();
      for (int it = 0; it < settings.timing_iterations; ++it) {
        std::vector<Vec2> next;
        try {
          next = route(c, current, cands[ci], it == 0 ? cands[ci].passing_offset_s : 0.0, rng);
        } catch (const std::invalid_argument&) {
          next.clear();
        }
        if (next.empty() || same(next, current)) break;
        any_route = true;
        current = std::move(next);
        PlannedDemonstration p;
        int rank = 0;
        std::string why = judge(c, current, description, header, p, rank);
        if (why.empty()) return p;
        // The reason of the candidate that came furthest (drove but missed the
        // request, over rejected, over not drawable) says best why it is refused.
        if (rank > best_rank) {
          best_reason = why;
          if (delays.size() > 1) {
            std::ostringstream m;
            m << why << " (start delay " << delays[di] << " s)";
            best_reason = m.str();
          }
          best_rank = rank;
        }
      }
    }
  }
  if (!direct.empty() && !any_route) {
    best_reason = "no route beside the person/obstacle on the requested side (walls or furniture block it)";
  }
  if (delays.size() > 1) {
    std::ostringstream m;
    m << best_reason << "; start delays 0-" << kMaxSearchedStartDelay_s << " s tried";
    best_reason = m.str();
  }
  throw PersonaError("scenario " + request.scenario + ": " + best_reason);
}

}  // namespace personas
