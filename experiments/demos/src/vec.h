// Small 2D vector arithmetic for the demos module (world2d keeps its own private).
#pragma once

#include <cmath>
#include <vector>

#include "world2d/scene.h"

namespace demos {

using world2d::Vec2;

inline Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
inline Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
inline Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
inline Vec2 operator*(Vec2 a, double s) { return {s * a.x, s * a.y}; }
inline double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
inline double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
inline double norm(Vec2 a) { return std::sqrt(dot(a, a)); }

inline double distance_to_segment(Vec2 p, Vec2 a, Vec2 b) {
  const Vec2 d = b - a;
  const double l2 = dot(d, d);
  double u = l2 > 0.0 ? dot(p - a, d) / l2 : 0.0;
  u = u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
  return norm(p - (a + u * d));
}

// Distance from p to a polyline.
inline double distance_to_polyline(Vec2 p, const std::vector<Vec2>& line) {
  double best = 1e300;
  if (line.size() == 1) return norm(p - line[0]);
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const double d = distance_to_segment(p, line[i], line[i + 1]);
    if (d < best) best = d;
  }
  return best;
}

}  // namespace demos
