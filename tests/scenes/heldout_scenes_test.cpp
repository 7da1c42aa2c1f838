// The held-out scenes (experiments/heldout-scenes, issue 37 item 3): rooms no
// controller trains in. Each loads, passes the checks the scene generator
// applies to its own scenes (check_scene: doors open, every room reachable at
// the robot's radius, start/goal pairs 2-6 m apart with robot and human A*
// paths), and the scripted controller reaches its goals there; no held-out
// scene has the name of a training scene in experiments/scenes.
#include <gtest/gtest.h>

#include <iostream>
#include <set>
#include <string>

#include "common/rng.h"
#include "world2d/scene_generator.h"
#include "world2d/scripted.h"
#include "world2d/world2d.h"

namespace world2d {
namespace {

const std::string kHeldout = std::string(PERNAV_SOURCE_DIR) + "/experiments/heldout-scenes";
const std::string kTraining = std::string(PERNAV_SOURCE_DIR) + "/experiments/scenes";

TEST(HeldoutScenes, TheFolderHoldsTheTwoScenes) {
  EXPECT_EQ(list_scene_names(kHeldout), (std::vector<std::string>{"hallway", "open_plan"}));
}

class HeldoutScene : public ::testing::TestWithParam<std::string> {};

TEST_P(HeldoutScene, LoadsAndPassesTheGeneratorsChecks) {
  const Scene s = load_scene_by_name(kHeldout, GetParam());  // the file stem is its name
  EXPECT_GE(s.furniture.size(), 10u);
  for (const Door& d : s.doors) {
    EXPECT_GE(d.width_m, 0.8) << d.name;  // the robot is 0.36 m across
    EXPECT_LE(d.width_m, 0.9) << d.name;
  }
  const std::vector<std::string> problems = check_scene(s);  // the generator's options: 10 pairs per room
  for (const std::string& p : problems) ADD_FAILURE() << GetParam() << ": " << p;
  std::cout << GetParam() << ": " << s.rooms.size() << " rooms, " << s.doors.size() << " doors, "
            << s.furniture.size() << " pieces of furniture, " << problems.size() << " problems\n";
}

// Seeded batches: 16 episodes without a human, 16 with one (towards the
// robot, random walk, static in turn); at least 7/8 of the first and 5/8 of
// the second reach the goal.
TEST_P(HeldoutScene, ScriptedControllerReachesTheGoal) {
  const Scene s = load_scene_by_name(kHeldout, GetParam());
  const HumanMode with[] = {HumanMode::towards_robot, HumanMode::random_walk, HumanMode::static_human};
  int goals_alone = 0, goals_with = 0, collisions = 0;
  const int n = 16;
  for (int human = 0; human < 2; ++human) {
    for (uint64_t k = 0; k < n; ++k) {
      EpisodeSpec spec;
      spec.human_mode = human ? with[k % 3] : HumanMode::absent;
      Episode ep;
      ep.reset(s, common::Rng(37, "heldout/" + GetParam(), 100 * human + k), spec);
      ScriptedController ctl;
      StepResult r;
      while (!r.done()) r = ep.step(ctl.act(ep));
      const bool goal = r.termination == Termination::goal;
      (human ? goals_with : goals_alone) += goal;
      collisions += r.termination == Termination::collision;
      if (!goal) {
        std::cout << GetParam() << " episode " << k << " human " << to_string(spec.human_mode) << ": "
                  << to_string(r.termination) << " " << to_string(r.collided_with.kind) << " "
                  << r.collided_with.furniture_name << ", start (" << ep.start().x << ", " << ep.start().y
                  << "), goal (" << ep.goal().x << ", " << ep.goal().y << "), robot at (" << ep.robot_pose().x << ", "
                  << ep.robot_pose().y << ")\n";
      }
    }
  }
  std::cout << GetParam() << ": scripted " << goals_alone << "/" << n << " goals without a human, " << goals_with
            << "/" << n << " with one, " << collisions << " collisions\n";
  EXPECT_GE(goals_alone, n * 7 / 8);
  EXPECT_GE(goals_with, n * 5 / 8);
}

INSTANTIATE_TEST_SUITE_P(Scenes, HeldoutScene, ::testing::Values("open_plan", "hallway"));

// A held-out scene named like a training scene could shadow it (or be
// mistaken for it): neither the file stems nor the declared names may meet.
TEST(HeldoutScenes, NoNameOfATrainingScene) {
  std::set<std::string> training;
  for (const std::string& n : list_scene_names(kTraining)) {
    training.insert(n);
    training.insert(load_scene(kTraining + "/" + n + ".toml").name);
  }
  ASSERT_GE(training.size(), 6u);
  for (const std::string& n : list_scene_names(kHeldout)) {
    EXPECT_FALSE(training.count(n)) << n << ".toml: a training scene has this name";
    const std::string declared = load_scene(kHeldout + "/" + n + ".toml").name;
    EXPECT_FALSE(training.count(declared)) << n << ".toml declares '" << declared << "', a training scene's name";
  }
}

}  // namespace
}  // namespace world2d
