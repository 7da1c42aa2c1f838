#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/hash.h"
#include "common/rng.h"
#include "raycast/raycast.h"
#include "world2d/testing/scenes.h"
#include "world2d/world2d.h"

namespace {

using raycast::CameraSpec;
using raycast::DepthCamera;
using raycast::HumanInView;
using raycast_test::box;
using world2d::Pose2;

constexpr double kPi = std::numbers::pi;
constexpr int kW = 128, kH = 80;

// The pinhole model written out independently of the camera: slopes of the
// ray through a pixel centre relative to the optical axis.
double tan_half_h(double hfov_deg = 87.0) { return std::tan(hfov_deg * kPi / 360.0); }
double right_slope(int col, double hfov_deg = 87.0) {
  return (2.0 * (col + 0.5) / kW - 1.0) * tan_half_h(hfov_deg);
}
double up_slope(int row, double hfov_deg = 87.0) {
  return (1.0 - 2.0 * (row + 0.5) / kH) * tan_half_h(hfov_deg) * kH / kW;
}

// Depth along the axis where a ray of vertical slope `s` meets floor or
// ceiling (camera 0.45 m, ceiling 2.5 m), clipped at 6 m.
double floor_or_ceiling_depth(double s) {
  double d = 6.0;
  if (s < 0) d = 0.45 / -s;
  if (s > 0) d = (2.5 - 0.45) / s;
  return std::min(d, 6.0);
}

world2d::Scene empty_scene() {
  world2d::Scene s;
  s.name = "empty";
  return s;
}

TEST(DepthCamera, FlatWallReadsItsDistanceAlongTheAxisInEveryPixel) {
  // Wall face at x = 2 m, across the whole view, ceiling high.
  world2d::Scene s = empty_scene();
  s.walls.push_back(box("wall", 2.0, -20.0, 2.2, 20.0, 2.5));
  DepthCamera cam(s);
  const std::vector<float> f = cam.render({0, 0, 0}, {});
  ASSERT_EQ(f.size(), size_t(kW * kH));
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c) {
      const double expected = std::min(2.0, floor_or_ceiling_depth(up_slope(r)));
      ASSERT_NEAR(f[r * kW + c], expected, 1e-5 * std::max(1.0, expected)) << r << "," << c;
    }
  // The centre rows: the wall, not the ray length (which grows to 2.9 m at the edges).
  for (int r : {39, 40})
    for (int c = 0; c < kW; ++c) EXPECT_NEAR(f[r * kW + c], 2.0, 1e-5);
}

TEST(DepthCamera, RotatedAndMovedCameraSeesTheSameWall) {
  // The same geometry turned by 90 degrees and shifted: the frame must not change
  // beyond float round-off.
  world2d::Scene a = empty_scene(), b = empty_scene();
  a.walls.push_back(box("wall", 2.0, -20.0, 2.2, 20.0, 2.5));
  b.walls.push_back(box("wall", -17.0, 1.0, 23.0, 1.2, 2.5));  // face at y = 1
  DepthCamera ca(a), cb(b);
  const std::vector<float> fa = ca.render({0, 0, 0}, {});
  const std::vector<float> fb = cb.render({3.0, -1.0, kPi / 2}, {});
  for (size_t i = 0; i < fa.size(); ++i) ASSERT_NEAR(fa[i], fb[i], 2e-5) << i;
}

