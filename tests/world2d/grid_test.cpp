#include <gtest/gtest.h>

#include <cmath>

#include "common/rng.h"
#include "test_util.h"
#include "world2d/world2d.h"

namespace world2d {
namespace {

TEST(Grid, FreeCellsAreClearOfObstaclesByTheInflation) {
  const Scene s = test::scene("living_room");
  const double infl = kHumanRadius_m + 0.05;
  const OccupancyGrid g = OccupancyGrid::build(s, infl);
  int free = 0, blocked_clear = 0;
  for (int iy = 0; iy < g.height(); ++iy) {
    for (int ix = 0; ix < g.width(); ++ix) {
      const Vec2 c = g.center_of({ix, iy});
      const bool inside = point_in_polygon(s.outline, c);
      const double d = distance_to_obstacles(s, c);
      if (g.is_free({ix, iy})) {
        ++free;
        ASSERT_TRUE(inside);
        ASSERT_GT(d, infl) << ix << "," << iy;
      } else if (inside && d > infl + 1e-9) {
        // Only the outline's own distance rule may block such a cell.
        ++blocked_clear;
      }
    }
  }
  EXPECT_GT(free, 1000);
  EXPECT_LT(blocked_clear, free / 50);
}

TEST(Grid, AStarPathIsValid) {
  const Scene s = test::scene("flat");
  const OccupancyGrid g = OccupancyGrid::build(s, kHumanRadius_m + 0.05);
  common::Rng rng(7, "grid-test");
  int found = 0;
  for (int trial = 0; trial < 20; ++trial) {
    GridCell a, b;
    do a = {static_cast<int>(rng.below(g.width())), static_cast<int>(rng.below(g.height()))};
    while (!g.is_free(a));
    do b = {static_cast<int>(rng.below(g.width())), static_cast<int>(rng.below(g.height()))};
    while (!g.is_free(b));
    const auto path = astar(g, a, b);
    if (path.empty()) continue;  // disconnected pieces exist (behind furniture)
    ++found;
    ASSERT_EQ(path.front(), a);
    ASSERT_EQ(path.back(), b);
    for (size_t i = 0; i < path.size(); ++i) {
      ASSERT_TRUE(g.is_free(path[i]));
      if (i == 0) continue;
      const int dx = path[i].ix - path[i - 1].ix, dy = path[i].iy - path[i - 1].iy;
      ASSERT_LE(std::abs(dx), 1);
      ASSERT_LE(std::abs(dy), 1);
      ASSERT_FALSE(dx == 0 && dy == 0);
      if (dx != 0 && dy != 0) {  // no corner cutting
        ASSERT_TRUE(g.is_free({path[i - 1].ix + dx, path[i - 1].iy}));
        ASSERT_TRUE(g.is_free({path[i - 1].ix, path[i - 1].iy + dy}));
      }
    }
  }
  EXPECT_GE(found, 12);
}

TEST(Grid, PathCrossesRoomsThroughDoorsAndIsShortened) {
  const Scene s = test::scene("flat");
  const OccupancyGrid g = OccupancyGrid::build(s, kHumanRadius_m + 0.05);
  const Vec2 from{1.5, 3.0}, to{7.5, 8.0};  // living room -> study
  const auto p = plan_path(g, from, to);
  ASSERT_GE(p.size(), 3u);
  EXPECT_DOUBLE_EQ(p.front().x, from.x);
  EXPECT_DOUBLE_EQ(p.back().y, to.y);
  double length = 0.0;
  for (size_t i = 1; i < p.size(); ++i) {
    const double len = std::hypot(p[i].x - p[i - 1].x, p[i].y - p[i - 1].y);
    length += len;
    for (double t = 0; t <= 1.0; t += 0.02) {
      const Vec2 q{p[i - 1].x + t * (p[i].x - p[i - 1].x), p[i - 1].y + t * (p[i].y - p[i - 1].y)};
      ASSERT_GT(distance_to_obstacles(s, q), kHumanRadius_m) << "segment " << i;
    }
  }
  EXPECT_LT(length, 14.0);
  EXPECT_LT(p.size(), 20u);  // line-of-sight shortening worked
}

TEST(Grid, BlockedTargetHasNoPath) {
  const Scene s = test::scene("office");
  OccupancyGrid g = OccupancyGrid::build(s, kRobotRadius_m + 0.1);
  const GridCell a = g.cell_of({3.0, 3.0});
  const GridCell inside_desk = g.cell_of({0.8, 4.6});
  EXPECT_TRUE(astar(g, a, inside_desk).empty());
  // Walling the target in with a blocked ring disconnects it.
  const Vec2 target{4.8, 1.0};
  const GridCell t = g.cell_of(target);
  ASSERT_FALSE(astar(g, a, t).empty());
  for (double ang = 0.0; ang < 2 * std::numbers::pi; ang += 0.01) {
    g.block_disc({target.x + 0.5 * std::cos(ang), target.y + 0.5 * std::sin(ang)}, 0.08);
  }
  EXPECT_TRUE(g.is_free(t));
  EXPECT_TRUE(astar(g, a, t).empty());
}

}  // namespace
}  // namespace world2d
