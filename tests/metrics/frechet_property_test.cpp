// Properties on seeded random curves, and a brute-force reference for the
// prefix function.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/rng.h"
#include "metrics/frechet.h"

using metrics::Curve;
using metrics::Point;

namespace {

constexpr uint64_t kSeed = 20230601;

Curve random_walk(common::Rng& rng, std::size_t n, double step = 1.0) {
  Curve c{{rng.uniform(-1, 1), rng.uniform(-1, 1)}};
  for (std::size_t i = 1; i < n; ++i) {
    c.push_back({c.back().x + step * rng.uniform(-1, 1), c.back().y + step * rng.uniform(-1, 1)});
  }
  return c;
}

double length(const Curve& c) {
  double s = 0;
  for (std::size_t i = 1; i < c.size(); ++i) s += std::hypot(c[i].x - c[i - 1].x, c[i].y - c[i - 1].y);
  return s;
}

// A[0, t] with t the arc-length fraction.
Curve prefix(const Curve& c, double t) {
  const double target = t * length(c);
  Curve out{c[0]};
  double s = 0;
  for (std::size_t i = 1; i < c.size(); ++i) {
    const double seg = std::hypot(c[i].x - c[i - 1].x, c[i].y - c[i - 1].y);
    if (s + seg >= target) {
      const double u = seg > 0 ? (target - s) / seg : 0.0;
      out.push_back({c[i - 1].x + u * (c[i].x - c[i - 1].x), c[i - 1].y + u * (c[i].y - c[i - 1].y)});
      return out;
    }
    s += seg;
    out.push_back(c[i]);
  }
  return out;
}

Curve resample(const Curve& c, int per_segment) {
  Curve out;
  for (std::size_t i = 0; i + 1 < c.size(); ++i) {
    for (int k = 0; k < per_segment; ++k) {
      const double u = static_cast<double>(k) / per_segment;
      out.push_back({c[i].x + u * (c[i + 1].x - c[i].x), c[i].y + u * (c[i + 1].y - c[i].y)});
    }
  }
  out.push_back(c.back());
  return out;
}

// min over t' of F(A', B[0, t']): a grid over t', refined around the best.
double brute_best_prefix(const Curve& a_prefix, const Curve& b) {
  const int grid = 300;
  std::vector<std::pair<double, double>> scored;
  for (int k = 0; k <= grid; ++k) {
    const double tp = static_cast<double>(k) / grid;
    scored.emplace_back(metrics::frechet_distance(a_prefix, prefix(b, tp)), tp);
  }
  std::sort(scored.begin(), scored.end());
  double best = scored[0].first;
  for (int r = 0; r < 3; ++r) {
    for (int k = -30; k <= 30; ++k) {
      const double tp = std::clamp(scored[r].second + k / (30.0 * grid), 0.0, 1.0);
      best = std::min(best, metrics::frechet_distance(a_prefix, prefix(b, tp)));
    }
  }
  return best;
}

}  // namespace

TEST(FrechetProperty, SymmetryDiscreteBoundAndDecision) {
  for (uint64_t k = 0; k < 40; ++k) {
    common::Rng rng(kSeed, "frechet-symmetry", k);
    const Curve a = random_walk(rng, 2 + rng.below(12));
    const Curve b = random_walk(rng, 2 + rng.below(12));
    const double f = metrics::frechet_distance(a, b);
    EXPECT_NEAR(f, metrics::frechet_distance(b, a), 1e-10 * std::max(1.0, f)) << k;
    EXPECT_GE(metrics::discrete_frechet_distance(a, b), f - 1e-10) << k;
    EXPECT_DOUBLE_EQ(metrics::discrete_frechet_distance(a, b),
                     metrics::discrete_frechet_distance(b, a));
    EXPECT_TRUE(metrics::frechet_at_most(a, b, f));
    EXPECT_FALSE(metrics::frechet_at_most(a, b, f * (1 - 1e-9)));
    // Monotone in delta.
    bool seen_true = false;
    for (int s = 0; s <= 200; ++s) {
      const bool d = metrics::frechet_at_most(a, b, 2.0 * f * s / 200.0);
      if (seen_true) {
        EXPECT_TRUE(d) << k << " " << s;
      }
      seen_true = seen_true || d;
    }
  }
}