TEST(DepthCamera, BoxIsSeenOnlyInTheRowsItCovers) {
  // A box 1.0 m tall, front face at 3 m, 1 m wide; a low table (0.3 m) at 4 m
  // seen from above; nothing else within range.
  world2d::Scene s = empty_scene();
  s.furniture.push_back(box("cupboard", 3.0, -0.5, 3.5, 0.5, 1.0));
  DepthCamera cam(s);
  const std::vector<float> f = cam.render({0, 0, 0}, {});
  int box_rows = 0;
  for (int c : {60, 63, 64, 67}) {
    ASSERT_LT(std::abs(right_slope(c) * 3.5), 0.5);  // inside the box's width up to its back
    for (int r = 0; r < kH; ++r) {
      const double s_up = up_slope(r);
      const double z_at_face = 0.45 + s_up * 3.0;
      double expected;
      if (z_at_face >= 0.0 && z_at_face <= 1.0) {
        expected = 3.0;
        box_rows += c == 63;
      } else {
        expected = floor_or_ceiling_depth(s_up);
      }
      // No row may sit on an edge, or the expectation would be fragile.
      ASSERT_GT(std::abs(z_at_face - 1.0), 1e-3);
      ASSERT_NEAR(f[r * kW + c], expected, 1e-5 * std::max(1.0, expected)) << r << "," << c;
    }
  }
  // Rows 0.45 + s * 3 in [0, 1]: a band from the top edge down to the floor line.
  EXPECT_GT(box_rows, 20);
  EXPECT_LT(box_rows, kH);
}

TEST(DepthCamera, LowTableIsSeenFromAbove) {
  world2d::Scene s = empty_scene();
  s.furniture.push_back(box("coffee_table", 2.0, -0.5, 4.5, 0.5, 0.3));
  DepthCamera cam(s);
  const std::vector<float> f = cam.render({0, 0, 0}, {});
  const int c = 64;
  int top_rows = 0, front_rows = 0;
  for (int r = 0; r < kH; ++r) {
    const double s_up = up_slope(r);
    double expected = floor_or_ceiling_depth(s_up);
    const double z_front = 0.45 + s_up * 2.0;
    if (z_front >= 0.0 && z_front <= 0.3) {
      expected = 2.0;
      ++front_rows;
    } else if (s_up < 0 && 0.15 / -s_up > 2.0 && 0.15 / -s_up <= 4.5) {
      expected = 0.15 / -s_up;  // meets the top face at z = 0.3
      ++top_rows;
    }
    ASSERT_NEAR(f[r * kW + c], expected, 1e-5 * std::max(1.0, expected)) << r;
  }
  EXPECT_GT(top_rows, 0);
  EXPECT_GT(front_rows, 0);
}

TEST(DepthCamera, FloorCeilingAndRangeClipInAnEmptyRoom) {
  for (double hfov : {87.0, 120.0}) {
    CameraSpec spec;
    spec.hfov_deg = hfov;
    DepthCamera cam(empty_scene(), spec);
    const std::vector<float> f = cam.render({0.0, 0.0, 0.7}, {});
    int clipped_rows = 0, floor_rows = 0, ceiling_rows = 0;
    for (int r = 0; r < kH; ++r) {
      const double s_up = up_slope(r, hfov);
      const double expected = floor_or_ceiling_depth(s_up);
      if (expected == 6.0) ++clipped_rows;
      else if (s_up < 0) ++floor_rows;
      else ++ceiling_rows;
      for (int c = 0; c < kW; ++c) {
        if (expected == 6.0) ASSERT_EQ(f[r * kW + c], 6.0f) << r << "," << c;
        else ASSERT_NEAR(f[r * kW + c], expected, 1e-5 * expected) << r << "," << c;
      }
    }
    EXPECT_GT(clipped_rows, 0);
    EXPECT_GT(floor_rows, 0);
    EXPECT_GT(ceiling_rows, 0);
  }
}

TEST(DepthCamera, TheCeilingIsTheScenes) {
  world2d::Scene s = empty_scene();
  s.ceiling_height_m = 3.0;
  DepthCamera cam(s);
  const std::vector<float> f = cam.render({0, 0, 0}, {});
  const int r = 0;  // the top row looks up most steeply
  const double expected = (3.0 - 0.45) / up_slope(r);
  ASSERT_LT(expected, 6.0);
  EXPECT_NEAR(f[r * kW + 64], expected, 1e-5 * expected);
}

