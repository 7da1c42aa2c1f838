// Every kind of malformed demonstration or index file is refused with
// "FILE:LINE: KEY: problem".
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "demos/demos.h"

namespace {

const char* kGood = R"(scene = "living_room"
scenario = "couch_static"
description = "Passes on the far side."

[robot]
path = [[1.2, 2.0], [2.2, 2.85], [3.2, 3.15]]
cruise_speed_mps = 0.4

[human]
position = [3.0, 1.3]
)";

// The message of the DemonstrationError the text raises, or "" if none.
std::string error_of(const std::string& text) {
  try {
    demos::parse_demonstration(text, "demo.toml");
  } catch (const demos::DemonstrationError& e) {
    return e.what();
  }
  return "";
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(DemosFormat, GoodFileLoads) {
  const demos::Demonstration d = demos::parse_demonstration(kGood, "demo.toml");
  EXPECT_EQ(d.scene, "living_room");
  EXPECT_EQ(d.scenario, "couch_static");
  EXPECT_EQ(d.path.points().size(), 3u);
  EXPECT_DOUBLE_EQ(d.cruise_speed_mps, 0.4);
  ASSERT_TRUE(d.static_human.has_value());
  EXPECT_DOUBLE_EQ(d.static_human->x, 3.0);
  EXPECT_FALSE(d.human.has_value());
  const auto p = d.start_pose();
  EXPECT_DOUBLE_EQ(p.x, 1.2);
  EXPECT_DOUBLE_EQ(p.y, 2.0);
  EXPECT_NEAR(d.goal().x, 3.2, 1e-12);
  EXPECT_NEAR(d.goal().y, 3.15, 1e-12);
}

struct Case {
  const char* what;
  std::string text;
  std::string expected;  // a prefix-free fragment: "demo.toml:LINE: KEY: problem"
};

TEST(DemosFormat, EachErrorNamesFileLineAndKey) {
  const std::string g = kGood;
  const Case cases[] = {
      {"syntax", replace(g, "cruise_speed_mps = 0.4", "cruise_speed_mps = = 0.4"), "demo.toml:7: (syntax):"},
      {"missing key", replace(g, "scene = \"living_room\"\n", ""), "demo.toml:1: scene: missing key"},
      {"unknown key", replace(g, "\n\n[robot]", "\ncolour = \"red\"\n[robot]"), "demo.toml:4: colour: unknown key"},
      {"unknown key in a table", replace(g, "[human]", "colour = \"red\"\n[human]"), "demo.toml:9: robot.colour: unknown key"},
      {"unknown robot key", replace(g, "cruise_speed_mps = 0.4", "cruise_speed_mps = 0.4\nspeed = 1"),
       "demo.toml:8: robot.speed: unknown key"},
      {"wrong type", replace(g, "scene = \"living_room\"", "scene = 3"), "demo.toml:1: scene: expected a string, got an integer"},
      {"multi-line description", replace(g, "\"Passes on the far side.\"", "\"\"\"two\nlines\"\"\""),
       "demo.toml:3: description: must be one line"},
      {"bad point", replace(g, "[2.2, 2.85]", "[2.2, 2.85, 1.0]"), "demo.toml:6: robot.path[1]: expected a point [x, y], got 3 values"},
      {"point not a number", replace(g, "[2.2, 2.85]", "[2.2, \"y\"]"), "demo.toml:6: robot.path[1]: expected a float, got a string"},
      {"too few points", replace(g, "[[1.2, 2.0], [2.2, 2.85], [3.2, 3.15]]", "[[1.2, 2.0]]"),
       "demo.toml:6: robot.path: a path needs at least 2 points, found 1"},
      {"repeated point", replace(g, "[2.2, 2.85], [3.2, 3.15]", "[2.2, 2.85], [2.2, 2.85]"),
       "demo.toml:6: robot.path: points 1 and 2 are closer than 1 mm"},
      {"kink", replace(g, "[[1.2, 2.0], [2.2, 2.85], [3.2, 3.15]]", "[[0.0, 0.0], [2.0, 0.0], [0.0, 0.02]]"),
       "demo.toml:6: robot.path: turns tighter than 0.05 m radius at ("},
      {"reversal", replace(g, "[[1.2, 2.0], [2.2, 2.85], [3.2, 3.15]]", "[[0.0, 0.0], [2.0, 0.0], [0.0, 0.0]]"),
       "demo.toml:6: robot.path: the path stops (zero tangent) between points"},
      {"too fast", replace(g, "cruise_speed_mps = 0.4", "cruise_speed_mps = 0.7"),
       "demo.toml:7: robot.cruise_speed_mps: must lie in (0, 0.5] m/s"},
      {"zero speed", replace(g, "cruise_speed_mps = 0.4", "cruise_speed_mps = 0"),
       "demo.toml:7: robot.cruise_speed_mps: must lie in (0, 0.5] m/s"},
      {"negative delay", replace(g, "cruise_speed_mps = 0.4", "cruise_speed_mps = 0.4\nstart_delay_s = -1"),
       "demo.toml:8: robot.start_delay_s: must lie in [0, 10] s"},
      {"missing robot", replace(replace(replace(g, "[robot]\n", ""), "path = [[1.2, 2.0], [2.2, 2.85], [3.2, 3.15]]\n", ""),
                                "cruise_speed_mps = 0.4\n", ""),
       "demo.toml:1: robot: missing key"},
      {"both humans", replace(g, "position = [3.0, 1.3]", "position = [3.0, 1.3]\ntrajectory = [[0, 1, 1], [1, 2, 2]]"),
       "demo.toml:9: human: give exactly one of `position` (static human) or `trajectory` (walking human)"},
      {"no human", replace(g, "position = [3.0, 1.3]", ""), "demo.toml:9: human: give exactly one"},
      {"time not increasing",
       replace(g, "position = [3.0, 1.3]", "trajectory = [\n  [0.0, 1.0, 1.0],\n  [2.0, 2.0, 1.0],\n  [2.0, 3.0, 1.0],\n]"),
       "demo.toml:13: human.trajectory[2]: time must increase"},
      {"negative time", replace(g, "position = [3.0, 1.3]", "trajectory = [[-1.0, 1.0, 1.0], [2.0, 2.0, 1.0]]"),
       "demo.toml:10: human.trajectory[0]: time must not be negative"},
      {"short timed point", replace(g, "position = [3.0, 1.3]", "trajectory = [[0.0, 1.0, 1.0], [2.0, 2.0]]"),
       "demo.toml:10: human.trajectory[1]: expected a timed point [t, x, y], got 2 values"},
      {"one timed point", replace(g, "position = [3.0, 1.3]", "trajectory = [[0.0, 1.0, 1.0]]"),
       "demo.toml:10: human.trajectory: a human trajectory needs at least 2 points, found 1"},
  };
  for (const Case& c : cases) {
    const std::string msg = error_of(c.text);
    EXPECT_NE(msg.find(c.expected), std::string::npos) << c.what << ": got \"" << msg << "\"";
  }
}

TEST(DemosFormat, MissingFileIsNamed) {
  try {
    demos::load_demonstration("/nonexistent/demo.toml");
    FAIL() << "no error";
  } catch (const demos::DemonstrationError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/demo.toml:0: (file): cannot open"), std::string::npos) << e.what();
  }
}

std::string index_error(const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() / "pernav_demos_index_test.toml").string();
  {
    std::ofstream out(path);
    out << text;
  }
  std::string msg;
  try {
    demos::load_index(path);
  } catch (const demos::DemonstrationError& e) {
    msg = e.what();
  }
  std::filesystem::remove(path);
  const size_t at = msg.find("pernav_demos_index_test.toml");
  return at == std::string::npos ? msg : msg.substr(at);
}

