#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>

#include "common/hash.h"
#include "common/rng.h"
#include "test_util.h"
#include "world2d/scripted.h"

namespace world2d {
namespace {

TEST(Scripted, ReachesTheGoalInMostEpisodes) {
  int episodes = 0, goals = 0, collisions = 0;
  const HumanMode modes[] = {HumanMode::absent, HumanMode::static_human, HumanMode::towards_robot,
                             HumanMode::random_walk};
  for (const auto& name : list_scene_names(test::scenes_dir())) {
    const Scene s = test::scene(name);
    Episode ep;
    for (uint64_t k = 0; k < 8; ++k) {
      EpisodeSpec spec;
      spec.human_mode = modes[k % 4];
      ep.reset(s, common::Rng(31, "scripted", k), spec);
      ScriptedController ctl;
      StepResult r;
      while (!r.done()) r = ep.step(ctl.act(ep));
      ++episodes;
      goals += r.termination == Termination::goal;
      collisions += r.termination == Termination::collision;
      if (r.termination != Termination::goal) {
        std::cout << name << " episode " << k << " mode " << to_string(spec.human_mode) << ": "
                  << to_string(r.termination) << " " << to_string(r.collided_with.kind) << " "
                  << r.collided_with.furniture_name << "\n";
      }
    }
  }
  std::cout << "scripted: " << goals << "/" << episodes << " goals, " << collisions << " collisions\n";
  EXPECT_GE(goals, episodes * 8 / 10);
  EXPECT_LE(collisions, episodes / 10);
}

TEST(Scripted, NoHumanNoFurnitureAlwaysSucceedsWithoutCollision) {
  const Scene s = without_furniture(test::scene("flat"));
  Episode ep;
  for (uint64_t k = 0; k < 10; ++k) {
    ep.reset(s, common::Rng(32, "empty", k), {});
    ScriptedController ctl;
    StepResult r;
    while (!r.done()) r = ep.step(ctl.act(ep));
    EXPECT_EQ(r.termination, Termination::goal) << k;
  }
}

// A fixed seeded episode with the scripted controller; the hash covers the
// robot's and the human's poses at every step. Update on purpose with
// PERNAV_PRINT_GOLDEN=1 (see world2d/README.md).
TEST(Scripted, GoldenEpisodeHash) {
  const Scene s = test::scene("living_room");
  EpisodeSpec spec;
  spec.human_mode = HumanMode::towards_robot;
  spec.room = "living_room";
  Episode ep;
  ep.reset(s, common::Rng(20231001, "golden"), spec);
  ScriptedController ctl;
  uint64_t h = 0;
  StepResult r;
  while (!r.done()) {
    const Action a = ctl.act(ep);
    r = ep.step(a);
    const Pose2 p = ep.robot_pose();
    const Vec2 q = ep.human_position();
    const double v[7] = {a.v_mps, a.omega_rps, p.x, p.y, p.yaw, q.x, q.y};
    h = common::xxh64(v, sizeof v, h);
  }
  const char* print = std::getenv("PERNAV_PRINT_GOLDEN");
  if (print != nullptr && std::string(print) == "1") {
    std::cout << "world2d golden episode hash: " << common::to_hex(h) << " (" << ep.step_index()
              << " steps, " << to_string(r.termination) << ")\n";
  }
  EXPECT_EQ(common::to_hex(h), "f11b7dbb418a194e");
}

}  // namespace
}  // namespace world2d
