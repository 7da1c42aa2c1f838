// The seeded scene generator (world2d/scene_generator.h, issue 37 item 2):
// a seeded batch loads, passes the checks, keeps doors clear, and the scripted
// controller reaches the goal in it; same seed same bytes; bad specs refused
// with FILE:LINE.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "common/rng.h"
#include "world2d/scene_generator.h"
#include "world2d/scripted.h"
#include "world2d/world2d.h"

namespace world2d {
namespace {

namespace fs = std::filesystem;

const std::string kSpec = std::string(PERNAV_SOURCE_DIR) + "/experiments/scene-specs/home.toml";

fs::path fresh_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("pernav-scenes-" + tag + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Every file of a folder by name, with its bytes.
std::map<std::string, std::string> files(const fs::path& dir) {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::directory_iterator(dir)) m[e.path().filename().string()] = read(e.path());
  return m;
}

// One batch shared by the tests below (generating it is most of their time).
struct Batch {
  fs::path dir = fresh_dir("batch");
  std::vector<GeneratedScene> scenes = generate_scenes(load_scene_spec(kSpec), 7, 8, dir.string());
  ~Batch() { fs::remove_all(dir); }
};
const Batch& batch() {
  static const Batch b;
  return b;
}

TEST(SceneGenerator, SeededBatchLoadsAndPassesTheChecks) {
  const Batch& b = batch();
  ASSERT_EQ(b.scenes.size(), 8u);
  EXPECT_EQ(list_scene_names(b.dir.string()).size(), 8u);  // no temporary file left behind
  int tries = 0;
  for (const GeneratedScene& g : b.scenes) {
    const Scene s = load_scene_by_name(b.dir.string(), g.name);
    EXPECT_GE(s.rooms.size(), 1u);
    EXPECT_LE(s.rooms.size(), 3u);
    EXPECT_EQ(s.doors.size(), s.rooms.size() - 1);
    EXPECT_GE(s.furniture.size(), 2u) << g.name;
    for (const Door& d : s.doors) EXPECT_GE(d.width_m, 0.8);
    const std::vector<std::string> problems = check_scene(s);
    EXPECT_TRUE(problems.empty()) << g.name << ": " << (problems.empty() ? "" : problems.front());
    tries += g.tries;
  }
  std::cout << "8 scenes, " << tries << " drawings\n";
}

// No furniture within 0.6 m of a door's opening on either side: the robot's
// grid is free along the line through the door.
TEST(SceneGenerator, NoFurnitureNearADoor) {
  const Batch& b = batch();
  for (const GeneratedScene& g : b.scenes) {
    const Scene s = load_scene_by_name(b.dir.string(), g.name);
    for (const Door& d : s.doors) {
      for (const Block& f : s.furniture) {
        for (const Vec2& v : f.footprint) {
          const double dx = std::abs(v.x - d.center.x), dy = std::abs(v.y - d.center.y);
          // Doors sit on vertical or horizontal walls: test the box round the opening either way.
          const bool near = (dx < 0.6 && dy < 0.5 * d.width_m + 0.2) || (dy < 0.6 && dx < 0.5 * d.width_m + 0.2);
          EXPECT_FALSE(near) << g.name << ": '" << f.name << "' at the door '" << d.name << "'";
        }
      }
    }
  }
}

TEST(SceneGenerator, ScriptedControllerReachesTheGoal) {
  const Batch& b = batch();
  const HumanMode modes[] = {HumanMode::absent, HumanMode::towards_robot, HumanMode::absent, HumanMode::random_walk};
  int episodes = 0, goals = 0;
  for (const GeneratedScene& g : b.scenes) {
    const Scene s = load_scene_by_name(b.dir.string(), g.name);
    Episode ep;
    for (uint64_t k = 0; k < 4; ++k) {
      EpisodeSpec spec;
      spec.human_mode = modes[k];
      ep.reset(s, common::Rng(37, "generated", k), spec);
      ScriptedController ctl;
      StepResult r;
      while (!r.done()) r = ep.step(ctl.act(ep));
      ++episodes;
      goals += r.termination == Termination::goal;
      if (spec.human_mode == HumanMode::absent) {
        EXPECT_EQ(r.termination, Termination::goal) << g.name << " episode " << k << ": " << to_string(r.termination)
                                                    << " " << r.collided_with.furniture_name;
      }
    }
  }
  std::cout << "scripted in generated scenes: " << goals << "/" << episodes << " goals\n";
  EXPECT_GE(goals, episodes * 9 / 10);
}

TEST(SceneGenerator, SameSeedSameBytesOtherSeedOtherBytes) {
  const SceneSpec spec = load_scene_spec(kSpec);
  const fs::path a = fresh_dir("a"), c = fresh_dir("c");
  generate_scenes(spec, 7, 8, a.string());
  generate_scenes(spec, 8, 8, c.string());
  const auto fa = files(a), fc = files(c), fb = files(batch().dir);
  EXPECT_EQ(fa, fb);  // seed 7 twice
  ASSERT_EQ(fc.size(), 8u);
  auto it = fa.begin(), jt = fc.begin();
  for (; it != fa.end(); ++it, ++jt) {
    EXPECT_NE(it->first, jt->first);
    // Other than the name, the scenes differ too.
    EXPECT_NE(it->second.substr(it->second.find("wall_height_m")), jt->second.substr(jt->second.find("wall_height_m")));
  }
  fs::remove_all(a);
  fs::remove_all(c);
}

class BadSpec : public ::testing::Test {
 protected:
  fs::path dir = fresh_dir("bad");
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }
  std::string path() const { return (dir / "spec.toml").string(); }
  // The message of the SceneSpecError that `text` raises, at load or at generation.
  std::string error(const std::string& text) const {
    std::ofstream(path()) << text;
    try {
      const SceneSpec s = load_scene_spec(path());
      generate_scenes(s, 1, 1, (dir / "out").string());
    } catch (const SceneSpecError& e) {
      return e.what();
    }
    return "(no error)";
  }
};

const std::string kBase = "name = \"t\"\nrooms = [1, 1]\nroom_width_m = [3.0, 3.0]\nroom_depth_m = [3.0, 3.0]\n";

TEST_F(BadSpec, ValidBaseGenerates) { EXPECT_EQ(error(kBase + "[[furniture]]\nkind = \"chair\"\n"), "(no error)"); }

TEST_F(BadSpec, BedThatCannotFit) {
  EXPECT_EQ(error(kBase + "\n[[furniture]]\nkind = \"plant\"\n\n[[furniture]]\nkind = \"bed\"\n"),
            path() + ":9: furniture[1].kind: a 'bed' (at least 1.4 x 1.95 m) cannot fit in a room of at most 3 x 3 m "
                     "with room left to pass it");
}

TEST_F(BadSpec, TooMuchFurniture) {
  EXPECT_EQ(error(kBase + "[[furniture]]\nkind = \"desk\"\ncount = 12\n"),
            path() + ":7: furniture[0].count: the furniture listed up to here covers at least 8.64 m2, more than 35 % "
                     "of the 9 m2 of at most 1 rooms");
}

TEST_F(BadSpec, PiecesThatDoNotFitTogether) {
  EXPECT_EQ(error(kBase + "max_tries = 5\n[[furniture]]\nkind = \"table\"\n\n[[furniture]]\nkind = \"armchair\"\n"),
            path() + ":9: furniture[1]: 'armchair' found no free place in 5 of 5 drawings of scene 0 (seed 1): too much "
                     "furniture for the rooms");
}

TEST_F(BadSpec, UnknownKind) {
  EXPECT_EQ(error(kBase + "[[furniture]]\nkind = \"piano\"\n"),
            path() + ":6: furniture[0].kind: unknown furniture 'piano' (the catalogue: couch, armchair, table, "
                     "coffee_table, chair, desk, bed, shelves, plant)");
}

TEST_F(BadSpec, NarrowDoor) {
  EXPECT_EQ(error(kBase + "door_width_m = 0.6\n"),
            path() + ":5: door_width_m: a door of 0.6 m is too narrow: the robot (0.36 m wide) needs at least 0.8 m");
}

TEST_F(BadSpec, UnknownKeyBadRangeAndSyntax) {
  EXPECT_EQ(error(kBase + "roms = 2\n"),
            path() + ":5: roms: unknown key (allowed: ceiling_height_m, door_width_m, furniture, max_tries, name, "
                     "room_depth_m, room_width_m, rooms, start_goal_pairs, wall_height_m, wall_thickness_m)");
  EXPECT_EQ(error("name = \"t\"\nrooms = [1, 4]\n"), path() + ":2: rooms: must be [lo, hi] with 1 <= lo <= hi <= 3");
  const std::string syntax = error("name = \"t\"\nrooms = [1,\n");
  EXPECT_EQ(syntax.rfind(path() + ":2: (syntax): ", 0), 0u) << syntax;
}

}  // namespace
}  // namespace world2d

