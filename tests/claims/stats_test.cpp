// Aggregates, the stratified bootstrap and the probability of improvement
// against cases computed by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "claims/claims.h"

namespace {

TEST(Aggregates, MeanMedianIqmByHand) {
  EXPECT_DOUBLE_EQ(claims::mean({1, 2, 6}), 3.0);
  EXPECT_DOUBLE_EQ(claims::median({3, 1, 2}), 2.0);
  EXPECT_DOUBLE_EQ(claims::median({4, 1, 3, 2}), 2.5);
  // n = 8: the lowest and highest two go, mean(3, 4, 5, 6).
  EXPECT_DOUBLE_EQ(claims::iqm({100, 1, 7, 2, 6, 3, 5, 4}), 4.5);
  // n = 5: floor(5/4) = 1 at each end, mean(2, 3, 4).
  EXPECT_DOUBLE_EQ(claims::iqm({1, 2, 3, 4, 100}), 3.0);
  // n = 3 trims nothing.
  EXPECT_DOUBLE_EQ(claims::iqm({1, 2, 6}), 3.0);
  EXPECT_TRUE(std::isnan(claims::mean({})));
  // The aggregate pools every unit of every stratum.
  EXPECT_DOUBLE_EQ(claims::aggregate({{0, 1}, {10, 20}}, claims::Aggregate::mean), 7.75);
}

TEST(Aggregates, QuantileIsLinearBetweenOrderStatistics) {
  const std::vector<double> v = {1, 2, 3, 4};
  EXPECT_DOUBLE_EQ(claims::quantile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(claims::quantile(v, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(claims::quantile(v, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(claims::quantile(v, 1.0 / 3.0), 2.0);
}

// One stratum {0, 1, 2}: the resampled sum of three draws is 0..6 with
// weights 1, 3, 6, 7, 6, 3, 1 (of 27). P(sum <= 0) = 0.037 and
// P(sum <= 1) = 0.148, so the 10 % quantile of the mean is 1/3; P(sum <= 4) =
// 0.852 and P(sum <= 5) = 0.963, so the 90 % quantile is 5/3. With 20,000
// resamples the empirical CDF is within 0.01 of these at 5 sigma.
TEST(Bootstrap, OneStratumMatchesTheExactDistribution) {
  const claims::Settings s{20000, 0.8, 7};
  const claims::Interval i = claims::stratified_bootstrap({{0, 1, 2}}, claims::Aggregate::mean, s, 0);
  EXPECT_DOUBLE_EQ(i.point, 1.0);
  EXPECT_DOUBLE_EQ(i.lo, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(i.hi, 5.0 / 3.0);
}

// Strata {0, 1} and {10, 20}, resampled apart: the sum of A's two draws is
// 0, 1, 2 (1/4, 1/2, 1/4), of B's 20, 30, 40 (1/4, 1/2, 1/4). The total S has
// CDF 20: 1/16, 21: 3/16, 22: 4/16, 30: 6/16, 31: 10/16, 32: 12/16, 40: 13/16,
// 41: 15/16, 42: 1. So the 80 % interval of S/4 is [21/4, 41/4]. Drawing the
// four values without strata would give a wider one (all four 20 happens).
TEST(Bootstrap, StrataAreResampledApart) {
  const claims::Settings s{20000, 0.8, 3};
  const claims::Interval i = claims::stratified_bootstrap({{0, 1}, {10, 20}}, claims::Aggregate::mean, s, 1);
  EXPECT_DOUBLE_EQ(i.point, 7.75);
  EXPECT_DOUBLE_EQ(i.lo, 5.25);
  EXPECT_DOUBLE_EQ(i.hi, 10.25);
}

TEST(Bootstrap, SeededAndStreamed) {
  const claims::Settings s{500, 0.95, 11};
  const claims::Strata x = {{0.1, 0.5, 0.2, 0.9, 0.4}};
  const auto a = claims::stratified_bootstrap(x, claims::Aggregate::iqm, s, 2);
  const auto b = claims::stratified_bootstrap(x, claims::Aggregate::iqm, s, 2);
  const auto c = claims::stratified_bootstrap(x, claims::Aggregate::iqm, s, 3);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  EXPECT_TRUE(a.lo != c.lo || a.hi != c.hi);
}

// Stratum 1: X {1, 2, 3} against Y {2, 2, 0}: x = 1 beats one y (0), x = 2
// ties two and beats one (2), x = 3 beats all (3): 6 of 9. Stratum 2: 5
// against 7: 0. Stratum 3 has no Y and does not count: (2/3 + 0) / 2.
TEST(ProbabilityOfImprovement, ByHand) {
  EXPECT_DOUBLE_EQ(claims::probability_of_improvement({{1, 2, 3}, {5}, {4}}, {{2, 2, 0}, {7}, {}}), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(claims::probability_of_improvement({{1, 1}}, {{1}}), 0.5);
}

}  // namespace
