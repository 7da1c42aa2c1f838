// The seeded scene generator (world2d/scene_generator.h): spec reading with
// FILE:LINE errors, the layout and furniture drawing, and the checks, which
// use the world's own grid, A* and path planner.
#include "world2d/scene_generator.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include "common/rng.h"
#include "common/toml.h"
#include "geometry.h"
#include "world2d/world2d.h"

namespace world2d {

using namespace geom;

const std::vector<FurnitureKind>& furniture_catalogue() {
  // name, width, depth, height (m); against a wall, round, any yaw.
  static const std::vector<FurnitureKind> k = {
      {"couch", 1.80, 2.30, 0.85, 0.95, 0.80, 0.90, true, false, false},
      {"armchair", 0.75, 0.90, 0.75, 0.90, 0.85, 1.00, false, false, true},
      {"table", 1.20, 1.80, 0.80, 1.00, 0.73, 0.77, false, false, false},
      {"coffee_table", 0.90, 1.20, 0.50, 0.70, 0.40, 0.48, false, false, false},
      {"chair", 0.42, 0.50, 0.45, 0.55, 0.85, 0.95, false, false, true},
      {"desk", 1.20, 1.60, 0.60, 0.80, 0.72, 0.76, true, false, false},
      {"bed", 1.40, 1.80, 1.95, 2.10, 0.50, 0.60, true, false, false},
      {"shelves", 0.80, 1.20, 0.30, 0.40, 1.80, 2.00, true, false, false},
      {"plant", 0.35, 0.50, 0.35, 0.50, 0.80, 1.40, true, true, false},
  };
  return k;
}

namespace {

const FurnitureKind* find_kind(const std::string& name) {
  for (const FurnitureKind& k : furniture_catalogue()) {
    if (name == k.name) return &k;
  }
  return nullptr;
}

// Free-standing pieces keep this much floor round them from the room's walls,
// so the robot can go round them.
constexpr double kFreeWallGap_m = 0.7;
constexpr double kWallGap_m = 0.03;     // between a piece and the wall behind it
constexpr double kPieceGap_m = 0.10;    // between two pieces
constexpr double kDoorKeepOut_m = 0.9;  // no furniture this far on either side of a door
constexpr double kMinDoorWidth_m = 0.8;  // robot 0.36 m + 0.22 m margin each side
constexpr double kMaxFloorCover = 0.35;  // the listed furniture may cover at most this

int line_of(const toml::node* n) { return n == nullptr ? 1 : static_cast<int>(n->source().begin.line); }

}  // namespace

SceneSpec load_scene_spec(const std::string& path) {
  const common::TomlReader R(path);
  toml::table root;
  try {
    root = R.parse_file();
  } catch (const common::TomlError& e) {
    throw SceneSpecError(e.what());
  }
  try {
    R.only_keys(root, "", {"name", "rooms", "room_width_m", "room_depth_m", "wall_height_m",
                           "ceiling_height_m", "wall_thickness_m", "door_width_m", "start_goal_pairs",
                           "max_tries", "furniture"});
    SceneSpec s;
    s.file = path;
    s.name = R.string(R.require(root, "", "name"), "name");
    for (char c : s.name) {
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) {
        R.fail(root.get("name"), "name", "use letters, digits, '_' and '-' only (it names files)");
      }
    }
    if (s.name.empty()) R.fail(root.get("name"), "name", "must not be empty");
    auto range = [&](const char* key, double& lo, double& hi, double min, double max) {
      const toml::node* n = root.get(key);
      if (n == nullptr) return;
      const std::vector<double> v = R.numbers(*n, key, 2, "a range [lo, hi]");
      if (!(v[0] <= v[1])) R.fail(n, key, "lo must not exceed hi");
      if (v[0] < min || v[1] > max) {
        std::ostringstream m;
        m << "must lie within [" << min << ", " << max << "]";
        R.fail(n, key, m.str());
      }
      lo = v[0], hi = v[1];
    };
    if (const toml::node* n = root.get("rooms")) {
      const toml::array& a = R.array(*n, "rooms");
      if (a.size() != 2) R.fail(n, "rooms", "expected [lo, hi], got " + std::to_string(a.size()) + " values");
      s.rooms_lo = static_cast<int>(R.integer(*a.get(0), "rooms[0]"));
      s.rooms_hi = static_cast<int>(R.integer(*a.get(1), "rooms[1]"));
      if (s.rooms_lo < 1 || s.rooms_hi > 3 || s.rooms_lo > s.rooms_hi) {
        R.fail(n, "rooms", "must be [lo, hi] with 1 <= lo <= hi <= 3");
      }
    }
    range("room_width_m", s.room_width_lo, s.room_width_hi, 2.5, 10.0);
    range("room_depth_m", s.room_depth_lo, s.room_depth_hi, 2.5, 10.0);
    auto positive = [&](const char* key, double& v) {
      if (const toml::node* n = root.get(key)) {
        v = R.number(*n, key);
        if (!(v > 0.0)) R.fail(n, key, "must be a positive number");
      }
    };
    positive("wall_height_m", s.wall_height_m);
    positive("ceiling_height_m", s.ceiling_height_m);
    positive("wall_thickness_m", s.wall_thickness_m);
    positive("door_width_m", s.door_width_m);
    if (s.ceiling_height_m < s.wall_height_m) {
      R.fail(root.get("ceiling_height_m"), "ceiling_height_m", "is below wall_height_m");
    }
    if (s.door_width_m < kMinDoorWidth_m) {
      std::ostringstream m;
      m << "a door of " << s.door_width_m << " m is too narrow: the robot (" << 2 * kRobotRadius_m
        << " m wide) needs at least " << kMinDoorWidth_m << " m";
      R.fail(root.get("door_width_m"), "door_width_m", m.str());
    }
    if (s.door_width_m + 2 * 0.5 > s.room_depth_lo) {
      R.fail(root.get("door_width_m"), "door_width_m", "does not fit in a wall of room_depth_m's lower bound with 0.5 m each side");
    }
    if (const toml::node* n = root.get("start_goal_pairs")) {
      s.start_goal_pairs = static_cast<int>(R.integer(*n, "start_goal_pairs"));
      if (s.start_goal_pairs < 1 || s.start_goal_pairs > 100) R.fail(n, "start_goal_pairs", "must be 1 to 100");
    }
    if (const toml::node* n = root.get("max_tries")) {
      s.max_tries = static_cast<int>(R.integer(*n, "max_tries"));
      if (s.max_tries < 1 || s.max_tries > 1000) R.fail(n, "max_tries", "must be 1 to 1000");
    }

    // The largest room's free floor and how much furniture it can take.
    const double max_w = s.room_width_hi - s.wall_thickness_m, max_d = s.room_depth_hi - s.wall_thickness_m;
    const double floor_m2 = s.rooms_hi * s.room_width_hi * s.room_depth_hi;
    double listed_m2 = 0.0;
    if (const toml::node* fn = root.get("furniture")) {
      const toml::array& arr = R.array(*fn, "furniture");
      for (size_t i = 0; i < arr.size(); ++i) {
        const std::string p = "furniture[" + std::to_string(i) + "]";
        const std::string k = p + ".";
        const toml::table& t = R.table(*arr.get(i), p);
        R.only_keys(t, k, {"kind", "count"});
        SceneSpec::Item item;
        item.line = line_of(&t);
        const toml::node& kn = R.require(t, k, "kind");
        item.kind = R.string(kn, k + "kind");
        const FurnitureKind* kind = find_kind(item.kind);
        if (kind == nullptr) {
          std::string names;
          for (const FurnitureKind& c : furniture_catalogue()) names += std::string(names.empty() ? "" : ", ") + c.name;
          R.fail(&kn, k + "kind", "unknown furniture '" + item.kind + "' (the catalogue: " + names + ")");
        }
        if (const toml::node* cn = t.get("count")) {
          if (cn->is_array()) {
            const std::vector<double> v = R.numbers(*cn, k + "count", 2, "a count or a range [lo, hi]");
            item.count_lo = static_cast<int>(v[0]), item.count_hi = static_cast<int>(v[1]);
          } else {
            item.count_lo = item.count_hi = static_cast<int>(R.integer(*cn, k + "count"));
          }
          if (item.count_lo < 0 || item.count_lo > item.count_hi || item.count_hi > 12) {
            R.fail(cn, k + "count", "must be 0 to 12 (or [lo, hi] with lo <= hi)");
          }
        }
        if (kind->height_lo > s.ceiling_height_m) {
          R.fail(&kn, k + "kind", "a '" + item.kind + "' is taller than the ceiling");
        }
        // Fit: the smallest piece of the kind in the largest room.
        const double w = kind->width_lo, d = kind->depth_lo;
        bool fits;
        if (kind->against_wall) {
          fits = (w + 2 * kWallGap_m <= std::max(max_w, max_d) && d + kWallGap_m <= std::min(max_w, max_d) - 1.0) ||
                 (w + 2 * kWallGap_m <= std::min(max_w, max_d) && d + kWallGap_m <= std::max(max_w, max_d) - 1.0);
        } else {
          const double reach = kind->any_yaw ? std::hypot(w, d) : std::max(w, d);
          fits = reach + 2 * kFreeWallGap_m <= std::min(max_w, max_d);
        }
        if (!fits) {
          std::ostringstream m;
          m.precision(3);
          m << "a '" << item.kind << "' (at least " << w << " x " << d << " m) cannot fit in a room of at most "
            << s.room_width_hi << " x " << s.room_depth_hi << " m with room left to pass it";
          R.fail(&t, k + "kind", m.str());
        }
        listed_m2 += item.count_lo * w * d;
        if (listed_m2 > kMaxFloorCover * floor_m2) {
          std::ostringstream m;
          m.precision(3);
          m << "the furniture listed up to here covers at least " << listed_m2 << " m2, more than "
            << kMaxFloorCover * 100 << " % of the " << floor_m2 << " m2 of at most " << s.rooms_hi << " rooms";
          R.fail(t.get("count") != nullptr ? t.get("count") : &t, k + "count", m.str());
        }
        s.furniture.push_back(item);
      }
    }
    return s;
  } catch (const common::TomlError& e) {
    throw SceneSpecError(e.what());
  }
}

