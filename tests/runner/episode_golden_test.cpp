// One fixed seeded episode through the whole stack (world2d, the walking
// human, the depth camera, detection, the scripted controller): the same seed
// twice gives the same trajectory and depth frames, and their hash is golden.
// PERNAV_PRINT_GOLDEN=1 prints the current value to update it on purpose.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "common/hash.h"
#include "sim.h"

namespace {

uint64_t episode_hash(const runner::EpisodeRecord& r) {
  uint64_t h = 0;
  for (const auto& s : r.steps) {
    const double pose[5] = {s.robot.x, s.robot.y, s.robot.yaw, s.human.x, s.human.y};
    h = common::xxh64(pose, sizeof pose, h);
    h = common::xxh64(&s.observation_hash, sizeof s.observation_hash, h);  // depth, detection, goal
  }
  return h;
}

runner::SimSpec spec() {
  runner::SimSpec s;
  s.scene = world2d::load_scene(std::string(PERNAV_SOURCE_DIR) + "/experiments/scenes/living_room.toml");
  s.seed = 2023;
  s.human_mode = 1;
  s.episodes = 1;
  return s;
}

}  // namespace

TEST(EpisodeGolden, SameSeedSameTrajectoryAndDepth) {
  const runner::EpisodeRecord a = runner::simulate_one(spec(), 0), b = runner::simulate_one(spec(), 0);
  ASSERT_GT(a.steps.size(), 10u);
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (size_t i = 0; i < a.steps.size(); ++i) {
    EXPECT_EQ(a.steps[i].observation_hash, b.steps[i].observation_hash) << "step " << i;
  }
  EXPECT_EQ(episode_hash(a), episode_hash(b));
  // Another episode index is another episode.
  EXPECT_NE(episode_hash(runner::simulate_one(spec(), 1)), episode_hash(a));
}

TEST(EpisodeGolden, FixedEpisodeHash) {
  const std::string hash = common::to_hex(episode_hash(runner::simulate_one(spec(), 0)));
  if (std::getenv("PERNAV_PRINT_GOLDEN")) std::printf("EpisodeGolden.FixedEpisodeHash: %s\n", hash.c_str());
  EXPECT_EQ(hash, "913ab76f7e9a293d");
}