TEST(DemosFormat, IndexErrorsNameFileLineAndKey) {
  const std::string entry =
      "[[scenario]]\nname = \"a\"\nscene = \"office\"\ntitle = \"T\"\ndescription = \"D\"\nhuman = \"static\"\n"
      "showcased = false\nfiles = [\"a_1.toml\"]\n";
  EXPECT_EQ(index_error(entry), "");
  EXPECT_NE(index_error(entry + entry).find("pernav_demos_index_test.toml:10: scenario[1].name: duplicate scenario 'a'"),
            std::string::npos)
      << index_error(entry + entry);
  EXPECT_NE(index_error(replace(entry, "\"static\"", "\"walking\"")).find(
                ":6: scenario[0].human: must be \"static\" or \"dynamic\""),
            std::string::npos);
  EXPECT_NE(index_error(replace(entry, "[\"a_1.toml\"]", "[]")).find(":8: scenario[0].files: must list at least one"),
            std::string::npos);
  EXPECT_NE(index_error(replace(entry, "showcased = false", "showcased = 1")).find(
                ":7: scenario[0].showcased: expected a boolean, got an integer"),
            std::string::npos);
  EXPECT_NE(index_error(replace(entry, "title = \"T\"\n", "")).find(":1: scenario[0].title: missing key"), std::string::npos)
      << index_error(replace(entry, "title = \"T\"\n", ""));
}

TEST(DemosFormat, LoadAllRefusesAFileThatDisagreesWithTheIndex) {
  const auto dir = std::filesystem::temp_directory_path() / "pernav_demos_load_all_test";
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir / "index.toml") << "[[scenario]]\nname = \"couch_static\"\nscene = \"office\"\ntitle = \"T\"\n"
                                         "description = \"D\"\nhuman = \"static\"\nshowcased = true\nfiles = [\"a.toml\"]\n";
    std::ofstream(dir / "a.toml") << kGood;
  }
  try {
    demos::load_all((dir / "index.toml").string());
    ADD_FAILURE() << "no error";
  } catch (const demos::DemonstrationError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("a.toml: scene 'living_room' differs from its index entry 'couch_static'"), std::string::npos) << m;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
