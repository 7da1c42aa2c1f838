// The drawn path's spline and the human's timed spline.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "demos/demos.h"

namespace {

using demos::PathSpline;
using world2d::Vec2;

double dist(Vec2 a, Vec2 b) { return std::hypot(a.x - b.x, a.y - b.y); }

PathSpline wavy() {
  return PathSpline::through({{0.0, 0.0}, {1.0, 0.4}, {1.6, 1.5}, {3.0, 1.2}, {3.3, 0.1}, {4.5, -0.3}});
}

TEST(DemosSpline, PassesThroughEveryControlPoint) {
  const PathSpline p = wavy();
  for (size_t i = 0; i < p.points().size(); ++i) {
    const Vec2 q = p.position_at(p.arc_length_at_point(i));
    EXPECT_LT(dist(q, p.points()[i]), 1e-9) << "point " << i;
  }
  EXPECT_DOUBLE_EQ(p.arc_length_at_point(0), 0.0);
  EXPECT_DOUBLE_EQ(p.arc_length_at_point(p.points().size() - 1), p.length_m());
}

TEST(DemosSpline, TangentIsContinuousAtControlPoints) {
  const PathSpline p = wavy();
  for (size_t i = 1; i + 1 < p.points().size(); ++i) {
    const Vec2 a = p.derivative(i - 1, 1.0), b = p.derivative(i, 0.0);
    const double angle = std::atan2(a.x * b.y - a.y * b.x, a.x * b.x + a.y * b.y);
    EXPECT_LT(std::abs(angle), 1e-9) << "at point " << i;
  }
  // The heading read through the arc length agrees on both sides too.
  for (size_t i = 1; i + 1 < p.points().size(); ++i) {
    const double s = p.arc_length_at_point(i);
    EXPECT_LT(std::abs(world2d::wrap_angle(p.heading_at(s - 1e-7) - p.heading_at(s + 1e-7))), 1e-5);
  }
}

TEST(DemosSpline, EndTangentsFollowTheEndChords) {
  const PathSpline p = PathSpline::through({{0.0, 0.0}, {1.0, 1.0}, {2.0, 1.0}});
  // With reflected phantom points the start tangent bends from the first chord
  // towards the second, but stays within the first chord's quadrant.
  const double h0 = p.heading_at(0.0);
  EXPECT_GT(h0, 0.0);
  EXPECT_LT(h0, std::numbers::pi / 2);
  const PathSpline line = PathSpline::through({{1.0, 1.0}, {4.0, 5.0}});
  EXPECT_NEAR(line.length_m(), 5.0, 1e-12);
  EXPECT_NEAR(line.heading_at(2.0), std::atan2(4.0, 3.0), 1e-12);
  EXPECT_NEAR(line.curvature_at(2.5), 0.0, 1e-12);
  const Vec2 mid = line.position_at(2.5);
  EXPECT_NEAR(mid.x, 2.5, 1e-9);
  EXPECT_NEAR(mid.y, 3.0, 1e-9);
}

TEST(DemosSpline, ArcLengthMatchesADensePolylineAndACircle) {
  const PathSpline p = wavy();
  double poly = 0.0;
  for (size_t i = 0; i < p.segment_count(); ++i) {
    Vec2 prev = p.position(i, 0.0);
    for (int k = 1; k <= 20000; ++k) {
      const Vec2 q = p.position(i, k / 20000.0);
      poly += dist(prev, q);
      prev = q;
    }
  }
  EXPECT_NEAR(p.length_m(), poly, 1e-6);
  // Through 25 points of a half circle of radius 1.5 m: length and curvature.
  std::vector<Vec2> arc;
  for (int k = 0; k <= 24; ++k) {
    const double a = std::numbers::pi * k / 24;
    arc.push_back({1.5 * std::cos(a), 1.5 * std::sin(a)});
  }
  const PathSpline c = PathSpline::through(arc);
  EXPECT_NEAR(c.length_m(), 1.5 * std::numbers::pi, 2e-3);
  for (double s = 0.5; s < c.length_m() - 0.5; s += 0.1) {
    EXPECT_NEAR(c.curvature_at(s), 1.0 / 1.5, 0.02 / 1.5) << "s=" << s;
    EXPECT_NEAR(std::hypot(c.position_at(s).x, c.position_at(s).y), 1.5, 1e-3);
  }
}

TEST(DemosSpline, LocateInvertsTheArcLength) {
  const PathSpline p = wavy();
  // Walking the path in small arc-length steps covers chords equal to the steps.
  double prev_s = 0.0;
  Vec2 prev = p.position_at(0.0);
  for (double s = 0.01; s <= p.length_m(); s += 0.01) {
    const Vec2 q = p.position_at(s);
    EXPECT_NEAR(dist(prev, q), s - prev_s, 2e-5) << "s=" << s;
    prev = q;
    prev_s = s;
  }
}

TEST(DemosSpline, RefusesDegeneratePaths) {
  EXPECT_THROW(PathSpline::through({{0.0, 0.0}}), std::invalid_argument);
  EXPECT_THROW(PathSpline::through({{0.0, 0.0}, {0.0, 0.0}}), std::invalid_argument);
  EXPECT_THROW(PathSpline::through({{0.0, 0.0}, {NAN, 1.0}}), std::invalid_argument);
}

TEST(DemosHumanSpline, InterpolatesTimedPointsAndStandsAtTheEnds) {
  const auto h = demos::HumanSpline::through({{0.5, 0.0, 0.0}, {2.0, 1.5, 0.0}, {3.0, 2.0, 1.0}, {5.0, 2.0, 3.0}});
  for (const auto& tp : h.points()) {
    EXPECT_NEAR(h.position_at(tp.t_s).x, tp.x, 1e-12);
    EXPECT_NEAR(h.position_at(tp.t_s).y, tp.y, 1e-12);
  }
  EXPECT_NEAR(h.position_at(0.0).x, 0.0, 1e-12);  // held before the start
  EXPECT_NEAR(h.position_at(9.0).y, 3.0, 1e-12);  // and after the end
  const Vec2 v0 = h.velocity_at(0.5 + 1e-9), v1 = h.velocity_at(5.0 - 1e-9);
  EXPECT_LT(std::hypot(v0.x, v0.y), 1e-6);
  EXPECT_LT(std::hypot(v1.x, v1.y), 1e-6);
  // Velocity is the derivative of position, and continuous at inner points.
  for (double t = 0.6; t < 4.9; t += 0.07) {
    const Vec2 a = h.position_at(t - 1e-6), b = h.position_at(t + 1e-6), v = h.velocity_at(t);
    EXPECT_NEAR((b.x - a.x) / 2e-6, v.x, 1e-5);
    EXPECT_NEAR((b.y - a.y) / 2e-6, v.y, 1e-5);
  }
  for (double t : {2.0, 3.0}) {
    const Vec2 a = h.velocity_at(t - 1e-9), b = h.velocity_at(t + 1e-9);
    EXPECT_NEAR(a.x, b.x, 1e-6);
    EXPECT_NEAR(a.y, b.y, 1e-6);
  }
}

TEST(DemosHumanSpline, APauseDoesNotOvershoot) {
  const auto h = demos::HumanSpline::through({{0.0, 0.0, 0.0}, {2.0, 2.0, 0.0}, {4.0, 2.0, 0.0}, {6.0, 4.0, 0.0}});
  for (double t = 2.0; t <= 4.0; t += 0.05) {
    EXPECT_NEAR(h.position_at(t).x, 2.0, 1e-12) << "t=" << t;
  }
  for (double t = 0.0; t <= 6.0; t += 0.05) {
    EXPECT_GE(h.position_at(t).x, -1e-12);
    EXPECT_LE(h.position_at(t).x, 4.0 + 1e-12);
  }
}

TEST(DemosHumanSpline, SampledForReplayEveryPhysicsSubstep) {
  const auto h = demos::HumanSpline::through({{0.0, 0.0, 0.0}, {1.3, 1.0, 0.5}, {2.01, 2.0, 0.5}});
  const world2d::HumanTrajectory tr = h.sampled();
  ASSERT_GE(tr.points.size(), 2u);
  EXPECT_DOUBLE_EQ(tr.points.front().t_s, 0.0);
  EXPECT_DOUBLE_EQ(tr.points.back().t_s, 2.01);
  for (size_t i = 1; i < tr.points.size(); ++i) {
    EXPECT_GT(tr.points[i].t_s, tr.points[i - 1].t_s);
    EXPECT_LE(tr.points[i].t_s - tr.points[i - 1].t_s, demos::kHumanSampleDt_s + 1e-12);
  }
  // world2d's linear interpolation between the samples stays on the spline.
  for (double t = 0.0; t <= 2.01; t += 0.0123) {
    const Vec2 a = tr.position_at(t), b = h.position_at(t);
    EXPECT_LT(dist(a, b), 2e-3) << "t=" << t;
  }
  EXPECT_THROW(demos::HumanSpline::through({{1.0, 0.0, 0.0}, {1.0, 1.0, 0.0}}), std::invalid_argument);
}

}  // namespace
