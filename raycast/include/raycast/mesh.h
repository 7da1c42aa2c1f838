// Extrusion of a world2d floor plan into the triangle mesh the depth camera
// casts against, and the human's prism. Exposed so tests and benchmarks can
// build the very same geometry the camera uses.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "world2d/scene.h"
#include "world2d/world2d.h"

namespace raycast {

// The human as the camera sees it (docs/design.md section 2): a closed 32-sided
// prism whose vertices lie on world2d's cylinder (0.25 m radius, 1.75 m tall).
inline constexpr double kHumanRadius_m = world2d::kHumanRadius_m;
inline constexpr double kHumanHeight_m = world2d::kHumanHeight_m;
inline constexpr int kHumanSides = 32;

struct Vec3f {
  float x = 0.0f;
  float y = 0.0f;
  float z = 0.0f;  // height above the floor, metres
};

struct TriangleMesh {
  std::vector<Vec3f> vertices;
  std::vector<std::array<uint32_t, 3>> triangles;  // indices into vertices
};

struct ExtrusionSpec {
  // The depth camera leaves them out and treats floor and ceiling as exact
  // planes instead (raycast.h); drawings and exports want them in the mesh.
  bool floor_and_ceiling = true;
  // Floor and ceiling are one rectangle each, the bounding box of all walls,
  // furniture, rooms and the outline grown by this margin, so that every ray of a camera
  // inside the box meets floor or ceiling before its range runs out.
  double floor_margin_m = 20.0;
};

// Walls and furniture become prisms (side faces and, where lower than the
// ceiling, a top face; no bottom face, it lies on the floor), plus the floor
// at z = 0 and the ceiling at scene.ceiling_height_m: indoor rooms have
// ceilings, without one the upper rays would read "far" over the walls.
// Blocks taller than the ceiling are cut there. Throws std::invalid_argument naming the scene's
// source_path and the block ("walls[3] 'wall'") when a footprint has fewer
// than 3 vertices, is not convex and counter-clockwise, or height_m <= 0,
// and naming ceiling_height_m when it is not > 0.
TriangleMesh extrude_scene(const world2d::Scene& scene, const ExtrusionSpec& spec = {});

// The human's closed prism centred on the origin, standing on z = 0.
TriangleMesh human_prism(double radius_m = kHumanRadius_m, double height_m = kHumanHeight_m,
                         int sides = kHumanSides);

}  // namespace raycast