TEST(DepthCamera, SceneFilesRenderInRange) {
  // Every scene of experiments/scenes extrudes and renders: depth in (0, 6]
  // from the centre of each room, looking four ways.
  const std::string dir = PERNAV_SOURCE_DIR "/experiments/scenes";
  const std::vector<std::string> names = world2d::list_scene_names(dir);
  ASSERT_GE(names.size(), 6u);
  for (const std::string& name : names) {
    const world2d::Scene scene = world2d::load_scene_by_name(dir, name);
    DepthCamera cam(scene);
    for (const world2d::Room& room : scene.rooms) {
      double cx = 0, cy = 0;
      for (const world2d::Vec2& v : room.area) cx += v.x / room.area.size(), cy += v.y / room.area.size();
      if (world2d::distance_to_obstacles(scene, {cx, cy}) < 0.2) continue;
      for (int k = 0; k < 4; ++k) {
        const std::vector<float> f = cam.render({cx, cy, k * kPi / 2}, {});
        for (float d : f) {
          ASSERT_GT(d, 0.0f) << name << " " << room.name;
          ASSERT_LE(d, 6.0f) << name << " " << room.name;
        }
        // Indoors, walls and ceiling close most of the view.
        int closed = 0;
        for (float d : f) closed += d < 6.0f;
        EXPECT_GT(closed, kW * kH / 2) << name << " " << room.name << " heading " << k;
      }
    }
  }
}

TEST(DepthCamera, NothingInRangeReadsTheRange) {
  CameraSpec spec;
  spec.max_range_m = 0.4;  // closer than floor and ceiling anywhere in view
  DepthCamera cam(empty_scene(), spec);
  for (float d : cam.render({0, 0, 1.0}, {})) ASSERT_EQ(d, 0.4f);
}

// Which columns of the centre rows a human at (x, y) must and must not cover,
// for a camera at the origin looking along +x.
void expect_human_columns(const std::vector<float>& f, double hx, double hy) {
  const double r_in = 0.25 * std::cos(kPi / 32);
  int covered = 0;
  for (int r : {39, 40})
    for (int c = 0; c < kW; ++c) {
      const double s = right_slope(c);
      // Distance of the human's axis from the ray (in the floor plane); the
      // camera's right is -y.
      const double miss = std::abs(-hy - s * hx) / std::sqrt(1 + s * s);
      const float d = f[r * kW + c];
      if (miss < 0.99 * r_in) {
        EXPECT_GT(d, hx - 0.26) << c;
        EXPECT_LT(d, hx) << c;
        covered += r == 39;
      } else if (miss > 1.01 * 0.25) {
        EXPECT_EQ(d, 6.0f) << c;
      }
    }
  EXPECT_GT(covered, 5);
}

TEST(DepthCamera, HumanCylinderAppearsAtItsColumnsAndMovesWithIt) {
  DepthCamera cam(empty_scene());
  const std::vector<float> empty = cam.render({0, 0, 0}, {});
  const std::vector<float> left = cam.render({0, 0, 0}, {true, 3.0, 0.6});
  expect_human_columns(left, 3.0, 0.6);
  const std::vector<float> right = cam.render({0, 0, 0}, {true, 3.0, -0.6});
  expect_human_columns(right, 3.0, -0.6);
  EXPECT_NE(left, right);
  // Mirrored placement, mirrored image (the pixel grid is symmetric).
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c)
      EXPECT_NEAR(left[r * kW + c], right[r * kW + (kW - 1 - c)], 1e-4);
  // 1.75 m tall: at 3 m, rows looking above 1.75 m miss it.
  for (int r = 0; r < kH; ++r) {
    const double z = 0.45 + up_slope(r) * 2.8;
    if (z > 1.80) {
      EXPECT_EQ(left[r * kW + 40], empty[r * kW + 40]) << r;
    }
  }
  // Absent again: exactly the empty frame.
  EXPECT_EQ(cam.render({0, 0, 0}, {false, 3.0, 0.6}), empty);
  // The human is part of the world, not of the camera: it occludes walls.
  world2d::Scene s = empty_scene();
  s.walls.push_back(box("wall", 4.0, -20.0, 4.2, 20.0, 2.5));
  DepthCamera walled(s);
  const std::vector<float> w = walled.render({0, 0, 0}, {true, 3.0, 0.0});
  EXPECT_LT(w[39 * kW + 64], 3.0f);
  EXPECT_NEAR(w[39 * kW + 0], 4.0f, 1e-5);
}

