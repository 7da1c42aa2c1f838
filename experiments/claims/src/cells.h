// The evaluator's inner parts: the units (seeds, or episodes) of one
// configuration under a metric and a population, and the paired resampling
// of them (README: "Statistics").
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include "claims/claims.h"
#include "common/rng.h"

namespace claims::detail {

// Per stratum, the units' scores: a seed's score is the mean of its episodes
// in the stratum; with `by_episode` every episode is a unit.
struct Cells {
  std::string configuration;
  std::vector<std::string> strata;
  std::vector<std::vector<std::string>> ids;  // per stratum, the units' ids (the pairing key)
  Strata values;
  std::set<std::string> seeds, episodes;  // "seed", "seed/index"
  size_t episodes_before_where = 0;
  bool by_episode = false;
  bool empty() const { return episodes.empty(); }
};
Cells cells_of(const Configuration& c, const Metric& m, const Population& p, bool by_episode);

// Draws the resampled unit indices of a replicate. Seeds are drawn as whole
// runs: a drawn seed brings its score in every stratum (one trained network
// plays them all, so its strata are not independent), which keeps the strata
// as the design has them. Episodes (one seed) are drawn within each stratum.
// Cells with the same configuration and units share a draw, so two figures
// on the same runs (two metrics of one population) are resampled together.
class Resampler {
 public:
  explicit Resampler(common::Rng rng) : rng_(rng) {}
  void next() { draws_.clear(); }
  // Indices into c.values[stratum].
  std::vector<size_t> indices(const Cells& c, size_t stratum);

 private:
  const std::vector<size_t>& draw(std::string key, const std::vector<std::string>& units);
  common::Rng rng_;
  std::map<std::string, std::vector<size_t>> draws_;
};

// The cells' scores by stratum, resampled when `r` is given. Strata of
// several cells (a pooled operand) are kept apart, named "CONFIG|STRATUM".
struct Sample {
  std::vector<std::string> strata;
  Strata values;
};
Sample sample(const std::vector<const Cells*>& parts, Resampler* r);

}  // namespace claims::detail
