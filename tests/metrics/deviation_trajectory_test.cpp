// The deviation-aware metric on constructed robot trajectories against a
// demonstration-like path (5 m, 150 vertices).
#include <gtest/gtest.h>

#include <cmath>

#include "common/rng.h"
#include "metrics/frechet.h"

using metrics::Curve;

namespace {

Curve demonstration(std::size_t n = 150) {
  Curve c;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = 4.0 * static_cast<double>(i) / static_cast<double>(n - 1);
    c.push_back({x, 0.6 * std::sin(1.3 * x)});
  }
  return c;
}

// Follows `demo` up to vertex `leave`, then drives straight on, turned by
// `turn_rad` from the demonstration's heading there, for the remaining
// number of vertices at the same spacing; noise on every point.
Curve robot(const Curve& demo, std::size_t leave, double turn_rad, double noise_m, uint64_t k) {
  common::Rng rng(7, "deviation-robot", k);
  Curve c(demo.begin(), demo.begin() + static_cast<std::ptrdiff_t>(leave + 1));
  const double hx = demo[leave].x - demo[leave - 1].x, hy = demo[leave].y - demo[leave - 1].y;
  const double step = std::hypot(hx, hy);
  const double heading = std::atan2(hy, hx) + turn_rad;
  while (c.size() < demo.size()) {
    c.push_back({c.back().x + step * std::cos(heading), c.back().y + step * std::sin(heading)});
  }
  for (std::size_t i = 1; i < c.size(); ++i) {
    c[i].x += rng.normal(0.0, noise_m);
    c[i].y += rng.normal(0.0, noise_m);
  }
  return c;
}

}  // namespace

TEST(DeviationTrajectory, FollowedDemonstration) {
  const Curve demo = demonstration();
  for (uint64_t k = 0; k < 3; ++k) {
    const Curve a = robot(demo, demo.size() - 1, 0.0, 0.01, k);
    const auto r = metrics::deviation_aware_frechet(a, demo);
    EXPECT_GT(r.t_star, 0.97) << k;
    EXPECT_LT(r.f_star_m, 0.05) << k;
    EXPECT_TRUE(r.converged);
    EXPECT_LT(r.passes, 200u);
    const auto d = metrics::deviation_aware_frechet(a, demo, {.discrete = true});
    EXPECT_GT(d.t_star, 0.97) << k;
    EXPECT_LT(d.f_star_m, 0.06) << k;
    // The printed formula picks the start of a followed demonstration.
    const auto p = metrics::deviation_aware_frechet(a, demo, {.phi_rad = metrics::kPhiPrinted});
    EXPECT_LT(p.t_star, 0.05) << k;
  }
}

TEST(DeviationTrajectory, LeavesAtFortyPercent) {
  const Curve demo = demonstration();
  // Vertex at 40 % of the demonstration's arc length.
  double total = 0;
  std::vector<double> s{0.0};
  for (std::size_t i = 1; i < demo.size(); ++i) {
    total += std::hypot(demo[i].x - demo[i - 1].x, demo[i].y - demo[i - 1].y);
    s.push_back(total);
  }
  std::size_t leave = 1;
  while (s[leave] < 0.4 * total) ++leave;
  for (double turn : {0.8, -1.2}) {
    for (uint64_t k = 0; k < 2; ++k) {
      const Curve a = robot(demo, leave, turn, 0.01, k);
      const auto r = metrics::deviation_aware_frechet(a, demo);
      EXPECT_EQ(r.direction, metrics::Direction::forward);
      EXPECT_NEAR(r.t_star, 0.4, 0.04) << turn << " " << k;
      EXPECT_LT(r.f_star_m, 0.06) << turn << " " << k;
      const auto d = metrics::deviation_aware_frechet(a, demo, {.discrete = true});
      EXPECT_NEAR(d.t_star, 0.4, 0.04) << turn << " " << k;
      // Reversed curves: a robot that joins the demonstration at 60 % of
      // its way and then follows it to the goal.
      const Curve ra(a.rbegin(), a.rend()), rd(demo.rbegin(), demo.rend());
      const auto rr = metrics::deviation_aware_frechet(ra, rd);
      EXPECT_EQ(rr.direction, metrics::Direction::reversed);
      EXPECT_NEAR(rr.t_star, r.t_star, 1e-9);
      EXPECT_NEAR(rr.f_star_m, r.f_star_m, 1e-9);
    }
  }
}