// ---- Checks ------------------------------------------------------------------

std::vector<std::string> check_scene(const Scene& scene, const SceneCheckOptions& opt) {
  std::vector<std::string> problems;
  const OccupancyGrid robot = OccupancyGrid::build(scene, kRobotRadius_m + kSampleMargin_m);
  const OccupancyGrid human = OccupancyGrid::build(scene, kHumanRadius_m + 0.05);
  for (const Door& d : scene.doors) {
    if (!robot.is_free_at(d.center)) problems.push_back("door '" + d.name + "' is blocked for the robot");
  }
  // The robot grid's free cells of every room.
  std::vector<std::vector<GridCell>> cells(scene.rooms.size());
  for (int iy = 0; iy < robot.height(); ++iy) {
    for (int ix = 0; ix < robot.width(); ++ix) {
      const GridCell c{ix, iy};
      if (!robot.is_free(c)) continue;
      const Room* r = room_containing(scene, robot.center_of(c));
      if (r != nullptr) cells[static_cast<size_t>(r - scene.rooms.data())].push_back(c);
    }
  }
  common::Rng rng(scene_hash(scene), "world2d/check_scene");
  std::vector<std::optional<GridCell>> anchor(scene.rooms.size());
  for (size_t i = 0; i < scene.rooms.size(); ++i) {
    if (cells[i].empty()) {
      problems.push_back("room '" + scene.rooms[i].name + "' has no free floor for the robot");
      continue;
    }
    // Pairs: sampled start and goal, connected for the robot and the human.
    int found = 0, drawn = 0;
    const int budget = 40 * opt.start_goal_pairs;
    for (; drawn < budget && found < opt.start_goal_pairs; ++drawn) {
      const GridCell a = cells[i][rng.below(cells[i].size())];
      const GridCell b = cells[i][rng.below(cells[i].size())];
      const Vec2 pa = robot.center_of(a), pb = robot.center_of(b);
      const double d = norm(pb - pa);
      if (d < opt.min_pair_distance_m || d >= opt.max_pair_distance_m) continue;
      if (astar(robot, a, b).empty()) continue;
      if (plan_path(human, pb, pa).empty()) continue;
      if (!anchor[i]) anchor[i] = a;
      ++found;
    }
    if (found < opt.start_goal_pairs) {
      problems.push_back("room '" + scene.rooms[i].name + "': " + std::to_string(found) + " of " +
                         std::to_string(opt.start_goal_pairs) + " start/goal pairs " +
                         std::to_string(opt.min_pair_distance_m).substr(0, 4) + " m apart (robot and human paths) in " +
                         std::to_string(drawn) + " draws");
    }
    if (!anchor[i]) anchor[i] = cells[i][rng.below(cells[i].size())];
  }
  for (size_t i = 1; i < scene.rooms.size(); ++i) {
    if (!anchor[0] || !anchor[i]) continue;
    if (astar(robot, *anchor[0], *anchor[i]).empty()) {
      problems.push_back("room '" + scene.rooms[i].name + "' is not reachable from room '" + scene.rooms[0].name +
                         "' at the robot's radius");
    }
  }
  return problems;
}

