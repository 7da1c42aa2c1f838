#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "common/hash.h"
#include "common/rng.h"
#include "test_util.h"
#include "world2d/world2d.h"

namespace world2d {
namespace {

constexpr double kPi = std::numbers::pi;

double dist(Vec2 a, Vec2 b) { return std::hypot(a.x - b.x, a.y - b.y); }
Vec2 xy(Pose2 p) { return {p.x, p.y}; }

EpisodeSpec fixed(Pose2 start, Vec2 goal, HumanMode mode = HumanMode::absent) {
  EpisodeSpec s;
  s.start = start;
  s.goal = goal;
  s.human_mode = mode;
  return s;
}

StepResult drive_until_done(Episode& ep, Action a, int max_steps = 1000) {
  StepResult r;
  for (int i = 0; i < max_steps && !r.done(); ++i) r = ep.step(a);
  return r;
}

TEST(Actions, FromNormalizedCoversTheRanges) {
  Action a = from_normalized(-1.0, -1.0);
  EXPECT_DOUBLE_EQ(a.v_mps, 0.0);
  EXPECT_DOUBLE_EQ(a.omega_rps, -kPi);
  a = from_normalized(1.0, 1.0);
  EXPECT_DOUBLE_EQ(a.v_mps, 0.5);
  EXPECT_DOUBLE_EQ(a.omega_rps, kPi);
  a = from_normalized(0.0, 0.5);
  EXPECT_DOUBLE_EQ(a.v_mps, 0.25);
  EXPECT_DOUBLE_EQ(a.omega_rps, 0.5 * kPi);
  a = from_normalized(7.0, -9.0);  // clipped
  EXPECT_DOUBLE_EQ(a.v_mps, 0.5);
  EXPECT_DOUBLE_EQ(a.omega_rps, -kPi);
  a = clip_action({-0.3, 12.0});
  EXPECT_DOUBLE_EQ(a.v_mps, 0.0);
  EXPECT_DOUBLE_EQ(a.omega_rps, kPi);
}

TEST(Episode, VelocityLimitsAndLag) {
  const Scene s = test::scene("office");
  Episode ep;
  ep.reset(s, common::Rng(1, "t"), fixed({2.5, 3.0, 0.0}, {5.0, 0.8}));
  // First-order lag: after one control step from rest, v = v_cmd (1 - e^{-dt/tau}).
  ep.step({0.5, 0.0});
  EXPECT_NEAR(ep.robot_speed().v_mps, 0.5 * (1.0 - std::exp(-kControlDt_s / kVelocityLag_s)), 1e-12);
  Episode e2;
  e2.reset(s, common::Rng(1, "t"), fixed({2.5, 3.0, 0.0}, {5.0, 0.8}));
  Pose2 prev = e2.robot_pose();
  for (int i = 0; i < 20; ++i) {
    e2.step({3.0, 20.0});  // far outside the limits
    EXPECT_LE(e2.robot_speed().v_mps, kMaxLinear_mps + 1e-12);
    EXPECT_LE(e2.robot_speed().omega_rps, kMaxAngular_rps + 1e-12);
    const Pose2 p = e2.robot_pose();
    EXPECT_LE(dist(xy(p), xy(prev)), kMaxLinear_mps * kControlDt_s + 1e-4);
    prev = p;
    if (e2.done()) break;
  }
  EXPECT_NEAR(e2.robot_speed().omega_rps, kPi, 1e-3);
  // No reversing: a negative command leaves the robot where it is.
  Episode e3;
  e3.reset(s, common::Rng(1, "t"), fixed({2.5, 3.0, 0.3}, {5.0, 0.8}));
  for (int i = 0; i < 10; ++i) e3.step({-0.5, 0.0});
  EXPECT_NEAR(e3.robot_pose().x, 2.5, 1e-6);
  EXPECT_NEAR(e3.robot_pose().y, 3.0, 1e-6);
  EXPECT_DOUBLE_EQ(e3.robot_speed().v_mps, 0.0);
}

TEST(Episode, CollisionWithWall) {
  const Scene s = test::scene("office");
  Episode ep;
  ep.reset(s, common::Rng(2, "t"), fixed({3.0, 0.6, -kPi / 2}, {5.0, 4.0}));
  const StepResult r = drive_until_done(ep, {0.5, 0.0});
  EXPECT_EQ(r.termination, Termination::collision);
  EXPECT_EQ(r.collided_with.kind, CollisionKind::wall);
  EXPECT_DOUBLE_EQ(r.reward, -5.0);
  // It stopped at the wall (inner face y = 0), within Box2D's 1 cm skin.
  EXPECT_NEAR(ep.robot_pose().y, kRobotRadius_m, 0.03);
  EXPECT_THROW(ep.step({0.1, 0.0}), std::logic_error);
}

TEST(Episode, CollisionWithFurnitureNamesIt) {
  const Scene s = test::scene("office");
  Episode ep;
  ep.reset(s, common::Rng(3, "t"), fixed({4.6, 2.8, 0.0}, {1.5, 1.0}));
  const StepResult r = drive_until_done(ep, {0.4, 0.0});
  EXPECT_EQ(r.termination, Termination::collision);
  EXPECT_EQ(r.collided_with.kind, CollisionKind::furniture);
  EXPECT_EQ(r.collided_with.furniture_name, "bookshelf");
  EXPECT_NEAR(ep.robot_pose().x, 5.5 - kRobotRadius_m, 0.03);
}

TEST(Episode, CollisionWithHuman) {
  const Scene s = test::scene("office");
  EpisodeSpec spec = fixed({2.0, 3.0, 0.0}, {5.0, 0.8}, HumanMode::static_human);
  spec.static_human = Vec2{3.5, 3.0};
  Episode ep;
  ep.reset(s, common::Rng(4, "t"), spec);
  const StepResult r = drive_until_done(ep, {0.5, 0.0});
  EXPECT_EQ(r.termination, Termination::collision);
  EXPECT_EQ(r.collided_with.kind, CollisionKind::human);
  EXPECT_NEAR(ep.robot_pose().x, 3.5 - kHumanRadius_m - kRobotRadius_m, 0.03);
}

TEST(Episode, InvalidGivenPlacementsAreRejected) {
  const Scene s = test::scene("office");
  Episode ep;
  EXPECT_THROW(ep.reset(s, common::Rng(1, "t"), fixed({0.8, 4.6, 0.0}, {3.0, 3.0})), std::runtime_error);  // in the desk
  EXPECT_THROW(ep.reset(s, common::Rng(1, "t"), fixed({3.0, 0.1, 0.0}, {3.0, 3.0})), std::runtime_error);  // in the wall
  EpisodeSpec spec = fixed({3.0, 3.0, 0.0}, {5.0, 1.0}, HumanMode::static_human);
  spec.static_human = Vec2{3.2, 3.1};
  EXPECT_THROW(ep.reset(s, common::Rng(1, "t"), spec), std::runtime_error);  // on the robot
  EXPECT_THROW(ep.step({0.1, 0.0}), std::logic_error);  // no valid reset yet
}

TEST(Episode, HumanAbsentMeansFreePassage) {
  const Scene s = test::scene("office");
  Episode ep;
  ep.reset(s, common::Rng(4, "t"), fixed({2.0, 3.0, 0.0}, {4.2, 3.0}));
  EXPECT_FALSE(ep.human_present());
  const StepResult r = drive_until_done(ep, {0.5, 0.0});
  EXPECT_EQ(r.termination, Termination::goal);
}

TEST(Episode, GoalRewardTrainingAndDemonstration) {
  const Scene s = test::scene("office");
  Episode ep;
  ep.reset(s, common::Rng(5, "t"), fixed({2.0, 3.0, 0.0}, {4.0, 3.0}));
  StepResult r;
  int steps = 0;
  while (!r.done()) {
    r = ep.step({0.5, 0.0});
    ++steps;
    if (!r.done()) {
      EXPECT_DOUBLE_EQ(r.reward, 0.0);
    }
  }
  EXPECT_EQ(r.termination, Termination::goal);
  EXPECT_DOUBLE_EQ(r.reward, 5.0);
  EXPECT_LE(std::hypot(ep.robot_pose().x - 4.0, ep.robot_pose().y - 3.0), 0.3);
  EXPECT_GT(std::hypot(ep.robot_pose().x - 4.0, ep.robot_pose().y - 3.0), 0.25);  // the first step within 0.3 m
  EXPECT_EQ(ep.step_index(), steps);
  EXPECT_DOUBLE_EQ(ep.time_s(), steps * 0.1);

  EpisodeSpec demo = fixed({2.0, 3.0, 0.0}, {4.0, 3.0});
  demo.reward = RewardParams::demonstration();
  ep.reset(s, common::Rng(5, "t"), demo);
  r = {};
  while (!r.done()) {
    r = ep.step({0.5, 0.0});
    if (!r.done()) {
      EXPECT_DOUBLE_EQ(r.reward, 0.1);
    }
  }
  EXPECT_DOUBLE_EQ(r.reward, 10.0 + 0.1);
}

TEST(Episode, TimeoutAtNep) {
  const Scene s = test::scene("office");
  Episode ep;
  ep.reset(s, common::Rng(6, "t"), fixed({2.0, 3.0, 0.0}, {4.0, 1.0}));
  for (int i = 1; i < kMaxEpisodeSteps; ++i) {
    const StepResult r = ep.step({0.0, 0.3});
    ASSERT_EQ(r.termination, Termination::none) << i;
    ASSERT_DOUBLE_EQ(r.reward, 0.0);
  }
  const StepResult r = ep.step({0.0, 0.3});
  EXPECT_EQ(r.termination, Termination::timeout);
  EXPECT_DOUBLE_EQ(r.reward, -2.5);
  EXPECT_EQ(ep.step_index(), 150);
}

TEST(Episode, RelativeGoalPolar) {
  const Polar p = relative_polar({1.0, 1.0, kPi / 2}, {2.0, 1.0});
  EXPECT_DOUBLE_EQ(p.distance_m, 1.0);
  EXPECT_NEAR(p.bearing_rad, -kPi / 2, 1e-15);
  const Polar q = relative_polar({0.0, 0.0, 3.0}, {-1.0, -0.1});  // wraps across pi
  EXPECT_NEAR(q.bearing_rad, wrap_angle(std::atan2(-0.1, -1.0) - 3.0), 1e-15);
  EXPECT_GT(q.bearing_rad, -kPi);
  EXPECT_LE(q.bearing_rad, kPi);
}

TEST(Episode, StartGoalSampling) {
  for (const auto& name : list_scene_names(test::scenes_dir())) {
    const Scene s = test::scene(name);
    Episode ep;
    for (uint64_t k = 0; k < 25; ++k) {
      ep.reset(s, common::Rng(11, "sampling", k), {});
      const Vec2 a = xy(ep.start()), g = ep.goal();
      const Room* ra = room_containing(s, a);
      const Room* rg = room_containing(s, g);
      ASSERT_NE(ra, nullptr);
      ASSERT_NE(rg, nullptr);
      EXPECT_EQ(ra->name, rg->name) << name << " " << k;
      EXPECT_GT(dist(a, g), 1.5);
      EXPECT_LT(dist(a, g), 6.0);
      // Free with margin (grid cells: up to half a diagonal of slack).
      EXPECT_GT(distance_to_obstacles(s, a), kRobotRadius_m + kSampleMargin_m - 0.036) << name;
      EXPECT_GT(distance_to_obstacles(s, g), kRobotRadius_m + kSampleMargin_m - 0.036) << name;
      EXPECT_FALSE(astar(ep.robot_grid(), ep.robot_grid().cell_of(a), ep.robot_grid().cell_of(g)).empty());
    }
  }
}

TEST(Episode, SamplingInANamedRoom) {
  const Scene s = test::scene("flat");
  EpisodeSpec spec;
  spec.room = "hall";
  Episode ep;
  for (uint64_t k = 0; k < 10; ++k) {
    ep.reset(s, common::Rng(12, "hall", k), spec);
    EXPECT_EQ(room_containing(s, xy(ep.start()))->name, "hall");
    EXPECT_EQ(room_containing(s, ep.goal())->name, "hall");
  }
  spec.room = "garage";
  EXPECT_THROW(ep.reset(s, common::Rng(1, "x"), spec), std::runtime_error);
}

TEST(Human, SpeedDistribution) {
  common::Rng rng(3, "speed");
  double sum = 0.0;
  for (int i = 0; i < 4000; ++i) {
    const double v = sample_human_speed(rng);
    ASSERT_GE(v, 0.2);
    ASSERT_LE(v, 1.2);
    sum += v;
  }
  EXPECT_NEAR(sum / 4000, 0.52, 0.03);  // N(0.5, 0.3) clipped; the clip lifts the mean a little
}

TEST(Human, Mode1WalksFromGoalTowardsStart) {
  const Scene s = test::scene("living_room");
  EpisodeSpec spec;
  spec.human_mode = HumanMode::towards_robot;
  spec.room = "living_room";
  Episode ep;
  for (uint64_t k = 0; k < 5; ++k) {
    ep.reset(s, common::Rng(21, "mode1", k), spec);
    ASSERT_TRUE(ep.human_present());
    const auto& path = ep.human_path();
    ASSERT_GE(path.size(), 2u);
    EXPECT_LT(dist(path.front(), ep.goal()), 0.5);
    EXPECT_LT(dist(path.back(), xy(ep.start())), 0.5);
    EXPECT_LT(dist(ep.human_position(), ep.goal()), 0.5);
    EXPECT_GE(ep.human_speed_mps(), 0.2);
    EXPECT_LE(ep.human_speed_mps(), 1.2);
    const double d0 = dist(ep.human_position(), xy(ep.start()));
    for (int i = 0; i < 12 && !ep.done(); ++i) ep.step({0.0, 0.0});
    EXPECT_LT(dist(ep.human_position(), xy(ep.start())), d0 - 0.1) << k;
    const Vec2 v = ep.human_velocity();
    const Vec2 to{path[1].x - path[0].x, path[1].y - path[0].y};
    EXPECT_GT(v.x * to.x + v.y * to.y, 0.0);
  }
}

TEST(Human, Mode1YieldsToAParkedRobot) {
  // The human walks to the robot's start while the robot stays there: it must
  // slow down and stop short (or pass by) rather than walk into the robot.
  int episodes = 0;
  double min_gap = 1e9;
  for (const char* name : {"kitchen", "corridor", "living_room"}) {
    const Scene s = test::scene(name);
    EpisodeSpec spec;
    spec.human_mode = HumanMode::towards_robot;
    Episode ep;
    for (uint64_t k = 0; k < 10; ++k) {
      ep.reset(s, common::Rng(5, "yield", k), spec);
      StepResult r;
      while (!r.done()) {
        r = ep.step({0.0, 0.0});
        min_gap = std::min(min_gap, dist(ep.human_position(), xy(ep.robot_pose())) - kHumanRadius_m - kRobotRadius_m);
      }
      EXPECT_EQ(r.termination, Termination::timeout) << name << " " << k;
      ++episodes;
    }
  }
  EXPECT_EQ(episodes, 30);
  EXPECT_GT(min_gap, 0.0);
}

TEST(Human, Mode2RandomWalkReachesItsGoalAndStaysClear) {
  const Scene s = test::scene("flat");
  EpisodeSpec spec;
  spec.human_mode = HumanMode::random_walk;
  spec.human_speed_mps = 0.8;
  spec.max_steps = 400;
  Episode ep;
  for (uint64_t k = 0; k < 4; ++k) {
    ep.reset(s, common::Rng(22, "mode2", k), spec);
    const auto path = ep.human_path();
    ASSERT_GE(path.size(), 2u);
    EXPECT_GE(dist(path.front(), xy(ep.start())), 1.0);
    EXPECT_GE(dist(path.front(), path.back()), 1.5);
    // Park the robot's wheels: it only turns, so the human walks undisturbed.
    double min_clear = 1e9;
    while (!ep.done()) {
      ep.step({0.0, 0.0});
      min_clear = std::min(min_clear, distance_to_obstacles(s, ep.human_position()));
    }
    EXPECT_LT(dist(ep.human_position(), path.back()), 0.3) << k;
    EXPECT_GT(min_clear, kHumanRadius_m - 0.03) << k;  // walls push back, no penetration
  }
}

TEST(Human, Mode3StaysPut) {
  const Scene s = test::scene("kitchen");
  EpisodeSpec spec;
  spec.human_mode = HumanMode::static_human;
  Episode ep;
  ep.reset(s, common::Rng(23, "mode3"), spec);
  const Vec2 h0 = ep.human_position();
  EXPECT_GE(dist(h0, xy(ep.start())), 1.0);
  EXPECT_GE(dist(h0, ep.goal()), 0.8);
  for (int i = 0; i < 30 && !ep.done(); ++i) ep.step({0.0, 1.0});
  EXPECT_EQ(ep.human_position().x, h0.x);
  EXPECT_EQ(ep.human_position().y, h0.y);
  EXPECT_EQ(ep.human_velocity().x, 0.0);
}

TEST(Human, Mode5FollowsTheGivenTrajectory) {
  const Scene s = test::scene("office");
  HumanTrajectory tr;
  tr.points = {{0.0, 4.5, 1.0}, {2.0, 4.5, 3.0}, {5.0, 2.5, 3.8}};
  EpisodeSpec spec = fixed({1.8, 1.2, 0.0}, {2.5, 2.8}, HumanMode::replay);
  spec.human_trajectory = tr;
  Episode ep;
  ep.reset(s, common::Rng(24, "mode5"), spec);
  for (int i = 0; i < 60 && !ep.done(); ++i) {
    ep.step({0.0, 0.0});
    const Vec2 want = tr.position_at(ep.time_s());
    ASSERT_NEAR(ep.human_position().x, want.x, 1e-6);
    ASSERT_NEAR(ep.human_position().y, want.y, 1e-6);
  }
  EXPECT_NEAR(ep.human_position().x, 2.5, 1e-9);  // held at the last point
  EXPECT_NEAR(ep.human_position().y, 3.8, 1e-9);
  EXPECT_NEAR(tr.position_at(1.0).y, 2.0, 1e-12);
  EXPECT_NEAR(tr.velocity_at(1.0).y, 1.0, 1e-12);
  spec.human_trajectory.reset();
  EXPECT_THROW(ep.reset(s, common::Rng(24, "mode5"), spec), std::runtime_error);
}

uint64_t trajectory_hash(const Scene& s, uint64_t seed, HumanMode mode) {
  Episode ep;
  EpisodeSpec spec;
  spec.human_mode = mode;
  ep.reset(s, common::Rng(seed, "determinism"), spec);
  common::Rng actions(seed, "actions");
  uint64_t h = 0;
  while (!ep.done()) {
    const Action a = from_normalized(actions.uniform(-0.2, 1.0), actions.uniform(-1.0, 1.0));
    ep.step(a);
    const Pose2 p = ep.robot_pose();
    const Vec2 q = ep.human_position();
    const double v[5] = {p.x, p.y, p.yaw, q.x, q.y};
    h = common::xxh64(v, sizeof v, h);
  }
  return h;
}

TEST(Episode, DeterministicForTheSameSeed) {
  const Scene s = test::scene("living_room");
  for (HumanMode m : {HumanMode::towards_robot, HumanMode::random_walk}) {
    const uint64_t a = trajectory_hash(s, 99, m);
    EXPECT_EQ(a, trajectory_hash(s, 99, m));
    EXPECT_NE(a, trajectory_hash(s, 100, m));
  }
  // History does not leak: one Episode object reused gives the same as a fresh one.
  Episode ep;
  EpisodeSpec spec;
  spec.human_mode = HumanMode::towards_robot;
  ep.reset(test::scene("kitchen"), common::Rng(5, "other"), spec);
  for (int i = 0; i < 20 && !ep.done(); ++i) ep.step({0.3, 0.2});
  ep.reset(s, common::Rng(99, "determinism"), spec);
  Episode fresh;
  fresh.reset(s, common::Rng(99, "determinism"), spec);
  for (int i = 0; i < 40 && !ep.done(); ++i) {
    ep.step({0.3, 0.5});
    fresh.step({0.3, 0.5});
    ASSERT_EQ(ep.robot_pose().x, fresh.robot_pose().x);
    ASSERT_EQ(ep.human_position().y, fresh.human_position().y);
  }
}

}  // namespace
}  // namespace world2d
