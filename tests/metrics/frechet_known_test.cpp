// Hand-checkable values (notes/frechet.md and our own, worked out by hand).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "metrics/frechet.h"

using metrics::Curve;

namespace {

Curve line1d(std::initializer_list<double> xs) {
  Curve c;
  for (double x : xs) c.push_back({x, 0.0});
  return c;
}

void expect_both(const Curve& a, const Curve& b, double continuous, double discrete) {
  const double tol = 1e-9 * std::max(1.0, continuous);
  EXPECT_NEAR(metrics::frechet_distance(a, b), continuous, tol);
  EXPECT_NEAR(metrics::frechet_distance(b, a), continuous, tol);
  EXPECT_NEAR(metrics::discrete_frechet_distance(a, b), discrete, 1e-12 * std::max(1.0, discrete));
  EXPECT_NEAR(metrics::discrete_frechet(a, b).distance_m, discrete, 1e-12 * std::max(1.0, discrete));
}

}  // namespace

TEST(FrechetKnown, NotesOneDimensional) {
  expect_both(line1d({0, 1, 0, 1}), line1d({0, 0.75, 0.25, 1}), 0.25, 0.25);
  expect_both(line1d({0, 1, 0, 1}), line1d({0, 1}), 0.5, 1.0);
  expect_both(line1d({0, 5e5, 1e6}), line1d({0, 1e6}), 0.0, 5e5);
}

TEST(FrechetKnown, NotesDiscrete) {
  EXPECT_DOUBLE_EQ(metrics::discrete_frechet_distance({{3, 0}, {2, 1}, {3, 2}},
                                                      {{0, 0}, {3, 4}, {4, 3}}), 3.0);
  const Curve c{{0, 0}, {3, 4}, {4, 3}};
  EXPECT_DOUBLE_EQ(metrics::discrete_frechet_distance(c, {c.rbegin(), c.rend()}), 5.0);
}

TEST(FrechetKnown, ParallelSegments) {
  // Every point of A is 1 from B's line and the end pairs are 1 apart.
  expect_both({{0, 0}, {1, 0}}, {{0, 1}, {1, 1}}, 1.0, 1.0);
}

TEST(FrechetKnown, Spike) {
  // A spike of height 1 at x = 1: its tip is 1 from B's point (1, 0) when
  // walking continuously; discretely the tip must pair with a vertex of B,
  // (0,0) or (2,0), both sqrt(2) away.
  const Curve a{{0, 0}, {1, 0}, {1, 1}, {1, 0}, {2, 0}};
  const Curve b{{0, 0}, {2, 0}};
  expect_both(a, b, 1.0, std::sqrt(2.0));
}

TEST(FrechetKnown, ZigZagAgainstSegment) {
  // x increases along A, so pairing equal x keeps the distance at |y| <= h,
  // and the vertex (1, h) is h from every point of B.
  const double h = 0.5;
  const Curve a{{0, 0}, {1, h}, {2, -h}, {3, h}, {4, 0}};
  const Curve b{{0, 0}, {4, 0}};
  EXPECT_NEAR(metrics::frechet_distance(a, b), h, 1e-12);
  // Discretely, (2,-h) pairs with (0,0) or (4,0): at least sqrt(4 + h^2).
  EXPECT_NEAR(metrics::discrete_frechet_distance(a, b), std::hypot(2.0, h), 1e-12);
  // With B sampled at every integer x the discrete distance is h too.
  EXPECT_NEAR(metrics::discrete_frechet_distance(a, line1d({0, 1, 2, 3, 4})), h, 1e-12);
}

TEST(FrechetKnown, DecisionAtTheValue) {
  const Curve a = line1d({0, 1, 0, 1});
  const Curve b = line1d({0, 1});
  EXPECT_TRUE(metrics::frechet_at_most(a, b, 0.5));
  EXPECT_FALSE(metrics::frechet_at_most(a, b, 0.5 - 1e-9));
  EXPECT_FALSE(metrics::frechet_at_most(a, b, -1.0));
}