// ---- Generation -----------------------------------------------------------------

namespace {

double round_to(double v, double step) {
  const double r = std::round(v / step) * step;
  return r == 0.0 ? 0.0 : r;  // no "-0"
}

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", v == 0.0 ? 0.0 : v);
  std::string s = buf;
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  if (s == "-0") s = "0";
  return s;
}

struct Rect {
  double x0, y0, x1, y1;
};

Polygon rect_polygon(const Rect& r) { return {{r.x0, r.y0}, {r.x1, r.y0}, {r.x1, r.y1}, {r.x0, r.y1}}; }

Polygon box_footprint(Vec2 c, double w, double d, double yaw_deg) {
  const double a = yaw_deg * std::numbers::pi / 180.0;
  const Vec2 u{std::cos(a), std::sin(a)}, v{-std::sin(a), std::cos(a)};
  return {c + (-0.5 * w) * u + (-0.5 * d) * v, c + (0.5 * w) * u + (-0.5 * d) * v,
          c + (0.5 * w) * u + (0.5 * d) * v, c + (-0.5 * w) * u + (0.5 * d) * v};
}

Polygon octagon(Vec2 c, double diameter) {
  Polygon p;
  const double r = 0.5 * diameter / std::cos(std::numbers::pi / 8);  // flats at the diameter
  for (int i = 0; i < 8; ++i) {
    const double a = std::numbers::pi / 8 + i * std::numbers::pi / 4;
    p.push_back({round_to(c.x + r * std::cos(a), 0.001), round_to(c.y + r * std::sin(a), 0.001)});
  }
  return p;
}

