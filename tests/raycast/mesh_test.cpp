#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <utility>
#include <stdexcept>
#include <string>

#include "raycast/mesh.h"
#include "world2d/testing/scenes.h"

namespace {

using raycast_test::box;

std::string error_of(const world2d::Scene& s) {
  try {
    raycast::extrude_scene(s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Extrusion, BoxGetsSidesTopFloorAndCeiling) {
  world2d::Scene s;
  s.furniture.push_back(box("desk", 0, 0, 1, 1, 0.7));
  s.ceiling_height_m = 2.5;
  const raycast::TriangleMesh m = raycast::extrude_scene(s, {true, 3.0});
  // 4 sides x 2 + top fan 2 + floor 2 + ceiling 2.
  EXPECT_EQ(m.triangles.size(), 14u);
  int at_top = 0, at_ceiling = 0;
  for (const raycast::Vec3f& v : m.vertices) {
    if (v.z == 0.7f) ++at_top;
    if (v.z == 2.5f) {
      ++at_ceiling;
      EXPECT_TRUE(std::abs(v.x) == 3.0f || std::abs(v.x) == 4.0f);  // bbox grown by the margin
    }
  }
  EXPECT_EQ(at_top, 4);
  EXPECT_EQ(at_ceiling, 4);
  for (const auto& t : m.triangles)
    for (uint32_t i : t) EXPECT_LT(i, m.vertices.size());
}

TEST(Extrusion, BlocksTallerThanTheCeilingAreCutAndHaveNoTop) {
  world2d::Scene s;
  s.walls.push_back(box("wall", 0, 0, 5, 0.1, 3.0));
  s.ceiling_height_m = 2.5;
  const raycast::TriangleMesh m = raycast::extrude_scene(s, {true, 1.0});
  EXPECT_EQ(m.triangles.size(), 8u + 4u);
  for (const raycast::Vec3f& v : m.vertices) EXPECT_LE(v.z, 2.5f);
}

TEST(Extrusion, FloorAndCeilingCanBeLeftOut) {
  world2d::Scene s;
  s.furniture.push_back(box("desk", 0, 0, 1, 1, 0.7));
  raycast::ExtrusionSpec spec;
  spec.floor_and_ceiling = false;
  const raycast::TriangleMesh m = raycast::extrude_scene(s, spec);
  EXPECT_EQ(m.triangles.size(), 10u);
  for (const raycast::Vec3f& v : m.vertices) EXPECT_TRUE(v.z == 0.0f || v.z == 0.7f);
}

TEST(Extrusion, BadBlocksAreNamedWithTheFileAndIndex) {
  world2d::Scene s;
  s.source_path = "experiments/scenes/x.toml";
  s.furniture.push_back(box("desk", 0, 0, 1, 1, 0.7));
  s.furniture.push_back(box("couch", 0, 0, 1, 1, 0.0));
  EXPECT_NE(error_of(s).find("experiments/scenes/x.toml: furniture[1] 'couch': height_m"),
            std::string::npos)
      << error_of(s);
  s.furniture[1].height_m = 0.8;
  // Clockwise.
  s.furniture[1].footprint = {{0, 0}, {0, 1}, {1, 1}, {1, 0}};
  EXPECT_NE(error_of(s).find("furniture[1] 'couch': footprint is not convex"), std::string::npos);
  // Non-convex (an L).
  s.furniture[1].footprint = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  EXPECT_NE(error_of(s).find("not convex"), std::string::npos);
  s.furniture[1].footprint = {{0, 0}, {2, 0}};
  EXPECT_NE(error_of(s).find("needs at least 3"), std::string::npos);
  s.furniture.pop_back();
  s.walls.push_back(box("wall", 0, 0, 1, 1, std::nan("")));
  EXPECT_NE(error_of(s).find("walls[0] 'wall'"), std::string::npos);
  s.walls.clear();
  s.ceiling_height_m = 0.0;
  EXPECT_NE(error_of(s).find("experiments/scenes/x.toml: ceiling_height_m"), std::string::npos);
}

TEST(Extrusion, LivingRoomExtrudes) {
  const raycast::TriangleMesh m = raycast::extrude_scene(raycast_test::living_room());
  // 6 walls x 8 (no tops: as tall as the ceiling), 5 boxes x (8 + 2) and a
  // pentagon (10 + 3), floor and ceiling.
  EXPECT_EQ(m.triangles.size(), 6u * 8 + 4u * 10 + 10u + 13u + 4u);
}

TEST(HumanPrism, ClosedThirtyTwoSidedPrismOnTheCylinder) {
  const raycast::TriangleMesh m = raycast::human_prism();
  EXPECT_EQ(m.vertices.size(), 64u);
  EXPECT_EQ(m.triangles.size(), 32u * 2 + 30u * 2);
  for (const raycast::Vec3f& v : m.vertices) {
    EXPECT_NEAR(std::hypot(v.x, v.y), 0.25, 1e-6);
    EXPECT_TRUE(v.z == 0.0f || v.z == 1.75f);
  }
  // Closed: every edge is shared by exactly two triangles.
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) {
      uint32_t a = t[k], b = t[(k + 1) % 3];
      if (a > b) std::swap(a, b);
      ++edges[{a, b}];
    }
  for (const auto& [edge, count] : edges) EXPECT_EQ(count, 2);
}

}  // namespace