TEST(FrechetKnown, Coupling) {
  const auto r = metrics::discrete_frechet({{3, 0}, {2, 1}, {3, 2}}, {{0, 0}, {3, 4}, {4, 3}});
  ASSERT_FALSE(r.coupling.empty());
  EXPECT_EQ(r.coupling.front(), std::make_pair(std::size_t{0}, std::size_t{0}));
  EXPECT_EQ(r.coupling.back(), std::make_pair(std::size_t{2}, std::size_t{2}));
  for (std::size_t k = 1; k < r.coupling.size(); ++k) {
    const auto [i0, j0] = r.coupling[k - 1];
    const auto [i1, j1] = r.coupling[k];
    EXPECT_TRUE((i1 == i0 || i1 == i0 + 1) && (j1 == j0 || j1 == j0 + 1) && (i1 + j1 > i0 + j0));
  }
}

TEST(PrefixKnown, LongerThanDemonstration) {
  // A = (0,0)->(2,0), B = (0,0)->(1,0): f(t) = max(0, 2t - 1).
  const Curve a{{0, 0}, {2, 0}};
  const Curve b{{0, 0}, {1, 0}};
  const metrics::PrefixFrechet f(a, b);
  for (double t : {0.0, 0.1, 0.25, 0.5, 0.6, 0.75, 0.9, 1.0}) {
    EXPECT_NEAR(f(t), std::max(0.0, 2 * t - 1), 1e-9) << "t = " << t;
  }
  EXPECT_NEAR(*f.reach(0.5), 0.75, 1e-12);
  EXPECT_FALSE(f.reach(-0.1).has_value());
  // Knee: max of t - f(t) = 0.5 at t = 0.5.
  const auto knee = metrics::deviation_aware_frechet(a, b);
  EXPECT_NEAR(knee.t_star, 0.5, 1e-9);
  EXPECT_NEAR(knee.f_star_m, 0.0, 1e-9);
  EXPECT_EQ(knee.direction, metrics::Direction::forward);
  // The printed formula: t - f(t) is 0 at both t = 0 and t = 1, a tie that
  // goes to the largest t.
  const auto printed =
      metrics::deviation_aware_frechet(a, b, {.phi_rad = metrics::kPhiPrinted});
  EXPECT_NEAR(printed.t_star, 1.0, 1e-9);
  EXPECT_NEAR(printed.f_star_m, 1.0, 1e-9);
  const auto discrete = metrics::deviation_aware_frechet(a, b, {.discrete = true});
  // Vertices only: t = 0 (f 0) and t = 1 (f 1): a tie, the largest t wins.
  EXPECT_DOUBLE_EQ(discrete.t_star, 1.0);
  EXPECT_DOUBLE_EQ(discrete.f_star_m, 1.0);
}

TEST(PrefixKnown, ParallelSegmentsConstant) {
  const Curve a{{0, 0}, {1, 0}};
  const Curve b{{0, 1}, {1, 1}};
  const metrics::PrefixFrechet f(a, b);
  for (double t : {0.0, 0.3, 0.7, 1.0}) EXPECT_NEAR(f(t), 1.0, 1e-9);
  const auto knee = metrics::deviation_aware_frechet(a, b);
  EXPECT_NEAR(knee.t_star, 1.0, 1e-9);
  EXPECT_NEAR(knee.f_star_m, 1.0, 1e-9);
}

TEST(PrefixKnown, PhiOptionIsUsed) {
  // phi = pi/2: C = t, minimized at t = 0 whatever f is.
  const Curve a{{0, 0}, {2, 0}};
  const Curve b{{0, 0}, {1, 0}};
  const auto r = metrics::deviation_aware_frechet(a, b, {.phi_rad = std::numbers::pi / 2});
  EXPECT_DOUBLE_EQ(r.t_star, 0.0);
  // phi = 0: C = f, minimized by every t with f = 0; the largest is t = 0.5.
  const auto r0 = metrics::deviation_aware_frechet(a, b, {.phi_rad = 0.0});
  EXPECT_NEAR(r0.t_star, 0.5, 1e-9);
}

