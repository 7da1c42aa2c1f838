// Synthetic experiments with a known true difference, for the coverage of
// the evaluator's intervals (coverage_test.cpp, claims_coverage).
#pragma once

#include <string>

#include "claims/claims.h"
#include "common/rng.h"
#include "table.h"

namespace claims_test {

// Two configurations, A and B, differing by `difference` in expectation.
// Seeds: each seed's network has an effect shared by all four strata (sd 0.1),
// each (seed, stratum) a noise of its own (sd 0.05), each of three episodes
// per cell sd 0.1; the strata differ by fixed offsets. One seed: success
// rates per stratum, 25 Bernoulli episodes per stratum, the truth the
// difference of the expected rates of that seed.
inline claims::Configuration synthetic(const std::string& name, double level, int seeds, common::Rng& rng) {
  static const double offsets[] = {0.0, 0.3, -0.2, 0.5};
  static const double rates[] = {0.2, 0.5, 0.7, 0.9};
  std::vector<std::vector<std::vector<double>>> runs;
  for (int s = 0; s < seeds; ++s) {
    const double effect = seeds > 1 ? rng.normal(0.0, 0.1) : 0.0;
    runs.emplace_back();
    for (int k = 0; k < 4; ++k) {
      runs.back().emplace_back();
      const double cell = rng.normal(0.0, 0.05);
      for (int e = 0; e < (seeds > 1 ? 3 : 25); ++e) {
        const double v = seeds > 1 ? level + offsets[k] + effect + cell + rng.normal(0.0, 0.1)
                                   : double(rng.bernoulli(rates[k] + level));
        runs.back().back().push_back(v);
      }
    }
  }
  return config(name, runs);
}

// Whether experiment `index`'s interval of mean(A) - mean(B) covers the truth.
inline bool covers(int index, int seeds, int resamples) {
  common::Rng rng(2026, "claims-coverage", uint64_t(index) * 1000 + uint64_t(seeds));
  const double difference = -0.05;
  const claims::Table t{{synthetic("A", difference, seeds, rng), synthetic("B", 0.0, seeds, rng)}};
  const claims::ClaimsFile f =
      one_claim("metric = \"success\"\ncompare = \"less\"\na = \"A\"\nb = \"B\"\n",
                std::string("resamples = ").append(std::to_string(resamples)).append("\nseed = ").append(std::to_string(index)));
  const claims::TestResult r = claims::evaluate(f, t).at(0).tests.at(0);
  return r.value.lo <= difference && difference <= r.value.hi;
}

}  // namespace claims_test