namespace world2d {
namespace {

// check_scene itself: a shipped scene passes; a box in front of a door fails
// it (the door, the room behind it), and so does a room too full for pairs.
TEST(CheckScene, RefusesABlockedDoorAndAFullRoom) {
  const std::string dir = std::string(PERNAV_SOURCE_DIR) + "/experiments/scenes";
  Scene s = load_scene_by_name(dir, "corridor");
  EXPECT_EQ(check_scene(s), std::vector<std::string>{});
  Scene blocked = s;
  blocked.furniture.push_back(Block{"crate", {{2.0, 1.0}, {3.0, 1.0}, {3.0, 1.6}, {2.0, 1.6}}, 0.5});
  const std::vector<std::string> p = check_scene(blocked);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0], "door 'door_a' is blocked for the robot");
  EXPECT_EQ(p[1], "room 'room_a' is not reachable from room 'corridor' at the robot's radius");
  SceneCheckOptions many;
  many.start_goal_pairs = 10;
  many.min_pair_distance_m = 5.5;  // no two points of room_a (5 x 4 m) are that far apart and connected enough
  const std::vector<std::string> q = check_scene(s, many);
  ASSERT_FALSE(q.empty());
  EXPECT_EQ(q[0].rfind("room 'room_a': ", 0), 0u) << q[0];
}

}  // namespace
}  // namespace world2d