TEST(DepthCamera, FramesAreIdenticalAcrossCamerasAndPacketSizes) {
  const world2d::Scene room = raycast_test::living_room();
  std::vector<DepthCamera> cams;
  for (int k : {16, 16, 8, 4, 1}) {
    CameraSpec spec;
    spec.packet_size = k;
    cams.emplace_back(room, spec);
  }
  common::Rng rng(7, "raycast-test-poses");
  for (int i = 0; i < 40; ++i) {
    const Pose2 pose{rng.uniform(0.4, 6.6), rng.uniform(0.4, 4.6), rng.uniform(-kPi, kPi)};
    const HumanInView human{i % 3 != 0, rng.uniform(0.4, 6.6), rng.uniform(0.4, 4.6)};
    const std::vector<float> ref = cams[0].render(pose, human);
    for (size_t k = 1; k < cams.size(); ++k)
      ASSERT_EQ(cams[k].render(pose, human), ref) << "camera " << k << " frame " << i;
  }
}

TEST(DepthCamera, FrameDoesNotDependOnWhereTheHumanStoodBefore) {
  // The human's geometry is rebuilt where it moves; a view must come out the
  // same whatever came before it.
  const world2d::Scene room = raycast_test::living_room();
  DepthCamera fresh(room), used(room);
  common::Rng rng(5, "raycast-test-history");
  for (int i = 0; i < 30; ++i)
    used.render({rng.uniform(0.4, 6.6), rng.uniform(0.4, 4.6), rng.uniform(-kPi, kPi)},
                {i % 4 != 0, rng.uniform(0.4, 6.6), rng.uniform(0.4, 4.6)});
  const Pose2 pose{1.2, 1.0, 0.6};
  const HumanInView human{true, 3.5, 2.6};
  EXPECT_EQ(used.render(pose, human), fresh.render(pose, human));
  EXPECT_EQ(used.render(pose, {}), fresh.render(pose, {}));
}

TEST(DepthCamera, GoldenHashOfAFixedView) {
  // Embree at isa=avx2, x86-64-v3, this module's mesh, scene layout and rays. A change
  // here is a change of every depth frame: update on purpose only, with
  // PERNAV_PRINT_GOLDEN=1 (see raycast/README.md).
  DepthCamera cam(raycast_test::living_room());
  const std::vector<float> f = cam.render({1.2, 1.0, 0.6}, {true, 3.5, 2.6});
  const uint64_t h = common::xxh64_span(std::span<const float>(f));
  if (const char* p = std::getenv("PERNAV_PRINT_GOLDEN"); p && std::string(p) == "1")
    std::printf("raycast golden frame hash: 0x%s\n", common::to_hex(h).c_str());
  EXPECT_EQ(common::to_hex(h), "72830d3bff299abb");
}

