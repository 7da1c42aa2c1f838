// The 95 % intervals cover the true difference in about 95 % of 400 seeded
// synthetic experiments. The band accepted is [364, 390] of 400 (91 % to
// 97.5 %): three binomial standard deviations (1.1 points each at 95 %) around
// the nominal level, moved down by the percentile bootstrap's known
// undercoverage with few units (its spread is the plug-in one, a factor
// sqrt((n-1)/n), and its quantiles are normal, not Student's): about one point
// at 20 seeds, measured by claims_coverage. An interval that resampled a seed's
// strata apart (as if one network's strata were independent) covered 285 of
// 400 here (measured) and fails.
#include "coverage.h"

#include <gtest/gtest.h>

namespace {

int covered(int seeds) {
  int n = 0;
  for (int i = 0; i < 400; ++i) n += claims_test::covers(i, seeds, 1000);
  return n;
}

TEST(Coverage, TwentySeeds) {
  const int n = covered(20);
  std::printf("coverage, 20 seeds per configuration: %d of 400\n", n);
  EXPECT_GE(n, 364);
  EXPECT_LE(n, 390);
}

TEST(Coverage, OneSeedHundredEpisodes) {
  const int n = covered(1);
  std::printf("coverage, one seed, 100 episodes per configuration: %d of 400\n", n);
  EXPECT_GE(n, 364);
  EXPECT_LE(n, 390);
}

}  // namespace
