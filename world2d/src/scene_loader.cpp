// The scene file parser (format in world2d/README.md). Every problem becomes a
// SceneError "FILE:LINE: KEY: problem" so a human can fix the file at once.
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "geometry.h"
#include "common/hash.h"
#include "common/toml.h"
#include "world2d/world2d.h"

namespace world2d {
namespace {

using namespace geom;

// The scene's own checks on top of the shared TOML reading (common/toml.h).
class Parser : public common::TomlReader {
 public:
  using common::TomlReader::TomlReader;

  Vec2 point(const toml::node& n, const std::string& key) const {
    const std::vector<double> v = numbers(n, key, 2, "a point [x, y]");
    return {v[0], v[1]};
  }

  // A list of at least `min_points` points; a repeated first point at the end
  // (an explicitly closed ring) is dropped.
  Polygon points(const toml::node& n, const std::string& key, size_t min_points,
                 const char* what) const {
    const toml::array& a = array(n, key);
    Polygon poly;
    for (size_t i = 0; i < a.size(); ++i) {
      poly.push_back(point(*a.get(i), key + "[" + std::to_string(i) + "]"));
    }
    if (poly.size() >= 2 && norm(poly.front() - poly.back()) < 1e-12) poly.pop_back();
    if (poly.size() < min_points) {
      fail(&n, key, std::string(what) + " needs at least " + std::to_string(min_points) +
                        " distinct points, found " + std::to_string(poly.size()));
    }
    return poly;
  }

  // A simple polygon with area, returned counter-clockwise.
  Polygon polygon(const toml::node& n, const std::string& key) const {
    Polygon poly = points(n, key, 3, "polygon is not closed: it");
    for (size_t i = 0; i < poly.size(); ++i) {
      if (norm(poly[i] - poly[(i + 1) % poly.size()]) < 0.01) {
        fail(&n, key, "degenerate polygon: vertices " + std::to_string(i) + " and " +
                          std::to_string((i + 1) % poly.size()) + " are closer than 1 cm");
      }
    }
    const double area = signed_area(poly);
    if (std::abs(area) < 1e-4) fail(&n, key, "degenerate polygon: zero area");
    if (self_intersects(poly)) fail(&n, key, "polygon edges cross each other");
    if (area < 0) std::reverse(poly.begin(), poly.end());
    return poly;
  }

