#include "geometry.h"

#include <algorithm>
#include <cstddef>

#include "world2d/world2d.h"

namespace world2d::geom {

double signed_area(const Polygon& p) {
  double a = 0.0;
  for (size_t i = 0; i < p.size(); ++i) {
    const Vec2& u = p[i];
    const Vec2& v = p[(i + 1) % p.size()];
    a += u.x * v.y - v.x * u.y;
  }
  return 0.5 * a;
}

Vec2 closest_on_segment(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 ab = b - a;
  const double len2 = dot(ab, ab);
  if (len2 <= 0.0) return a;
  const double t = std::clamp(dot(p - a, ab) / len2, 0.0, 1.0);
  return a + t * ab;
}

double distance_to_segment(Vec2 p, Vec2 a, Vec2 b) {
  return norm(p - closest_on_segment(p, a, b));
}

double distance_to_boundary(const Polygon& poly, Vec2 p) {
  double d = 1e300;
  for (size_t i = 0; i < poly.size(); ++i) {
    d = std::min(d, distance_to_segment(p, poly[i], poly[(i + 1) % poly.size()]));
  }
  return d;
}

bool inside_strict(const Polygon& poly, Vec2 p) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[j];
    if ((a.y > p.y) != (b.y > p.y)) {
      const double x = (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x;
      if (p.x < x) in = !in;
    }
  }
  return in;
}

double distance_to_solid(const Polygon& poly, Vec2 p) {
  if (inside_strict(poly, p)) return 0.0;
  return distance_to_boundary(poly, p);
}

namespace {
int orientation(Vec2 a, Vec2 b, Vec2 c) {
  const double v = cross(b - a, c - a);
  const double eps = 1e-12;
  return v > eps ? 1 : (v < -eps ? -1 : 0);
}
bool on_segment(Vec2 a, Vec2 b, Vec2 p) {
  return std::min(a.x, b.x) - 1e-12 <= p.x && p.x <= std::max(a.x, b.x) + 1e-12 &&
         std::min(a.y, b.y) - 1e-12 <= p.y && p.y <= std::max(a.y, b.y) + 1e-12;
}
}  // namespace

bool segments_intersect(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const int o1 = orientation(a, b, c), o2 = orientation(a, b, d);
  const int o3 = orientation(c, d, a), o4 = orientation(c, d, b);
  if (o1 != o2 && o3 != o4) return true;
  if (o1 == 0 && on_segment(a, b, c)) return true;
  if (o2 == 0 && on_segment(a, b, d)) return true;
  if (o3 == 0 && on_segment(c, d, a)) return true;
  if (o4 == 0 && on_segment(c, d, b)) return true;
  return false;
}

bool self_intersects(const Polygon& poly) {
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
      if (adjacent) continue;
      if (segments_intersect(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n])) {
        return true;
      }
    }
  }
  return false;
}

bool is_strictly_convex_ccw(const Polygon& poly) {
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2 e1 = poly[(i + 1) % n] - poly[i];
    const Vec2 e2 = poly[(i + 2) % n] - poly[(i + 1) % n];
    if (cross(e1, e2) <= 1e-9 * norm(e1) * norm(e2)) return false;
  }
  return !self_intersects(poly);
}

Aabb bounds(const Polygon& poly) {
  Aabb b;
  for (const Vec2& v : poly) {
    b.lo.x = std::min(b.lo.x, v.x);
    b.lo.y = std::min(b.lo.y, v.y);
    b.hi.x = std::max(b.hi.x, v.x);
    b.hi.y = std::max(b.hi.y, v.y);
  }
  return b;
}

}  // namespace world2d::geom

namespace world2d {

bool point_in_polygon(const Polygon& polygon, Vec2 p) {
  if (polygon.size() < 3) return false;
  return geom::inside_strict(polygon, p) || geom::distance_to_boundary(polygon, p) <= 1e-9;
}

const Room* room_containing(const Scene& scene, Vec2 p) {
  for (const Room& r : scene.rooms) {
    if (point_in_polygon(r.area, p)) return &r;
  }
  return nullptr;
}

double distance_to_obstacles(const Scene& scene, Vec2 p) {
  double d = 1e300;
  for (const auto* list : {&scene.walls, &scene.furniture}) {
    for (const Block& b : *list) d = std::min(d, geom::distance_to_solid(b.footprint, p));
  }
  return d;
}

}  // namespace world2d
