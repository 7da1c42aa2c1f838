// Small 2D geometry shared by the loader, the grid and the episode.
#pragma once

#include <cmath>

#include "world2d/scene.h"

namespace world2d::geom {

inline Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
inline Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
inline Vec2 operator*(double s, Vec2 a) { return {s * a.x, s * a.y}; }
inline double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
inline double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
inline double norm(Vec2 a) { return std::sqrt(dot(a, a)); }

double signed_area(const Polygon& p);  // > 0 for counter-clockwise
// Closest point to p on segment [a, b].
Vec2 closest_on_segment(Vec2 p, Vec2 a, Vec2 b);
double distance_to_segment(Vec2 p, Vec2 a, Vec2 b);
// Distance from p to the polygon's boundary.
double distance_to_boundary(const Polygon& poly, Vec2 p);
// Strict even-odd test (boundary points may go either way).
bool inside_strict(const Polygon& poly, Vec2 p);
// Distance from p to the polygon as a solid (0 inside).
double distance_to_solid(const Polygon& poly, Vec2 p);
bool segments_intersect(Vec2 a, Vec2 b, Vec2 c, Vec2 d);  // proper or touching
// True when two non-adjacent edges of the polygon meet.
bool self_intersects(const Polygon& poly);
// Strictly convex (every turn > 0) for a counter-clockwise polygon.
bool is_strictly_convex_ccw(const Polygon& poly);

struct Aabb {
  Vec2 lo{1e300, 1e300};
  Vec2 hi{-1e300, -1e300};
};
Aabb bounds(const Polygon& poly);

}  // namespace world2d::geom