TEST(Dropout, RateIsAboutFivePercentAndTheStreamDecides) {
  DepthCamera cam(raycast_test::living_room());
  const std::vector<float> clean = cam.render({1.2, 1.0, 0.6}, {true, 3.5, 2.6});
  common::Rng a(11, "raycast-dropout"), b(11, "raycast-dropout"), c(12, "raycast-dropout");
  size_t dropped = 0, total = 0;
  const int frames = 200;
  for (int i = 0; i < frames; ++i) {
    const std::vector<float> na = raycast::with_dropout(clean, 0.05, a);
    const std::vector<float> nb = raycast::with_dropout(clean, 0.05, b);
    const std::vector<float> nc = raycast::with_dropout(clean, 0.05, c);
    ASSERT_EQ(na, nb);
    ASSERT_NE(na, nc);
    for (size_t p = 0; p < na.size(); ++p) {
      if (na[p] == 0.0f) ++dropped;
      else ASSERT_EQ(na[p], clean[p]);
    }
    total += na.size();
  }
  // 2 million draws: the standard deviation of the rate is 1.5e-4.
  EXPECT_NEAR(double(dropped) / total, 0.05, 1e-3);
  EXPECT_EQ(clean, cam.render({1.2, 1.0, 0.6}, {true, 3.5, 2.6}));  // clean left alone
}

TEST(Dropout, EdgeRatesAndBadRates) {
  std::vector<float> f(100, 2.0f);
  common::Rng rng(1, "raycast-dropout-edges");
  raycast::apply_dropout(f, 0.0, rng);
  EXPECT_EQ(f, std::vector<float>(100, 2.0f));
  raycast::apply_dropout(f, 1.0, rng);
  EXPECT_EQ(f, std::vector<float>(100, 0.0f));
  EXPECT_THROW(raycast::apply_dropout(f, -0.1, rng), std::invalid_argument);
  EXPECT_THROW(raycast::apply_dropout(f, std::nan(""), rng), std::invalid_argument);
}

// ---- human detection -------------------------------------------------------

void expect_unseen(const raycast::HumanDetection& d) {
  EXPECT_EQ(d.k_H, 0);
  EXPECT_EQ(d.d_H_m, -1.0);
  EXPECT_EQ(d.delta_alpha_H_rad, 0.0);
}

TEST(HumanDetection, SeenInTheOpenWithPolarCoordinates) {
  DepthCamera cam(empty_scene());
  raycast::HumanDetection d = cam.detect_human({0, 0, 0}, {true, 3.0, 0.0});
  EXPECT_EQ(d.k_H, 1);
  EXPECT_DOUBLE_EQ(d.d_H_m, 3.0);
  EXPECT_DOUBLE_EQ(d.delta_alpha_H_rad, 0.0);

  d = cam.detect_human({1.0, -1.0, 0.3}, {true, 3.0, 0.0});
  EXPECT_EQ(d.k_H, 1);
  EXPECT_DOUBLE_EQ(d.d_H_m, std::sqrt(5.0));
  EXPECT_NEAR(d.delta_alpha_H_rad, std::atan2(1.0, 2.0) - 0.3, 1e-12);

  // Heading near +pi, human near -pi: the bearing wraps to a small positive angle.
  d = cam.detect_human({0, 0, 3.0}, {true, 3.0 * std::cos(-3.0), 3.0 * std::sin(-3.0)});
  EXPECT_EQ(d.k_H, 1);
  EXPECT_NEAR(d.delta_alpha_H_rad, 2 * kPi - 6.0, 1e-12);
  // Very close, below the camera's vertical view of the head: still seen.
  d = cam.detect_human({0, 0, 0}, {true, 0.5, 0.0});
  EXPECT_EQ(d.k_H, 1);
}