// Distance between two convex polygons (0 when they touch or overlap).
double polygon_distance(const Polygon& a, const Polygon& b) {
  for (size_t i = 0; i < a.size(); ++i) {
    for (size_t j = 0; j < b.size(); ++j) {
      if (segments_intersect(a[i], a[(i + 1) % a.size()], b[j], b[(j + 1) % b.size()])) return 0.0;
    }
  }
  if (inside_strict(a, b[0]) || inside_strict(b, a[0])) return 0.0;
  double d = 1e300;
  for (const Vec2& p : a) d = std::min(d, distance_to_boundary(b, p));
  for (const Vec2& p : b) d = std::min(d, distance_to_boundary(a, p));
  return d;
}

bool inside_rect(const Polygon& p, const Rect& r) {
  for (const Vec2& v : p) {
    if (v.x < r.x0 - 1e-9 || v.x > r.x1 + 1e-9 || v.y < r.y0 - 1e-9 || v.y > r.y1 + 1e-9) return false;
  }
  return true;
}

struct Piece {
  std::string name;
  Polygon footprint;  // for the overlap tests
  double height;
  bool round;
  Vec2 center;
  double width, depth, yaw_deg;
};

struct Layout {
  double depth = 0.0;
  std::vector<double> x;  // room boundaries along x: x[0] = 0 .. x[n] = W
  std::vector<Vec2> doors;
  std::vector<Piece> pieces;
};

