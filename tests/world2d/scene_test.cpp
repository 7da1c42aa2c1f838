#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <unistd.h>
#include <fstream>
#include <regex>

#include "test_util.h"
#include "world2d/world2d.h"

namespace world2d {
namespace {

TEST(Scenes, AllShippedScenesLoad) {
  const auto names = list_scene_names(test::scenes_dir());
  for (const char* want : {"living_room", "office", "kitchen", "bedroom", "corridor", "flat"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), want), names.end()) << want;
  }
  for (const auto& n : names) {
    const Scene s = test::scene(n);
    EXPECT_EQ(s.name, n);
    EXPECT_GT(s.walls.size(), 3u) << n;
    EXPECT_GT(s.furniture.size(), 3u) << n;
    EXPECT_FALSE(s.rooms.empty()) << n;
    EXPECT_GT(s.wall_height_m, 2.0);
    EXPECT_GE(s.ceiling_height_m, s.wall_height_m);
    for (const auto* list : {&s.walls, &s.furniture}) {
      for (const Block& b : *list) {
        ASSERT_GE(b.footprint.size(), 3u);
        ASSERT_LE(b.footprint.size(), 8u);
        EXPECT_GT(b.height_m, 0.0);
        for (size_t i = 0; i < b.footprint.size(); ++i) {  // convex, CCW
          const Vec2 a = b.footprint[i], c = b.footprint[(i + 1) % b.footprint.size()],
                     d = b.footprint[(i + 2) % b.footprint.size()];
          EXPECT_GT((c.x - a.x) * (d.y - c.y) - (c.y - a.y) * (d.x - c.x), 0.0) << n << " " << b.name;
        }
      }
    }
    for (const Room& r : s.rooms) {  // realistic sizes: 1.5 m to 10 m sides
      double lo_x = 1e9, hi_x = -1e9, lo_y = 1e9, hi_y = -1e9;
      for (const Vec2& v : r.area) {
        lo_x = std::min(lo_x, v.x), hi_x = std::max(hi_x, v.x);
        lo_y = std::min(lo_y, v.y), hi_y = std::max(hi_y, v.y);
      }
      EXPECT_GE(std::max(hi_x - lo_x, hi_y - lo_y), 4.0) << n << " " << r.name;
      EXPECT_LE(std::max(hi_x - lo_x, hi_y - lo_y), 10.0) << n << " " << r.name;
    }
  }
}

TEST(Scenes, LivingRoomHasThePaperFurnitureAndADoor) {
  const Scene s = test::scene("living_room");
  auto has = [&](const std::string& prefix) {
    for (const Block& b : s.furniture) {
      if (b.name.rfind(prefix, 0) == 0) return true;
    }
    return false;
  };
  EXPECT_TRUE(has("couch"));
  EXPECT_TRUE(has("armchair"));
  EXPECT_TRUE(has("dining_table"));
  EXPECT_TRUE(has("cupboard"));
  ASSERT_EQ(s.doors.size(), 1u);
  // The door is a real gap: its centre is clear of every wall.
  for (const Block& w : s.walls) EXPECT_FALSE(point_in_polygon(w.footprint, s.doors[0].center));
  // ...and passable for the robot: a path from the living room into the hall.
  const OccupancyGrid g = OccupancyGrid::build(s, kRobotRadius_m + 0.05);
  EXPECT_FALSE(plan_path(g, {5.0, 2.5}, {7.8, 2.5}).empty());
}

TEST(Scenes, WallsCloseTheOutline) {
  // No gap anywhere along the outline except at doors: points just outside
  // the inner face are inside some wall.
  for (const auto& n : list_scene_names(test::scenes_dir())) {
    const Scene s = test::scene(n);
    const Polygon& o = s.outline;
    for (size_t i = 0; i < o.size(); ++i) {
      const Vec2 a = o[i], b = o[(i + 1) % o.size()];
      const double len = std::hypot(b.x - a.x, b.y - a.y);
      const Vec2 out{(b.y - a.y) / len * 0.05, -(b.x - a.x) / len * 0.05};
      for (double t = 0.0; t <= len + 0.1; t += 0.05) {
        const double u = std::min(t, len) / len;
        const Vec2 p{a.x + u * (b.x - a.x) + out.x, a.y + u * (b.y - a.y) + out.y};
        bool covered = false;
        for (const Block& w : s.walls) covered = covered || point_in_polygon(w.footprint, p);
        EXPECT_TRUE(covered) << n << " edge " << i << " at " << p.x << "," << p.y;
      }
    }
  }
}

TEST(Scenes, WithoutFurnitureKeepsWalls) {
  const Scene s = test::scene("living_room");
  const Scene e = without_furniture(s);
  EXPECT_TRUE(e.furniture.empty());
  EXPECT_EQ(e.walls.size(), s.walls.size());
  EXPECT_EQ(e.rooms.size(), s.rooms.size());
  EXPECT_NE(scene_hash(e), scene_hash(s));
}

// ---- Bad files -------------------------------------------------------------