TEST(HumanDetection, AbsentBehindOutsideTheFovAndOutOfRangeAreUnseen) {
  DepthCamera cam(empty_scene());
  expect_unseen(cam.detect_human({0, 0, 0}, {false, 3.0, 0.0}));
  expect_unseen(cam.detect_human({0, 0, 0}, {true, -3.0, 0.0}));
  const double a = 60.0 * kPi / 180.0;  // half-FOV 43.5 deg, half-width of the human 4.8 deg
  expect_unseen(cam.detect_human({0, 0, 0}, {true, 3 * std::cos(a), 3 * std::sin(a)}));
  expect_unseen(cam.detect_human({0, 0, 0}, {true, 3 * std::cos(a), -3 * std::sin(a)}));
  EXPECT_EQ(cam.detect_human({0, 0, 0}, {true, 5.6, 0.0}).k_H, 1);
  expect_unseen(cam.detect_human({0, 0, 0}, {true, 6.4, 0.0}));  // its front at 6.15 m
  // Half of it inside the FOV edge counts as seen.
  const double edge = 43.5 * kPi / 180.0;
  EXPECT_EQ(cam.detect_human({0, 0, 0}, {true, 3 * std::cos(edge), 3 * std::sin(edge)}).k_H, 1);
  // The wide camera sees at 55 degrees.
  CameraSpec wide;
  wide.hfov_deg = 120.0;
  DepthCamera wide_cam(empty_scene(), wide);
  const double b = 55.0 * kPi / 180.0;
  EXPECT_EQ(wide_cam.detect_human({0, 0, 0}, {true, 3 * std::cos(b), 3 * std::sin(b)}).k_H, 1);
  expect_unseen(cam.detect_human({0, 0, 0}, {true, 3 * std::cos(b), 3 * std::sin(b)}));
}

TEST(HumanDetection, OcclusionByWallsAndFurniture) {
  world2d::Scene s = empty_scene();
  s.walls.push_back(box("wall", 1.5, -2.0, 1.6, 2.0, 2.5));
  DepthCamera walled(s);
  expect_unseen(walled.detect_human({0, 0, 0}, {true, 3.0, 0.0}));
  // Seen again from the same side of the wall.
  EXPECT_EQ(walled.detect_human({0, 0, 0}, {true, 1.2, 0.3}).k_H, 1);

  // Half hidden behind a wall end: the uncovered half is seen.
  world2d::Scene half = empty_scene();
  half.walls.push_back(box("wall", 1.5, -2.0, 1.6, 0.0, 2.5));
  DepthCamera half_cam(half);
  EXPECT_EQ(half_cam.detect_human({0, 0, 0}, {true, 3.0, 0.1}).k_H, 1);
  expect_unseen(half_cam.detect_human({0, 0, 0}, {true, 3.0, -0.6}));

  // Behind a couch lower than the human: its upper body is seen over it.
  world2d::Scene couch = empty_scene();
  couch.furniture.push_back(box("couch", 2.0, -1.0, 2.8, 1.0, 0.85));
  DepthCamera couch_cam(couch);
  EXPECT_EQ(couch_cam.detect_human({0, 0, 0}, {true, 3.2, 0.0}).k_H, 1);
  // Behind a cupboard taller than the human: not seen.
  world2d::Scene cupboard = empty_scene();
  cupboard.furniture.push_back(box("cupboard", 2.0, -1.0, 2.5, 1.0, 1.9));
  DepthCamera cupboard_cam(cupboard);
  expect_unseen(cupboard_cam.detect_human({0, 0, 0}, {true, 3.2, 0.0}));
}

// True when a disc at (x, y) keeps clear of every block's bounding box.
bool clear_of_blocks(const world2d::Scene& s, double x, double y, double radius_m) {
  for (const auto* blocks : {&s.walls, &s.furniture})
    for (const world2d::Block& b : *blocks) {
      double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
      for (const world2d::Vec2& v : b.footprint) {
        x0 = std::min(x0, v.x), y0 = std::min(y0, v.y);
        x1 = std::max(x1, v.x), y1 = std::max(y1, v.y);
      }
      if (x > x0 - radius_m && x < x1 + radius_m && y > y0 - radius_m && y < y1 + radius_m)
        return false;
    }
  return true;
}