TEST(FrechetProperty, ResamplingKeepsContinuousAndDiscreteConverges) {
  for (uint64_t k = 0; k < 8; ++k) {
    common::Rng rng(kSeed, "frechet-resample", k);
    const Curve a = random_walk(rng, 4 + rng.below(5));
    const Curve b = random_walk(rng, 4 + rng.below(5));
    const double f = metrics::frechet_distance(a, b);
    double previous_gap = INFINITY;
    for (int per : {4, 16, 64}) {
      const Curve ra = resample(a, per), rb = resample(b, per);
      // The same curves with more vertices: the same continuous distance.
      EXPECT_NEAR(metrics::frechet_distance(ra, rb), f, 1e-9 * std::max(1.0, f)) << k;
      const double gap = metrics::discrete_frechet_distance(ra, rb) - f;
      EXPECT_GE(gap, -1e-10);
      // The discrete distance of the resampled curves exceeds the
      // continuous one by at most half the longest resampled step per curve.
      double step = 0;
      for (const Curve* c : {&ra, &rb}) {
        for (std::size_t i = 1; i < c->size(); ++i) {
          step = std::max(step, std::hypot((*c)[i].x - (*c)[i - 1].x, (*c)[i].y - (*c)[i - 1].y));
        }
      }
      EXPECT_LE(gap, step + 1e-10) << k << " per " << per;
      EXPECT_LE(gap, previous_gap + 1e-12);
      previous_gap = gap;
    }
    EXPECT_LT(previous_gap, 0.05);
  }
}

TEST(PrefixProperty, MonotoneLipschitzEndsAndGraphPoints) {
  for (uint64_t k = 0; k < 12; ++k) {
    common::Rng rng(kSeed, "prefix-properties", k);
    const Curve a = random_walk(rng, 3 + rng.below(10));
    const Curve b = random_walk(rng, 3 + rng.below(10));
    const metrics::PrefixFrechet f(a, b);
    const double la = length(a);
    EXPECT_DOUBLE_EQ(f(0.0), std::hypot(a[0].x - b[0].x, a[0].y - b[0].y));
    double prev = -1;
    std::vector<double> values;
    for (int s = 0; s <= 50; ++s) {
      const double v = f(s / 50.0);
      values.push_back(v);
      EXPECT_GE(v, prev - 1e-9) << k;
      if (s > 0) {
        EXPECT_LE(v - prev, la / 50.0 + 1e-9) << k;
      }
      prev = v;
    }
    EXPECT_NEAR(f.at_end_m(), brute_best_prefix(a, b), 1e-3 * std::max(1.0, length(b))) << k;
    // f(X(delta)) = delta for delta in [f(0), f(1)).
    for (double q : {0.2, 0.5, 0.8}) {
      const double delta = f(0.0) + q * (f.at_end_m() - f(0.0));
      const double x = *f.reach(delta);
      if (x < 1.0) {
        EXPECT_NEAR(f(x), delta, 1e-8) << k;
      }
    }
    // The sampled curve is non-decreasing in both coordinates and covers [0, 1].
    const auto samples = f.sample(0.02, 0.02);
    EXPECT_EQ(samples.front().t, 0.0);
    EXPECT_EQ(samples.back().t, 1.0);
    for (std::size_t i = 1; i < samples.size(); ++i) {
      EXPECT_GE(samples[i].t, samples[i - 1].t);
      EXPECT_GE(samples[i].f_m, samples[i - 1].f_m - 1e-12);
    }
  }
}

TEST(PrefixProperty, AgreesWithBruteForce) {
  for (uint64_t k = 0; k < 12; ++k) {
    common::Rng rng(kSeed, "prefix-brute", k);
    const Curve a = random_walk(rng, 4 + rng.below(4));
    const Curve b = random_walk(rng, 4 + rng.below(4));
    const metrics::PrefixFrechet f(a, b);
    // The grid over t' misses the optimum by at most L_B / (30 * 300).
    const double tol = length(b) / 9000.0 + 1e-8;
    for (double t : {0.05, 0.1, 0.2, 0.35, 0.5, 0.6, 0.75, 0.85, 0.95}) {
      const double brute = brute_best_prefix(prefix(a, t), b);
      EXPECT_LE(f(t), brute + 1e-8) << k << " t " << t;
      EXPECT_GE(f(t), brute - tol) << k << " t " << t;
    }
  }
}

