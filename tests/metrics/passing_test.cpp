// The passing side and closest approach on hand-made paths, every expected
// value worked out by hand (angles from atan2 of the start and end vectors).
#include <gtest/gtest.h>

#include <cmath>

#include "metrics/passing.h"

namespace {

using metrics::EpisodeRecord;
using metrics::PassingSide;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDt_s = 0.1;

// A robot on the straight line from a to b in n + 1 samples, 0.1 s apart.
EpisodeRecord straight(double ax, double ay, double bx, double by, int n) {
  EpisodeRecord e;
  for (int i = 0; i <= n; ++i) {
    const double u = double(i) / n;
    e.robot.push_back({i * kDt_s, ax + u * (bx - ax), ay + u * (by - ay), 0.0});
  }
  return e;
}

void standing_human(EpisodeRecord& e, double x, double y) {
  e.human.assign(e.robot.size(), metrics::HumanSample{true, x, y});
}

TEST(Passing, PersonOnTheLeftWhenTheRobotPassesBelowThem) {
  // Heading +x along y = -1 past a person at the origin: (r - h) turns from
  // atan2(-1, -2) to atan2(-1, 2), counter-clockwise by 2 atan 2.
  EpisodeRecord e = straight(-2, -1, 2, -1, 40);
  standing_human(e, 0, 0);
  const metrics::Passing p = metrics::passing_of_person(e);
  EXPECT_NEAR(p.winding_rad, 2 * std::atan(2.0), 1e-12);
  EXPECT_EQ(p.side, PassingSide::left);
  EXPECT_NEAR(p.closest_m, 1.0, 1e-12);
  EXPECT_NEAR(p.closest_t_s, 2.0, 1e-12);
}

TEST(Passing, PersonOnTheRightWhenTheRobotPassesAboveThem) {
  EpisodeRecord e = straight(-2, 1, 2, 1, 40);
  standing_human(e, 0, 0);
  const metrics::Passing p = metrics::passing_of_person(e);
  EXPECT_NEAR(p.winding_rad, -2 * std::atan(2.0), 1e-12);
  EXPECT_EQ(p.side, PassingSide::right);
  EXPECT_STREQ(metrics::to_string(p.side), "right");
}

TEST(Passing, ALoopRoundThePersonSweepsAFullTurn) {
  // Once round the person counter-clockwise at 1 m, in 72 steps of 5 degrees.
  EpisodeRecord e;
  for (int i = 0; i <= 72; ++i) {
    const double a = i * 2 * kPi / 72;
    e.robot.push_back({i * kDt_s, std::cos(a), std::sin(a), 0.0});
  }
  standing_human(e, 0, 0);
  const metrics::Passing p = metrics::passing_of_person(e);
  EXPECT_NEAR(p.winding_rad, 2 * kPi, 1e-9);
  EXPECT_EQ(p.side, PassingSide::left);
  EXPECT_NEAR(p.closest_m, 1.0, 1e-12);
}

TEST(Passing, ARobotThatStopsShortHasNotPassed) {
  // From (-3, 0.2) to (-1, 0.2): atan2(0.2, -1) - atan2(0.2, -3) = -7.5 degrees.
  EpisodeRecord e = straight(-3, 0.2, -1, 0.2, 20);
  standing_human(e, 0, 0);
  const metrics::Passing p = metrics::passing_of_person(e);
  EXPECT_NEAR(p.winding_rad, std::atan2(0.2, -1.0) - std::atan2(0.2, -3.0), 1e-12);
  EXPECT_EQ(p.side, PassingSide::not_passed);
  EXPECT_NEAR(p.closest_m, std::hypot(1.0, 0.2), 1e-12);
  EXPECT_NEAR(p.closest_t_s, 2.0, 1e-12);
}

TEST(Passing, AWalkingPersonIsPassedByTheRelativeVector) {
  // Robot +x along y = 0, person -x along y = 1, both 4 m in 4 s: (r - h) goes
  // from (-4, -1) to (4, -1), counter-clockwise by 2 atan 4: the person on the
  // robot's left (keeping right in a corridor).
  EpisodeRecord e = straight(-2, 0, 2, 0, 40);
  for (int i = 0; i <= 40; ++i) e.human.push_back({true, 2.0 - i * 0.1, 1.0});
  const metrics::Passing p = metrics::passing_of_person(e);
  EXPECT_NEAR(p.winding_rad, 2 * std::atan(4.0), 1e-12);
  EXPECT_EQ(p.side, PassingSide::left);
  EXPECT_NEAR(p.closest_m, 1.0, 1e-12);
  EXPECT_NEAR(p.closest_t_s, 2.0, 1e-12);
}

TEST(Passing, AnObstacleIsAFixedPoint) {
  // Round a table at (0, 0) the other way: above it, heading -x.
  const EpisodeRecord e = straight(2, 1, -2, 1, 40);
  const metrics::Passing p = metrics::passing_of_point(e, 0, 0);
  EXPECT_NEAR(p.winding_rad, 2 * std::atan(2.0), 1e-12);
  EXPECT_EQ(p.side, PassingSide::left);
}

TEST(Passing, SamplesWithoutTheHumanAreSkippedAndNoHumanIsAnError) {
  EpisodeRecord e = straight(-2, -1, 2, -1, 40);
  standing_human(e, 0, 0);
  for (int i = 21; i <= 40; ++i) e.human[size_t(i)].present = false;  // gone after the middle
  const metrics::Passing p = metrics::passing_of_person(e);
  EXPECT_NEAR(p.winding_rad, std::atan2(-1.0, 0.0) - std::atan2(-1.0, -2.0), 1e-12);  // up to x = 0 only
  EXPECT_EQ(p.side, PassingSide::not_passed);
  EpisodeRecord none = straight(-2, -1, 2, -1, 40);
  EXPECT_THROW(metrics::passing_of_person(none), std::invalid_argument);
  EXPECT_THROW(metrics::passing_of_point(straight(0, 0, 1, 0, 0), 0, 0), std::invalid_argument);
}

}  // namespace