TEST(DeviationKnown, ReversedWhenEndsAreCloser) {
  // Same goal, different starts: B = (0,0)->(1,0), A starts 1 m away and
  // ends at B's end. |A_end - B_end| = 0 < |A_start - B_start| = 1.
  const Curve a{{-1, 0}, {1, 0}};
  const Curve b{{0, 0}, {1, 0}};
  EXPECT_EQ(metrics::choose_direction(a, b), metrics::Direction::reversed);
  const auto r = metrics::deviation_aware_frechet(a, b);
  EXPECT_EQ(r.direction, metrics::Direction::reversed);
  // Reversed: A' = (1,0)->(-1,0), B' = (1,0)->(0,0): f(t) = max(0, 2t - 1).
  EXPECT_NEAR(r.t_star, 0.5, 1e-9);
  EXPECT_NEAR(r.f_star_m, 0.0, 1e-9);
  const auto fwd = metrics::deviation_aware_frechet(a, b, {.allow_reverse = false});
  EXPECT_EQ(fwd.direction, metrics::Direction::forward);
  // Equal distances stay forward.
  EXPECT_EQ(metrics::choose_direction({{0, 0}, {1, 0}}, {{0, 1}, {1, 1}}),
            metrics::Direction::forward);
}

TEST(BadInput, EmptyAndNonFinite) {
  const Curve ok{{0, 0}, {1, 0}};
  EXPECT_THROW(metrics::frechet_distance({}, ok), std::invalid_argument);
  EXPECT_THROW(metrics::discrete_frechet(ok, {}), std::invalid_argument);
  EXPECT_THROW(metrics::PrefixFrechet({}, ok), std::invalid_argument);
  const Curve bad{{0, 0}, {NAN, 1}};
  try {
    metrics::frechet_distance(ok, bad);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("curve B point 1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(metrics::deviation_aware_frechet({{INFINITY, 0}}, ok), std::invalid_argument);
  EXPECT_THROW(metrics::deviation_aware_frechet(ok, ok, {.phi_rad = NAN}), std::invalid_argument);
  EXPECT_THROW(metrics::frechet_at_most(ok, ok, NAN), std::invalid_argument);
  const metrics::PrefixFrechet f(ok, ok);
  EXPECT_THROW(f(1.5), std::invalid_argument);
  EXPECT_THROW(f(NAN), std::invalid_argument);
}

TEST(BadInput, SinglePointsAndDuplicates) {
  const Curve p{{0, 0}};
  const Curve b{{0, 1}, {2, 1}, {2, 3}};
  // A point against a curve: the farthest point of the curve.
  EXPECT_NEAR(metrics::frechet_distance(p, b), std::hypot(2.0, 3.0), 1e-9);
  EXPECT_NEAR(metrics::discrete_frechet_distance(p, b), std::hypot(2.0, 3.0), 1e-12);
  EXPECT_NEAR(metrics::frechet_distance(p, {{3, 4}}), 5.0, 1e-12);
  // f is constant |A0 - B0| on a zero-length A; the tie goes to t = 1.
  const auto r = metrics::deviation_aware_frechet(Curve{{0, 0}, {0, 0}}, b);
  EXPECT_DOUBLE_EQ(r.f_star_m, 1.0);
  EXPECT_DOUBLE_EQ(r.t_star, 1.0);
  // Duplicate consecutive points change nothing.
  const Curve a{{0, 0}, {1, 1}, {2, -1}, {3, 0}};
  const Curve a_dup{{0, 0}, {0, 0}, {1, 1}, {1, 1}, {1, 1}, {2, -1}, {3, 0}, {3, 0}};
  EXPECT_DOUBLE_EQ(metrics::frechet_distance(a, b), metrics::frechet_distance(a_dup, b));
  EXPECT_DOUBLE_EQ(metrics::discrete_frechet_distance(a, b),
                   metrics::discrete_frechet_distance(a_dup, b));
  const auto k1 = metrics::deviation_aware_frechet(a, b);
  const auto k2 = metrics::deviation_aware_frechet(a_dup, b);
  EXPECT_DOUBLE_EQ(k1.t_star, k2.t_star);
  EXPECT_DOUBLE_EQ(k1.f_star_m, k2.f_star_m);
}