TEST(PrefixProperty, DiscreteAgreesWithBruteForce) {
  for (uint64_t k = 0; k < 10; ++k) {
    common::Rng rng(kSeed, "prefix-discrete", k);
    const Curve a = random_walk(rng, 2 + rng.below(9));
    const Curve b = random_walk(rng, 2 + rng.below(9));
    const metrics::DiscretePrefixFrechet f(a, b);
    for (std::size_t i = 0; i < a.size(); ++i) {
      double best = INFINITY;
      for (std::size_t j = 0; j < b.size(); ++j) {
        best = std::min(best, metrics::discrete_frechet_distance(Curve(a.begin(), a.begin() + i + 1),
                                                                 Curve(b.begin(), b.begin() + j + 1)));
      }
      EXPECT_DOUBLE_EQ(f.vertex_f_m()[i], best);
      EXPECT_DOUBLE_EQ(f(f.vertex_t()[i]), best);
      if (i > 0) {
        EXPECT_GE(f.vertex_f_m()[i], f.vertex_f_m()[i - 1]);
      }
    }
    // The discrete prefix bounds the continuous one from above.
    const metrics::PrefixFrechet c(a, b);
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_LE(c(f.vertex_t()[i]), f.vertex_f_m()[i] + 1e-9);
    }
  }
}

TEST(DeviationProperty, KneeMatchesDenseScan) {
  // max over t of (t - f(t)) by a dense scan of f is never above the
  // search's optimum, and the optimum is attained at (t*, f(t*)).
  for (uint64_t k = 0; k < 10; ++k) {
    common::Rng rng(kSeed, "knee-scan", k);
    const Curve b = random_walk(rng, 3 + rng.below(8), 0.5);
    Curve a = b;
    for (Point& p : a) p = {p.x + rng.normal(0, 0.1), p.y + rng.normal(0, 0.1)};
    const auto r = metrics::deviation_aware_frechet(a, b, {.allow_reverse = false});
    const metrics::PrefixFrechet f(a, b);
    EXPECT_NEAR(f(r.t_star), r.f_star_m, 1e-8) << k;
    double best_scan = -INFINITY;
    for (int s = 0; s <= 400; ++s) best_scan = std::max(best_scan, s / 400.0 - f(s / 400.0));
    EXPECT_GE(r.t_star - r.f_star_m, best_scan - 1e-8) << k;
    EXPECT_NEAR(r.cost, (r.f_star_m - r.t_star) / std::sqrt(2.0), 1e-12);
  }
}

TEST(DeviationProperty, DeviationAwareDistanceNeverExceedsTheFullDistance) {
  // f(t*) <= f(1) = min over t' of F(A, B[0,t']) <= F(A, B) <= F_discrete(A, B),
  // on the library's own results (no clamping): each search returns the upper
  // end of its bracket, so f(t*) may exceed F by at most the brackets' widths.
  // Half of the pairs are unrelated walks (either direction may be chosen),
  // half follow B only partway, where f(t*) is far below F.
  int strictly_below = 0;
  for (uint64_t k = 0; k < 24; ++k) {
    common::Rng rng(kSeed, "deviation-below-full", k);
    const Curve b = random_walk(rng, 3 + rng.below(8));
    Curve a = k % 2 ? random_walk(rng, 2 + rng.below(8)) : Curve(b.begin(), b.begin() + 2);
    if (k % 2 == 0) {
      for (Point& p : a) p = {p.x + rng.normal(0, 0.05), p.y + rng.normal(0, 0.05)};
    }
    const double full = metrics::frechet_distance(a, b);
    const double discrete = metrics::discrete_frechet_distance(a, b);
    const double bracket = 1e-10 * std::max(1.0, full);
    for (bool as_discrete : {false, true}) {
      const auto r = metrics::deviation_aware_frechet(a, b, {.discrete = as_discrete});
      const double bound = as_discrete ? discrete : full + bracket;
      EXPECT_LE(r.f_star_m, bound) << k << (as_discrete ? " discrete" : " continuous");
      if (r.f_star_m < 0.5 * full) ++strictly_below;
    }
    // F's bisection tops out at the discrete distance but may land a bracket above it.
    EXPECT_LE(full, discrete + bracket) << k;
  }
  // The bound is not met with equality by construction: most pairs are well below it.
  EXPECT_GE(strictly_below, 12);
}