// The free floor of room i: its rectangle less half an inner wall.
Rect interior(const Layout& L, size_t i, double th) {
  const size_t n = L.x.size() - 1;
  return {L.x[i] + (i > 0 ? 0.5 * th : 0.0), 0.0, L.x[i + 1] - (i + 1 < n ? 0.5 * th : 0.0), L.depth};
}

std::optional<Piece> place(const FurnitureKind& kind, const std::string& name, const Rect& in,
                           const std::vector<Polygon>& keep_out, const std::vector<Piece>& placed,
                           double ceiling, common::Rng& rng) {
  for (int attempt = 0; attempt < 60; ++attempt) {
    Piece p;
    p.name = name;
    p.round = kind.round;
    p.width = round_to(rng.uniform(kind.width_lo, kind.width_hi), 0.01);
    p.depth = kind.round ? p.width : round_to(rng.uniform(kind.depth_lo, kind.depth_hi), 0.01);
    p.height = std::min(round_to(rng.uniform(kind.height_lo, kind.height_hi), 0.01), ceiling - 0.05);
    p.yaw_deg = 0.0;
    // A chair stands at a table or a desk of its room when there is one.
    const Piece* host = nullptr;
    if (std::string(kind.name) == "chair" && rng.bernoulli(0.8)) {
      std::vector<const Piece*> hosts;
      for (const Piece& q : placed) {
        const bool table = q.name.rfind("table", 0) == 0 || q.name.rfind("desk", 0) == 0;
        if (table && q.center.x > in.x0 && q.center.x < in.x1 && q.center.y > in.y0 && q.center.y < in.y1) hosts.push_back(&q);
      }
      if (!hosts.empty()) host = hosts[rng.below(hosts.size())];
    }
    if (host != nullptr) {
      const uint64_t side = rng.below(4);  // below, above, left of, right of the host
      double sx = p.width, sy = p.depth;  // depth points at the host
      if (side >= 2) std::swap(sx, sy);
      const double gap = rng.uniform(0.04, 0.12);
      const double hx = 0.5 * host->width, hy = 0.5 * host->depth;
      double cx, cy;
      if (side < 2) {
        cx = host->center.x + rng.uniform(-std::max(0.0, hx - 0.5 * sx), std::max(0.0, hx - 0.5 * sx));
        cy = host->center.y + (side == 0 ? -1.0 : 1.0) * (hy + gap + 0.5 * sy);
      } else {
        cy = host->center.y + rng.uniform(-std::max(0.0, hy - 0.5 * sy), std::max(0.0, hy - 0.5 * sy));
        cx = host->center.x + (side == 2 ? -1.0 : 1.0) * (hx + gap + 0.5 * sx);
      }
      p.center = {round_to(cx, 0.001), round_to(cy, 0.001)};
      p.width = sx, p.depth = sy;
    } else if (kind.against_wall) {
      const uint64_t side = rng.below(4);  // bottom, top, left, right
      double sx = p.width, sy = p.depth;  // the box's extent in x and y
      if (side >= 2) std::swap(sx, sy);
      const double g = kWallGap_m;
      double cx, cy;
      if (side < 2) {
        if (in.x1 - in.x0 < sx + 2 * g) continue;
        cx = rng.uniform(in.x0 + g + 0.5 * sx, in.x1 - g - 0.5 * sx);
        cy = side == 0 ? in.y0 + g + 0.5 * sy : in.y1 - g - 0.5 * sy;
      } else {
        if (in.y1 - in.y0 < sy + 2 * g) continue;
        cy = rng.uniform(in.y0 + g + 0.5 * sy, in.y1 - g - 0.5 * sy);
        cx = side == 2 ? in.x0 + g + 0.5 * sx : in.x1 - g - 0.5 * sx;
      }
      p.center = {round_to(cx, 0.001), round_to(cy, 0.001)};
      p.width = sx, p.depth = sy;  // stored as x and y extents, yaw 0
    } else {
      double sx = p.width, sy = p.depth;
      if (kind.any_yaw) {
        p.yaw_deg = round_to(rng.uniform(0.0, 180.0), 1.0);
      } else if (rng.bernoulli(0.5)) {
        std::swap(sx, sy);
      }
      const double reach = kind.any_yaw ? 0.5 * std::hypot(sx, sy) : 0.0;
      const double hx = kind.any_yaw ? reach : 0.5 * sx, hy = kind.any_yaw ? reach : 0.5 * sy;
      const double lo_x = in.x0 + kFreeWallGap_m + hx, hi_x = in.x1 - kFreeWallGap_m - hx;
      const double lo_y = in.y0 + kFreeWallGap_m + hy, hi_y = in.y1 - kFreeWallGap_m - hy;
      if (lo_x > hi_x || lo_y > hi_y) continue;
      p.center = {round_to(rng.uniform(lo_x, hi_x), 0.001), round_to(rng.uniform(lo_y, hi_y), 0.001)};
      p.width = sx, p.depth = sy;
    }
    p.footprint = p.round ? octagon(p.center, p.width) : box_footprint(p.center, p.width, p.depth, p.yaw_deg);
    if (!inside_rect(p.footprint, in)) continue;
    bool ok = true;
    for (const Polygon& k : keep_out) ok = ok && polygon_distance(p.footprint, k) > 0.0;
    for (const Piece& q : placed) {
      ok = ok && polygon_distance(p.footprint, q.footprint) >= (&q == host ? 0.03 : kPieceGap_m);
    }
    if (ok) return p;
  }
  return std::nullopt;
}

}  // namespace

