#include "raycast/mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace raycast {
namespace {

std::string block_place(const world2d::Scene& scene, const char* list, size_t index,
                        const world2d::Block& block) {
  const std::string file = scene.source_path.empty() ? "scene '" + scene.name + "'"
                                                     : scene.source_path;
  return file + ": " + list + "[" + std::to_string(index) + "] '" + block.name + "'";
}

// Convex and counter-clockwise: every turn is to the left (collinear allowed).
bool convex_ccw(const world2d::Polygon& p) {
  const size_t n = p.size();
  double area2 = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const world2d::Vec2& a = p[i];
    const world2d::Vec2& b = p[(i + 1) % n];
    const world2d::Vec2& c = p[(i + 2) % n];
    const double cross = (b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x);
    if (cross < -1e-12) return false;
    area2 += a.x * b.y - b.x * a.y;
  }
  return area2 > 0.0;
}

void check_block(const world2d::Scene& scene, const char* list, size_t index,
                 const world2d::Block& block) {
  if (block.footprint.size() < 3)
    throw std::invalid_argument(block_place(scene, list, index, block) +
                                ": footprint has " + std::to_string(block.footprint.size()) +
                                " vertices, needs at least 3");
  if (!(block.height_m > 0.0) || !std::isfinite(block.height_m))
    throw std::invalid_argument(block_place(scene, list, index, block) +
                                ": height_m must be > 0, is " + std::to_string(block.height_m));
  for (const world2d::Vec2& v : block.footprint)
    if (!std::isfinite(v.x) || !std::isfinite(v.y))
      throw std::invalid_argument(block_place(scene, list, index, block) +
                                  ": footprint has a non-finite vertex");
  if (!convex_ccw(block.footprint))
    throw std::invalid_argument(block_place(scene, list, index, block) +
                                ": footprint is not convex and counter-clockwise");
}

uint32_t add_vertex(TriangleMesh& mesh, double x, double y, double z) {
  mesh.vertices.push_back({static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
  return static_cast<uint32_t>(mesh.vertices.size() - 1);
}

// Side quads of a prism over `footprint` from z0 to z1, and optionally its caps.
void add_prism(TriangleMesh& mesh, const world2d::Polygon& footprint, double z0, double z1,
               bool bottom_cap, bool top_cap) {
  const uint32_t n = static_cast<uint32_t>(footprint.size());
  const uint32_t base = static_cast<uint32_t>(mesh.vertices.size());
  for (const world2d::Vec2& v : footprint) add_vertex(mesh, v.x, v.y, z0);
  for (const world2d::Vec2& v : footprint) add_vertex(mesh, v.x, v.y, z1);
  for (uint32_t i = 0; i < n; ++i) {
    const uint32_t j = (i + 1) % n;
    mesh.triangles.push_back({base + i, base + j, base + n + j});
    mesh.triangles.push_back({base + i, base + n + j, base + n + i});
  }
  // A fan suffices: footprints are convex.
  for (uint32_t i = 1; i + 1 < n; ++i) {
    if (top_cap) mesh.triangles.push_back({base + n, base + n + i, base + n + i + 1});
    if (bottom_cap) mesh.triangles.push_back({base, base + i + 1, base + i});
  }
}

}  // namespace

TriangleMesh extrude_scene(const world2d::Scene& scene, const ExtrusionSpec& spec) {
  const double ceiling_m = scene.ceiling_height_m;
  if (!(ceiling_m > 0.0) || !std::isfinite(ceiling_m))
    throw std::invalid_argument(
        (scene.source_path.empty() ? "scene '" + scene.name + "'" : scene.source_path) +
        ": ceiling_height_m must be > 0, is " + std::to_string(ceiling_m));
  if (!(spec.floor_margin_m >= 0.0) || !std::isfinite(spec.floor_margin_m))
    throw std::invalid_argument("ExtrusionSpec.floor_margin_m must be >= 0");

  TriangleMesh mesh;
  double min_x = std::numeric_limits<double>::infinity(), min_y = min_x;
  double max_x = -min_x, max_y = -min_x;
  auto grow = [&](const world2d::Polygon& p) {
    for (const world2d::Vec2& v : p) {
      min_x = std::min(min_x, v.x);
      min_y = std::min(min_y, v.y);
      max_x = std::max(max_x, v.x);
      max_y = std::max(max_y, v.y);
    }
  };
  auto add_blocks = [&](const std::vector<world2d::Block>& blocks, const char* list) {
    for (size_t i = 0; i < blocks.size(); ++i) {
      const world2d::Block& block = blocks[i];
      check_block(scene, list, i, block);
      grow(block.footprint);
      const double top_m = std::min(block.height_m, ceiling_m);
      add_prism(mesh, block.footprint, 0.0, top_m, false, block.height_m < ceiling_m);
    }
  };
  add_blocks(scene.walls, "walls");
  add_blocks(scene.furniture, "furniture");
  for (const world2d::Room& room : scene.rooms) grow(room.area);
  grow(scene.outline);
  if (!(min_x <= max_x)) min_x = max_x = min_y = max_y = 0.0;  // nothing to bound
  min_x -= spec.floor_margin_m;
  min_y -= spec.floor_margin_m;
  max_x += spec.floor_margin_m;
  max_y += spec.floor_margin_m;

  if (!spec.floor_and_ceiling) return mesh;
  for (const double z : {0.0, ceiling_m}) {
    const uint32_t a = add_vertex(mesh, min_x, min_y, z);
    const uint32_t b = add_vertex(mesh, max_x, min_y, z);
    const uint32_t c = add_vertex(mesh, max_x, max_y, z);
    const uint32_t d = add_vertex(mesh, min_x, max_y, z);
    mesh.triangles.push_back({a, b, c});
    mesh.triangles.push_back({a, c, d});
  }
  return mesh;
}

TriangleMesh human_prism(double radius_m, double height_m, int sides) {
  if (!(radius_m > 0.0) || !(height_m > 0.0) || sides < 3)
    throw std::invalid_argument("human_prism: needs radius_m > 0, height_m > 0, sides >= 3");
  world2d::Polygon ring;
  for (int i = 0; i < sides; ++i) {
    const double a = 2.0 * std::numbers::pi * i / sides;
    ring.push_back({radius_m * std::cos(a), radius_m * std::sin(a)});
  }
  TriangleMesh mesh;
  add_prism(mesh, ring, 0.0, height_m, true, true);
  return mesh;
}

}  // namespace raycast