TEST(HumanDetection, AgreesWithTheRenderedFrame) {
  // Seen implies the human changes the frame; over random views where robot
  // and human stand in free space, a human that changes many pixels is seen.
  const world2d::Scene room = raycast_test::living_room();
  DepthCamera cam(room);
  common::Rng rng(3, "raycast-detection-poses");
  int seen = 0, changed_but_unseen = 0;
  for (int i = 0; i < 2000; ++i) {
    const Pose2 pose{rng.uniform(0.4, 6.6), rng.uniform(0.4, 4.6), rng.uniform(-kPi, kPi)};
    const HumanInView human{true, rng.uniform(0.4, 6.6), rng.uniform(0.4, 4.6)};
    if (std::hypot(pose.x - human.x, pose.y - human.y) < 0.5) continue;
    if (!clear_of_blocks(room, pose.x, pose.y, 0.18) || !clear_of_blocks(room, human.x, human.y, 0.25))
      continue;
    const std::vector<float> without = cam.render(pose, {});
    const std::vector<float> with = cam.render(pose, human);
    int changed = 0;
    for (size_t p = 0; p < with.size(); ++p) changed += with[p] != without[p];
    const raycast::HumanDetection d = cam.detect_human(pose, human);
    if (d.k_H == 1) {
      ++seen;
      EXPECT_GT(changed, 0) << i;
    } else if (changed >= 20) {
      ++changed_but_unseen;
      ADD_FAILURE() << "view " << i << ": the human changes " << changed
                    << " pixels but is not detected; robot " << pose.x << " " << pose.y << " "
                    << pose.yaw << ", human " << human.x << " " << human.y;
    }
  }
  EXPECT_GT(seen, 100);
  EXPECT_EQ(changed_but_unseen, 0);
}

TEST(DepthCamera, BadSpecsAndBuffersAreRejected) {
  auto error_of = [](const CameraSpec& spec) -> std::string {
    try {
      DepthCamera cam(empty_scene(), spec);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  CameraSpec s;
  s.hfov_deg = 180.0;
  EXPECT_NE(error_of(s).find("CameraSpec.hfov_deg"), std::string::npos);
  s = {};
  s.packet_size = 2;
  EXPECT_NE(error_of(s).find("CameraSpec.packet_size"), std::string::npos);
  s = {};
  s.mount_height_m = 3.0;  // above the 2.5 m ceiling
  EXPECT_NE(error_of(s).find("CameraSpec.mount_height_m"), std::string::npos);
  s = {};
  s.width = 0;
  EXPECT_NE(error_of(s).find("CameraSpec.width"), std::string::npos);
  DepthCamera cam(empty_scene());
  std::vector<float> small(100);
  EXPECT_THROW(cam.render({}, {}, small), std::invalid_argument);
  EXPECT_THROW(cam.render({std::nan(""), 0, 0}, {}), std::invalid_argument);
  EXPECT_THROW(cam.render({0, 0, 0}, {true, 1.0, std::nan("")}), std::invalid_argument);
  EXPECT_THROW(cam.detect_human({0, 0, std::nan("")}, {true, 1.0, 0.0}), std::invalid_argument);
  // An absent human's position is not looked at.
  EXPECT_NO_THROW(cam.render({0, 0, 0}, {false, std::nan(""), 0.0}));
  world2d::Scene bad = empty_scene();
  bad.source_path = "experiments/scenes/bad.toml";
  bad.furniture.push_back(box("desk", 0, 0, 1, 1, -1.0));
  try {
    DepthCamera c(bad);
    FAIL() << "a scene with a negative height was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("experiments/scenes/bad.toml: furniture[0] 'desk'"),
              std::string::npos);
  }
}

TEST(DepthCamera, OddSizesFillEveryPixel) {
  // Sizes that are not multiples of the tile still write every pixel.
  for (int k : {16, 8, 4}) {
    CameraSpec spec;
    spec.width = 37;
    spec.height = 23;
    spec.packet_size = k;
    DepthCamera cam(raycast_test::living_room(), spec);
    std::vector<float> f(37 * 23, -7.0f);
    cam.render({2.0, 2.0, 0.4}, {true, 4.0, 2.5}, f);
    for (float d : f) {
      ASSERT_GT(d, 0.0f);
      ASSERT_LE(d, 6.0f);
    }
  }
}

}  // namespace