std::string generate_scene_text(const SceneSpec& spec, uint64_t seed, int k, int try_index, std::string* why_not,
                                int* failed_item) {
  common::Rng rng = common::Rng(seed, "world2d/scene_generator", static_cast<uint64_t>(k)).fork(static_cast<uint64_t>(try_index));
  const double th = spec.wall_thickness_m;
  Layout L;
  const int n = spec.rooms_lo + static_cast<int>(rng.below(static_cast<uint64_t>(spec.rooms_hi - spec.rooms_lo + 1)));
  L.depth = round_to(rng.uniform(spec.room_depth_lo, spec.room_depth_hi), 0.05);
  L.x.push_back(0.0);
  for (int i = 0; i < n; ++i) L.x.push_back(round_to(L.x.back() + rng.uniform(spec.room_width_lo, spec.room_width_hi), 0.05));
  const bool transpose = rng.bernoulli(0.5);  // rooms in a column instead of a row
  const double dw = spec.door_width_m;
  std::vector<Polygon> keep_out;
  for (int i = 1; i < n; ++i) {
    const double y = round_to(rng.uniform(0.5 + 0.5 * dw, L.depth - 0.5 - 0.5 * dw), 0.05);
    L.doors.push_back({L.x[static_cast<size_t>(i)], y});
    keep_out.push_back(rect_polygon({L.x[static_cast<size_t>(i)] - kDoorKeepOut_m, y - 0.5 * dw - 0.25,
                                     L.x[static_cast<size_t>(i)] + kDoorKeepOut_m, y + 0.5 * dw + 0.25}));
  }
  // Furniture: every listed item, each in a random room.
  std::map<std::string, int> used;
  for (size_t it = 0; it < spec.furniture.size(); ++it) {
    const SceneSpec::Item& item = spec.furniture[it];
    const FurnitureKind& kind = *find_kind(item.kind);
    const int count = item.count_lo + static_cast<int>(rng.below(static_cast<uint64_t>(item.count_hi - item.count_lo + 1)));
    for (int c = 0; c < count; ++c) {
      const int idx = used[item.kind]++;
      const std::string name = idx == 0 ? item.kind : item.kind + "_" + std::to_string(idx + 1);
      size_t room = rng.below(static_cast<uint64_t>(n));
      if (item.kind == "chair") {  // mostly in a room with a table or a desk
        std::vector<size_t> with_table;
        for (size_t r = 0; r < static_cast<size_t>(n); ++r) {
          const Rect in = interior(L, r, th);
          for (const Piece& q : L.pieces) {
            if ((q.name.rfind("table", 0) == 0 || q.name.rfind("desk", 0) == 0) && q.center.x > in.x0 &&
                q.center.x < in.x1) {
              with_table.push_back(r);
              break;
            }
          }
        }
        if (!with_table.empty() && rng.bernoulli(0.8)) room = with_table[rng.below(with_table.size())];
      }
      common::Rng prng = rng.fork(1000 + 100 * it + static_cast<uint64_t>(c));
      auto p = place(kind, name, interior(L, room, th), keep_out, L.pieces, spec.ceiling_height_m, prng);
      if (!p) {
        if (why_not) *why_not = "furniture[" + std::to_string(it) + "] ('" + item.kind + "') found no free place";
        if (failed_item) *failed_item = static_cast<int>(it);
        return {};
      }
      L.pieces.push_back(std::move(*p));
    }
  }

  // The file.
  auto P = [&](double x, double y) { return transpose ? "[" + num(y) + ", " + num(x) + "]" : "[" + num(x) + ", " + num(y) + "]"; };
  const std::string name = spec.name + "_s" + std::to_string(seed) + "_" + (k < 10 ? "0" : "") + std::to_string(k);
  const double W = L.x.back(), D = L.depth;
  std::ostringstream o;
  o << "# Generated by `runner scenes generate " << std::filesystem::path(spec.file).filename().string() << " --seed "
    << seed << "` (scene " << k << ", drawing " << try_index << "): " << n << (n == 1 ? " room" : " rooms") << ", "
    << L.pieces.size() << " pieces of furniture.\n";
  o << "name = \"" << name << "\"\n";
  o << "wall_height_m = " << num(spec.wall_height_m) << "\n";
  o << "ceiling_height_m = " << num(spec.ceiling_height_m) << "\n";
  o << "wall_thickness_m = " << num(th) << "\n\n";
  o << "outline = [" << P(0, 0) << ", " << P(W, 0) << ", " << P(W, D) << ", " << P(0, D) << "]\n";
  for (int i = 1; i < n; ++i) {
    o << "\n[[wall]]\npoints = [" << P(L.x[static_cast<size_t>(i)], 0) << ", " << P(L.x[static_cast<size_t>(i)], D) << "]\n";
  }
  static const char* const kRoomNames[] = {"room_a", "room_b", "room_c"};
  for (size_t i = 0; i < L.doors.size(); ++i) {
    o << "\n[[door]]\nname = \"door_" << kRoomNames[i] + 5 << "_" << kRoomNames[i + 1] + 5 << "\"\ncenter = "
      << P(L.doors[i].x, L.doors[i].y) << "\nwidth_m = " << num(dw) << "\n";
  }
  for (int i = 0; i < n; ++i) {
    const double x0 = L.x[static_cast<size_t>(i)], x1 = L.x[static_cast<size_t>(i) + 1];
    o << "\n[[room]]\nname = \"" << kRoomNames[i] << "\"\npolygon = [" << P(x0, 0) << ", " << P(x1, 0) << ", " << P(x1, D)
      << ", " << P(x0, D) << "]\n";
  }
  for (const Piece& p : L.pieces) {
    o << "\n[[furniture]]\nname = \"" << p.name << "\"\nheight_m = " << num(p.height) << "\n";
    if (p.round) {
      o << "polygon = [";
      for (size_t i = 0; i < p.footprint.size(); ++i) o << (i ? ", " : "") << P(p.footprint[i].x, p.footprint[i].y);
      o << "]\n";
    } else {
      double w = p.width, d = p.depth, yaw = p.yaw_deg;
      if (transpose) {
        // Mirroring about y = x: an axis-aligned box swaps its sides, a turned one turns by 90 - yaw.
        if (yaw == 0.0) std::swap(w, d); else yaw = 90.0 - yaw;
      }
      o << "box = { center = " << P(p.center.x, p.center.y) << ", size = [" << num(w) << ", " << num(d) << "]";
      if (yaw != 0.0) o << ", yaw_deg = " << num(yaw);
      o << " }\n";
    }
  }
  return o.str();
}

