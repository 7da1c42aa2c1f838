#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "metrics/social.h"

using namespace metrics;

namespace {

// 11 samples at dt = 0.1 s along x from 0 to 1 m, yaw 0, goal (1, 0).
EpisodeRecord straight() {
  EpisodeRecord e;
  for (int k = 0; k <= 10; ++k) e.robot.push_back({0.1 * k, 0.1 * k, 0.0, 0.0});
  e.outcome = Outcome::success;
  e.goal_x_m = 1.0;
  return e;
}

}  // namespace

TEST(Social, StraightPath) {
  const EpisodeMetrics m = episode_metrics(straight());
  EXPECT_NEAR(m.path_length_m, 1.0, 1e-12);
  ASSERT_TRUE(m.time_to_goal_s);
  EXPECT_NEAR(*m.time_to_goal_s, 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.path_irregularity_rad_per_m, 0.0);
  ASSERT_TRUE(m.mean_jerk_m_per_s3);
  EXPECT_NEAR(*m.mean_jerk_m_per_s3, 0.0, 1e-6);
  EXPECT_FALSE(m.min_clearance_m);
  EXPECT_EQ(m.steps_with_human, 0u);
}

TEST(Social, JerkOfACubic) {
  // x = t^3: the third derivative is 6 everywhere, and third divided
  // differences of a cubic are exact, also at uneven spacing.
  EpisodeRecord e;
  for (double t : {0.0, 0.1, 0.25, 0.3, 0.5, 0.55, 0.8}) e.robot.push_back({t, t * t * t, 0.0, 0.0});
  EXPECT_NEAR(*episode_metrics(e).mean_jerk_m_per_s3, 6.0, 1e-9);
  e.robot.resize(3);
  EXPECT_FALSE(episode_metrics(e).mean_jerk_m_per_s3);
}

TEST(Social, Irregularity) {
  EpisodeRecord e = straight();
  // Wobbling 0.5 rad left and back twice: 2 rad of turning over 1 m.
  const double yaw[] = {0, 0.5, 0, 0.5, 0, 0, 0, 0, 0, 0, 0};
  for (int k = 0; k <= 10; ++k) e.robot[k].yaw_rad = yaw[k];
  EXPECT_NEAR(episode_metrics(e).path_irregularity_rad_per_m, 2.0, 1e-12);
  // Starting towards +y with the goal at +x: the first quarter turn is needed.
  EpisodeRecord f = straight();
  f.robot[0].yaw_rad = std::numbers::pi / 2;
  EXPECT_NEAR(episode_metrics(f).path_irregularity_rad_per_m, 0.0, 1e-12);
  // Turning across the +-pi seam counts the short way round.
  EpisodeRecord g = straight();
  g.goal_x_m = -1.0;
  for (auto& s : g.robot) s.x_m = -s.x_m;
  g.robot[0].yaw_rad = 3.1;
  for (int k = 1; k <= 10; ++k) g.robot[k].yaw_rad = (k % 2) ? -3.1 : 3.1;
  const double turn = 2 * std::numbers::pi - 6.2;  // per step
  EXPECT_NEAR(episode_metrics(g).path_irregularity_rad_per_m,
              10 * turn - std::abs(std::remainder(std::numbers::pi - 3.1, 2 * std::numbers::pi)),
              1e-9);
}