class BadScene : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("pernav_world2d_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // A valid scene with `extra` appended; `header` replaces the top block.
  static std::string base(const std::string& extra, const std::string& header = "") {
    std::string h = header.empty() ? "name = \"bad\"\nwall_height_m = 2.5\nceiling_height_m = 2.5\n"
                                     "outline = [[0, 0], [6, 0], [6, 5], [0, 5]]\n"
                                   : header;
    return h + "\n[[room]]\nname = \"r\"\npolygon = [[0, 0], [5, 0], [5, 5], [0, 5]]\n\n" + extra;
  }

  // Writes the text, expects a SceneError "FILE:LINE: KEY: ..." where LINE is
  // the line holding `marker` and KEY the given key.
  void expect_error(const std::string& text, const std::string& marker, const std::string& key,
                    const std::string& problem_part) {
    const std::string path = (dir_ / "scene.toml").string();
    {
      std::ofstream f(path);
      f << text;
    }
    int line = 0, n = 0;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) {
      ++n;
      if (line == 0 && l.find(marker) != std::string::npos) line = n;
    }
    ASSERT_GT(line, 0) << "marker not in text: " << marker;
    try {
      load_scene(path);
      FAIL() << "no SceneError for " << key;
    } catch (const SceneError& e) {
      const std::string msg = e.what();
      const std::string want = path + ":" + std::to_string(line) + ": " + key + ": ";
      EXPECT_EQ(msg.rfind(want, 0), 0u) << "got: " << msg << "\nwant prefix: " << want;
      EXPECT_NE(msg.find(problem_part), std::string::npos) << msg;
    }
  }

  std::filesystem::path dir_;
};

TEST_F(BadScene, ValidBaseLoads) {
  const std::string path = (dir_ / "ok.toml").string();
  std::ofstream(path) << base("[[furniture]]\nname = \"t\"\nheight_m = 1\nbox = { center = [2, 2], size = [1, 1] }\n");
  const Scene s = load_scene(path);
  EXPECT_EQ(s.furniture.size(), 1u);
  EXPECT_EQ(s.walls.size(), 4u);
}

TEST_F(BadScene, UnclosedPolygon) {
  expect_error(base("[[furniture]]\nname = \"t\"\nheight_m = 1\npolygon = [[1, 1], [2, 1]] # X\n"), "# X",
               "furniture[0].polygon", "not closed");
}

TEST_F(BadScene, DegeneratePolygon) {
  expect_error(base("[[furniture]]\nname = \"t\"\nheight_m = 1\npolygon = [[1, 1], [2, 1], [3, 1]] # X\n"),
               "# X", "furniture[0].polygon", "degenerate");
}

TEST_F(BadScene, NonConvexFurniture) {
  expect_error(base("[[furniture]]\nname = \"couch\"\nheight_m = 1\n"
                    "polygon = [[1, 1], [3, 1], [3, 1.8], [1.8, 1.8], [1.8, 3], [1, 3]] # X\n"),
               "# X", "furniture[0].polygon", "not convex");
}

TEST_F(BadScene, TooManyVertices) {
  expect_error(base("[[furniture]]\nname = \"t\"\nheight_m = 1\npolygon = [[2,1],[2.7,1.3],[3,2],[2.7,2.7],"
                    "[2,3],[1.3,2.7],[1,2],[1.3,1.3],[1.6,1.1]] # X\n"),
               "# X", "furniture[0].polygon", "3 to 8");
}

TEST_F(BadScene, FurnitureOutsideTheWalls) {
  expect_error(base("[[furniture]]\nname = \"t\"\nheight_m = 1\nbox = { center = [5.8, 2], size = [1, 1] } # X\n"),
               "# X", "furniture[0].box", "outside the walls");
}

TEST_F(BadScene, FurnitureOutsideEveryRoom) {
  expect_error(base("[[furniture]]\nname = \"t\"\nheight_m = 1\nbox = { center = [5.5, 2], size = [0.4, 0.4] } # X\n"),
               "# X", "furniture[0].box", "outside every room");
}

TEST_F(BadScene, UnknownKeyAtTop) {
  expect_error(base("", "name = \"bad\"\nwall_height_m = 2.5\nceiling_height_m = 2.5\ncolour = \"red\" # X\n"
                        "outline = [[0, 0], [6, 0], [6, 5], [0, 5]]\n"),
               "# X", "colour", "unknown key");
}

TEST_F(BadScene, UnknownKeyInFurniture) {
  expect_error(base("[[furniture]]\nname = \"t\"\nheight_m = 1\nweight_kg = 3 # X\nbox = { center = [2, 2], size = [1, 1] }\n"),
               "# X", "furniture[0].weight_kg", "unknown key");
}

TEST_F(BadScene, WrongType) {
  expect_error(base("[[furniture]]\nname = \"t\"\nheight_m = \"tall\" # X\nbox = { center = [2, 2], size = [1, 1] }\n"),
               "# X", "furniture[0].height_m", "expected a float, got a string");
}

TEST_F(BadScene, MissingKeyInFurniture) {
  expect_error(base("[[furniture]] # X\nname = \"t\"\nbox = { center = [2, 2], size = [1, 1] }\n"), "# X",
               "furniture[0].height_m", "missing key");
}

TEST_F(BadScene, MissingTopLevelKey) {
  // A missing top-level key is reported at the first line of the file.
  expect_error(base("", "name = \"bad\" # X\nceiling_height_m = 2.5\noutline = [[0, 0], [6, 0], [6, 5], [0, 5]]\n"),
               "# X", "wall_height_m", "missing key");
}

TEST_F(BadScene, DoorOnNoWall) {
  expect_error(base("[[door]] # X\nname = \"d\"\ncenter = [2, 2]\nwidth_m = 0.9\n"), "# X", "door[0].center",
               "lies on no wall");
}

TEST_F(BadScene, SyntaxError) {
  expect_error(base("[[furniture]]\nname = \"t\nheight_m = 1\n"), "name = \"t", "(syntax)", "");
}

TEST_F(BadScene, FileNameAndSceneNameMustAgree) {
  std::ofstream((dir_ / "other.toml").string()) << base("");
  EXPECT_THROW(load_scene_by_name(dir_.string(), "other"), SceneError);
  EXPECT_THROW(load_scene_by_name(dir_.string(), "missing"), SceneError);
}

}  // namespace
}  // namespace world2d