std::vector<GeneratedScene> generate_scenes(const SceneSpec& spec, uint64_t seed, int count, const std::string& out_dir) {
  namespace fs = std::filesystem;
  fs::create_directories(out_dir);
  std::vector<GeneratedScene> out;
  SceneCheckOptions check;
  check.start_goal_pairs = spec.start_goal_pairs;
  for (int k = 0; k < count; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<int> item_failures(spec.furniture.size(), 0);
    std::string last;
    bool done = false;
    for (int t = 0; t < spec.max_tries && !done; ++t) {
      std::string why;
      int item = -1;
      const std::string text = generate_scene_text(spec, seed, k, t, &why, &item);
      if (text.empty()) {
        if (item >= 0) ++item_failures[static_cast<size_t>(item)];
        last = why;
        continue;
      }
      const std::string name = text.substr(text.find("name = \"") + 8, text.find('"', text.find("name = \"") + 8) - text.find("name = \"") - 8);
      const fs::path final_path = fs::path(out_dir) / (name + ".toml");
      const fs::path tmp = fs::path(out_dir) / ("." + name + ".toml.tmp-" + std::to_string(::getpid()));
      {
        std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
        if (!f) throw std::runtime_error(tmp.string() + ": cannot open for writing");
        f << text;
        f.close();
        if (!f) throw std::runtime_error(tmp.string() + ": write failed");
      }
      std::vector<std::string> problems;
      try {
        problems = check_scene(load_scene(tmp.string()), check);
      } catch (const SceneError& e) {
        problems.push_back(std::string("does not load: ") + e.what());
      }
      if (!problems.empty()) {
        fs::remove(tmp);
        last = problems.front();
        continue;
      }
      std::error_code ec;
      fs::rename(tmp, final_path, ec);
      if (ec) {
        fs::remove(tmp);
        throw std::runtime_error(final_path.string() + ": cannot rename the temporary file: " + ec.message());
      }
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      out.push_back({name, final_path.string(), t + 1, s});
      done = true;
    }
    if (!done) {
      const auto worst = std::max_element(item_failures.begin(), item_failures.end());
      std::ostringstream m;
      if (worst != item_failures.end() && *worst > 0) {
        const size_t i = static_cast<size_t>(worst - item_failures.begin());
        m << spec.file << ":" << spec.furniture[i].line << ": furniture[" << i << "]: '" << spec.furniture[i].kind
          << "' found no free place in " << *worst << " of " << spec.max_tries << " drawings of scene " << k
          << " (seed " << seed << "): too much furniture for the rooms";
      } else {
        m << spec.file << ":1: (spec): scene " << k << " (seed " << seed << ") failed its checks in all "
          << spec.max_tries << " drawings; the last: " << last;
      }
      throw SceneSpecError(m.str());
    }
  }
  return out;
}

}  // namespace world2d