  double positive(const toml::node& n, const std::string& key) const {
    const double v = number(n, key);
    if (!(v > 0.0)) fail(&n, key, "must be a positive number");
    return v;
  }
};

Polygon box_polygon(Vec2 c, double w, double d, double yaw_deg) {
  const double a = yaw_deg * std::numbers::pi / 180.0;
  const Vec2 u{std::cos(a), std::sin(a)}, v{-std::sin(a), std::cos(a)};
  const double hw = 0.5 * w, hd = 0.5 * d;
  return {c + (-hw) * u + (-hd) * v, c + hw * u + (-hd) * v, c + hw * u + hd * v,
          c + (-hw) * u + hd * v};
}

Polygon ccw(Polygon p) {
  if (signed_area(p) < 0) std::reverse(p.begin(), p.end());
  return p;
}

// One straight wall piece from `a` to `b`, occupying normal offsets
// [off_lo, off_hi], extended along its axis by ext_start/ext_end, with the door
// gaps cut out. Returns whether any door touched it (per door index).
struct WallSegment {
  Vec2 a, b;
  double off_lo, off_hi;
  double ext_start, ext_end;
  double door_tolerance_lo, door_tolerance_hi;
};

void cut_and_emit(const WallSegment& w, const std::vector<Door>& doors,
                  std::vector<bool>& door_used, double height_m, std::vector<Block>& out) {
  const double len = norm(w.b - w.a);
  const Vec2 u = (1.0 / len) * (w.b - w.a);
  const Vec2 n{-u.y, u.x};
  std::vector<std::pair<double, double>> gaps;
  for (size_t i = 0; i < doors.size(); ++i) {
    const Vec2 rel = doors[i].center - w.a;
    const double s = dot(rel, u), o = dot(rel, n);
    if (s < -1e-9 || s > len + 1e-9) continue;
    if (o < w.door_tolerance_lo || o > w.door_tolerance_hi) continue;
    door_used[i] = true;
    gaps.emplace_back(s - 0.5 * doors[i].width_m, s + 0.5 * doors[i].width_m);
  }
  std::sort(gaps.begin(), gaps.end());
  std::vector<std::pair<double, double>> pieces;
  double lo = -w.ext_start;
  const double hi = len + w.ext_end;
  for (const auto& [g0, g1] : gaps) {
    if (g0 > lo) pieces.emplace_back(lo, std::min(g0, hi));
    lo = std::max(lo, g1);
  }
  if (hi > lo) pieces.emplace_back(lo, hi);
  for (const auto& [p, q] : pieces) {
    if (q - p < 0.02) continue;  // a sliver next to a door is not a wall
    Polygon r{w.a + p * u + w.off_lo * n, w.a + q * u + w.off_lo * n,
              w.a + q * u + w.off_hi * n, w.a + p * u + w.off_hi * n};
    out.push_back(Block{"wall", ccw(std::move(r)), height_m});
  }
}

bool inside_outline(const Polygon& outline, Vec2 p) {
  return inside_strict(outline, p) || distance_to_boundary(outline, p) <= 1e-6;
}

}  // namespace

namespace {

Scene parse_scene(const std::string& path) {
  const Parser P(path);
  const toml::table root = P.parse_file();
  P.only_keys(root, "", {"name", "wall_height_m", "ceiling_height_m", "wall_thickness_m",
                          "outline", "wall", "door", "room", "furniture"});
  Scene scene;
  scene.source_path = path;
  scene.name = P.string(P.require(root, "", "name"), "name");
  if (scene.name.empty()) P.fail(root.get("name"), "name", "must not be empty");
  scene.wall_height_m = P.positive(P.require(root, "", "wall_height_m"), "wall_height_m");
  scene.ceiling_height_m =
      P.positive(P.require(root, "", "ceiling_height_m"), "ceiling_height_m");
  if (const toml::node* t = root.get("wall_thickness_m")) {
    scene.wall_thickness_m = P.positive(*t, "wall_thickness_m");
  }
  const double th = scene.wall_thickness_m;
  scene.outline = P.polygon(P.require(root, "", "outline"), "outline");

  // Doors first: walls are cut by them.
  std::vector<const toml::node*> door_nodes;
  if (const toml::node* dn = root.get("door")) {
    const toml::array& arr = P.array(*dn, "door");
    for (size_t i = 0; i < arr.size(); ++i) {
      const std::string k = "door[" + std::to_string(i) + "].";
      const toml::table& t = P.table(*arr.get(i), "door[" + std::to_string(i) + "]");
      P.only_keys(t, k, {"name", "center", "width_m"});
      Door d;
      d.name = P.string(P.require(t, k, "name"), k + "name");
      d.center = P.point(P.require(t, k, "center"), k + "center");
      d.width_m = P.positive(P.require(t, k, "width_m"), k + "width_m");
      scene.doors.push_back(d);
      door_nodes.push_back(&t);
    }
  }
  std::vector<bool> door_used(scene.doors.size(), false);

  // Outer walls: strips outside the outline, extended at convex corners so
  // that the corners are closed.
  {
    const Polygon& o = scene.outline;
    const size_t n = o.size();
    auto convex = [&](size_t i) {
      const Vec2 e0 = o[i] - o[(i + n - 1) % n];
      const Vec2 e1 = o[(i + 1) % n] - o[i];
      return cross(e0, e1) > 0;
    };
    for (size_t i = 0; i < n; ++i) {
      // For a CCW outline the outside is to the right, i.e. negative offsets.
      WallSegment w{o[i], o[(i + 1) % n], -th, 0.0, convex(i) ? th : 0.0,
                    convex((i + 1) % n) ? th : 0.0, -th - 0.05, 0.05};
      cut_and_emit(w, scene.doors, door_used, scene.wall_height_m, scene.walls);
    }
  }

  if (const toml::node* wn = root.get("wall")) {
    const toml::array& arr = P.array(*wn, "wall");
    for (size_t i = 0; i < arr.size(); ++i) {
      const std::string k = "wall[" + std::to_string(i) + "].";
      const toml::table& t = P.table(*arr.get(i), "wall[" + std::to_string(i) + "]");
      P.only_keys(t, k, {"points", "thickness_m"});
      double wt = th;
      if (const toml::node* tn = t.get("thickness_m")) wt = P.positive(*tn, k + "thickness_m");
      const toml::node& pn = P.require(t, k, "points");
      const Polygon pts = P.points(pn, k + "points", 2, "an inner wall");
      for (size_t j = 0; j < pts.size(); ++j) {
        if (!inside_outline(scene.outline, pts[j])) {
          P.fail(&pn, k + "points[" + std::to_string(j) + "]", "point is outside the outline");
        }
        if (j + 1 < pts.size() && norm(pts[j + 1] - pts[j]) < 0.01) {
          P.fail(&pn, k + "points", "degenerate wall: points " + std::to_string(j) + " and " +
                                        std::to_string(j + 1) + " coincide");
        }
      }
      for (size_t j = 0; j + 1 < pts.size(); ++j) {
        // Joints between pieces of one polyline are closed by extending both.
        WallSegment w{pts[j], pts[j + 1], -0.5 * wt, 0.5 * wt, j > 0 ? 0.5 * wt : 0.0,
                      j + 2 < pts.size() ? 0.5 * wt : 0.0, -0.5 * wt - 0.05, 0.5 * wt + 0.05};
        cut_and_emit(w, scene.doors, door_used, scene.wall_height_m, scene.walls);
      }
    }
  }
  for (size_t i = 0; i < door_used.size(); ++i) {
    if (!door_used[i]) {
      P.fail(door_nodes[i], "door[" + std::to_string(i) + "].center",
             "door '" + scene.doors[i].name + "' lies on no wall");
    }
  }

  {
    const toml::node& rn = P.require(root, "", "room");
    const toml::array& arr = P.array(rn, "room");
    if (arr.empty()) P.fail(&rn, "room", "at least one room is needed");
    for (size_t i = 0; i < arr.size(); ++i) {
      const std::string k = "room[" + std::to_string(i) + "].";
      const toml::table& t = P.table(*arr.get(i), "room[" + std::to_string(i) + "]");
      P.only_keys(t, k, {"name", "polygon"});
      Room r;
      r.name = P.string(P.require(t, k, "name"), k + "name");
      const toml::node& pn = P.require(t, k, "polygon");
      r.area = P.polygon(pn, k + "polygon");
      for (const Vec2& v : r.area) {
        if (!inside_outline(scene.outline, v)) {
          P.fail(&pn, k + "polygon", "room '" + r.name + "' reaches outside the outline");
        }
      }
      for (const Room& other : scene.rooms) {
        if (other.name == r.name) P.fail(&t, k + "name", "room name '" + r.name + "' is used twice");
      }
      scene.rooms.push_back(std::move(r));
    }
  }

  if (const toml::node* fn = root.get("furniture")) {
    const toml::array& arr = P.array(*fn, "furniture");
    for (size_t i = 0; i < arr.size(); ++i) {
      const std::string k = "furniture[" + std::to_string(i) + "].";
      const toml::table& t = P.table(*arr.get(i), "furniture[" + std::to_string(i) + "]");
      P.only_keys(t, k, {"name", "height_m", "polygon", "box"});
      Block b;
      b.name = P.string(P.require(t, k, "name"), k + "name");
      if (b.name.empty() || b.name == "wall") P.fail(t.get("name"), k + "name", "needs a furniture name other than 'wall'");
      b.height_m = P.positive(P.require(t, k, "height_m"), k + "height_m");
      if (b.height_m > scene.ceiling_height_m) {
        P.fail(t.get("height_m"), k + "height_m", "is above the ceiling");
      }
      const toml::node* poly = t.get("polygon");
      const toml::node* box = t.get("box");
      const toml::node* shape = poly != nullptr ? poly : box;
      std::string shape_key = k + (poly != nullptr ? "polygon" : "box");
      if (poly != nullptr && box != nullptr) P.fail(box, k + "box", "give either polygon or box, not both");
      if (shape == nullptr) P.fail(&t, k + "polygon", "missing key (or box)");
      if (poly != nullptr) {
        b.footprint = P.polygon(*poly, shape_key);
      } else {
        const std::string bk = shape_key + ".";
        const toml::table& bt = P.table(*box, shape_key);
        P.only_keys(bt, bk, {"center", "size", "yaw_deg"});
        const Vec2 c = P.point(P.require(bt, bk, "center"), bk + "center");
        const toml::node& sn = P.require(bt, bk, "size");
        const Vec2 sz = P.point(sn, bk + "size");
        if (!(sz.x >= 0.02 && sz.y >= 0.02)) P.fail(&sn, bk + "size", "degenerate box: both sides must be at least 2 cm");
        double yaw = 0.0;
        if (const toml::node* yn = bt.get("yaw_deg")) yaw = P.number(*yn, bk + "yaw_deg");
        b.footprint = box_polygon(c, sz.x, sz.y, yaw);
      }
      if (b.footprint.size() > 8) {
        P.fail(shape, shape_key, "has " + std::to_string(b.footprint.size()) +
                                     " vertices; a piece takes 3 to 8 (split it into named parts)");
      }
      if (!is_strictly_convex_ccw(b.footprint)) {
        P.fail(shape, shape_key, "'" + b.name + "' is not convex (write it as several convex parts)");
      }
      for (const Vec2& v : b.footprint) {
        if (!inside_outline(scene.outline, v)) {
          std::ostringstream s;
          s << "'" << b.name << "' has vertex (" << v.x << ", " << v.y << ") outside the walls";
          P.fail(shape, shape_key, s.str());
        }
      }
      Vec2 c{0, 0};
      for (const Vec2& v : b.footprint) c = c + (1.0 / static_cast<double>(b.footprint.size())) * v;
      if (room_containing(scene, c) == nullptr) {
        P.fail(shape, shape_key, "'" + b.name + "' is outside every room");
      }
      scene.furniture.push_back(std::move(b));
    }
  }
  return scene;
}

}  // namespace

Scene load_scene(const std::string& path) {
  try {
    return parse_scene(path);
  } catch (const common::TomlError& e) {
    throw SceneError(e.what());
  }
}

Scene load_scene_by_name(const std::string& scenes_dir, const std::string& name) {
  const std::string path = (std::filesystem::path(scenes_dir) / (name + ".toml")).string();
  if (!std::filesystem::exists(path)) {
    throw SceneError(path + ":0: (file): no scene named '" + name + "' in " + scenes_dir);
  }
  Scene s = load_scene(path);
  if (s.name != name) {
    throw SceneError(path + ":1: name: the file declares '" + s.name + "', expected '" + name + "'");
  }
  return s;
}

std::vector<std::string> list_scene_names(const std::string& scenes_dir) {
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(scenes_dir)) {
    if (e.is_regular_file() && e.path().extension() == ".toml") names.push_back(e.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

Scene without_furniture(const Scene& scene) {
  Scene s = scene;
  s.furniture.clear();
  s.name += "/without_furniture";
  return s;
}

uint64_t scene_hash(const Scene& scene) {
  uint64_t h = common::xxh64(scene.name, 0);
  auto poly = [&](const Polygon& p) {
    h = common::xxh64(p.data(), p.size() * sizeof(Vec2), h);
  };
  auto num = [&](double v) { h = common::xxh64(&v, sizeof v, h); };
  for (const auto* list : {&scene.walls, &scene.furniture}) {
    num(static_cast<double>(list->size()));
    for (const Block& b : *list) {
      h = common::xxh64(b.name, h);
      poly(b.footprint);
      num(b.height_m);
    }
  }
  for (const Room& r : scene.rooms) {
    h = common::xxh64(r.name, h);
    poly(r.area);
  }
  poly(scene.outline);
  num(scene.wall_height_m);
  num(scene.ceiling_height_m);
  return h;
}

}  // namespace world2d