TEST(Social, HumanDistancesAndZones) {
  EpisodeRecord e = straight();
  // Static human at (2, 0), present at every step: centre distances 2 .. 1 m.
  e.human.assign(11, HumanSample{true, 2.0, 0.0});
  EpisodeMetrics m = episode_metrics(e);
  EXPECT_EQ(m.steps_with_human, 11u);
  EXPECT_NEAR(*m.min_centre_distance_m, 1.0, 1e-12);
  EXPECT_NEAR(*m.min_clearance_m, 1.0 - 0.18 - 0.25, 1e-12);
  EXPECT_DOUBLE_EQ(m.intimate_share, 0.0);
  // clearance < 1.2 m  <=>  centre < 1.63 m  <=>  x > 0.37: x = 0.4 .. 1.0.
  EXPECT_NEAR(m.personal_share, 7.0 / 11.0, 1e-12);
  // Absent at the last 6 steps: only x = 0 .. 0.4 count.
  for (int k = 5; k <= 10; ++k) e.human[k].present = false;
  m = episode_metrics(e);
  EXPECT_EQ(m.steps_with_human, 5u);
  EXPECT_NEAR(m.personal_share, 1.0 / 5.0, 1e-12);
  EXPECT_NEAR(*m.min_centre_distance_m, 1.6, 1e-12);
  // Close pass: human at (0.5, 0.5): clearance 0.07 m at x = 0.5.
  e.human.assign(11, HumanSample{true, 0.5, 0.5});
  m = episode_metrics(e);
  EXPECT_NEAR(*m.min_clearance_m, 0.5 - 0.43, 1e-12);
  // clearance < 0.45 <=> centre < 0.88 <=> |x - 0.5| < 0.7201: all 11.
  EXPECT_DOUBLE_EQ(m.intimate_share, 1.0);
}

TEST(Social, WilsonIntervals) {
  const Rate half = wilson_rate(5, 10);
  EXPECT_DOUBLE_EQ(half.rate, 0.5);
  EXPECT_NEAR(half.lo95, 0.2365931, 1e-6);
  EXPECT_NEAR(half.hi95, 0.7634069, 1e-6);
  const Rate none = wilson_rate(0, 10);
  EXPECT_DOUBLE_EQ(none.lo95, 0.0);
  EXPECT_NEAR(none.hi95, 0.2775328, 1e-6);
  const Rate all = wilson_rate(50, 50);
  EXPECT_DOUBLE_EQ(all.hi95, 1.0);
  EXPECT_NEAR(all.lo95, 0.9286524, 1e-6);
  EXPECT_THROW(wilson_rate(0, 0), std::invalid_argument);
  EXPECT_THROW(wilson_rate(3, 2), std::invalid_argument);
}

TEST(Social, Summary) {
  std::vector<EpisodeRecord> eps(4, straight());
  eps[1].outcome = Outcome::collision;
  eps[1].collided_with = CollisionWith::human;
  eps[2].outcome = Outcome::collision;
  eps[2].collided_with = CollisionWith::furniture;
  eps[3].outcome = Outcome::timeout;
  eps[3].human.assign(11, HumanSample{true, 2.0, 0.0});
  const EpisodeSummary s = summarize(eps);
  EXPECT_EQ(s.episodes, 4u);
  EXPECT_EQ(s.success.count, 1u);
  EXPECT_EQ(s.collision.count, 2u);
  EXPECT_EQ(s.collision_human.count, 1u);
  EXPECT_EQ(s.collision_furniture.count, 1u);
  EXPECT_EQ(s.collision_wall.count, 0u);
  EXPECT_EQ(s.timeout.count, 1u);
  EXPECT_EQ(s.time_to_goal_s.n, 1u);
  EXPECT_EQ(s.min_clearance_m.n, 1u);
  EXPECT_EQ(s.path_length_m.n, 4u);
  EXPECT_NEAR(s.path_length_m.mean, 1.0, 1e-12);
  EXPECT_NEAR(s.path_length_m.stddev, 0.0, 1e-12);
  EXPECT_THROW(summarize({}), std::invalid_argument);
}

TEST(Social, BadInputNamesEpisodeAndSample) {
  std::vector<EpisodeRecord> eps(3, straight());
  eps[2].robot[4].t_s = eps[2].robot[3].t_s;
  try {
    summarize(eps);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("episode 2: robot sample 4"), std::string::npos) << e.what();
  }
  EpisodeRecord e = straight();
  e.human.resize(3);
  EXPECT_THROW(episode_metrics(e), std::invalid_argument);
  e = straight();
  e.robot[2].x_m = NAN;
  EXPECT_THROW(episode_metrics(e), std::invalid_argument);
  e = straight();
  e.outcome = Outcome::collision;  // without what was hit
  EXPECT_THROW(episode_metrics(e), std::invalid_argument);
  EXPECT_THROW(episode_metrics(EpisodeRecord{}), std::invalid_argument);
}
