// Aggregates over units, the stratified bootstrap and the probability of
// improvement (Agarwal et al., NeurIPS 2021; README: "Statistics").
#include <algorithm>
#include <cmath>
#include <numeric>

#include "claims/claims.h"
#include "common/rng.h"

namespace claims {

double mean(const std::vector<double>& v) {
  if (v.empty()) return NAN;
  return std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}

double iqm(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t cut = v.size() / 4;
  double s = 0.0;
  for (size_t i = cut; i < v.size() - cut; ++i) s += v[i];
  return s / double(v.size() - 2 * cut);
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double aggregate(const Strata& scores, Aggregate how) {
  std::vector<double> all;
  for (const auto& s : scores) all.insert(all.end(), s.begin(), s.end());
  switch (how) {
    case Aggregate::iqm:
      return iqm(std::move(all));
    case Aggregate::median:
      return median(std::move(all));
    default:
      return mean(all);
  }
}

double quantile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return NAN;
  const double h = p * double(sorted.size() - 1);
  const size_t i = size_t(std::floor(h));
  if (i + 1 >= sorted.size()) return sorted.back();
  return sorted[i] + (h - double(i)) * (sorted[i + 1] - sorted[i]);
}

Interval stratified_bootstrap(const Strata& scores, Aggregate how, const Settings& settings, uint64_t stream) {
  common::Rng rng(settings.seed, "claims-bootstrap", stream);
  std::vector<double> reps;
  reps.reserve(size_t(settings.resamples));
  Strata draw(scores.size());
  for (int r = 0; r < settings.resamples; ++r) {
    for (size_t k = 0; k < scores.size(); ++k) {
      draw[k].resize(scores[k].size());
      for (double& x : draw[k]) x = scores[k][rng.below(scores[k].size())];
    }
    reps.push_back(aggregate(draw, how));
  }
  std::sort(reps.begin(), reps.end());
  const double tail = 0.5 * (1.0 - settings.confidence);
  return {aggregate(scores, how), quantile(reps, tail), quantile(reps, 1.0 - tail)};
}

namespace {
double pairs_above(const std::vector<double>& x, const std::vector<double>& y) {
  double s = 0.0;
  for (double a : x) {
    for (double b : y) s += a > b ? 1.0 : a == b ? 0.5 : 0.0;
  }
  return s / double(x.size() * y.size());
}
}  // namespace

double probability_of_improvement(const Strata& x, const Strata& y) {
  double s = 0.0;
  size_t n = 0;
  for (size_t k = 0; k < std::min(x.size(), y.size()); ++k) {
    if (x[k].empty() || y[k].empty()) continue;
    s += pairs_above(x[k], y[k]);
    ++n;
  }
  return n ? s / double(n) : NAN;
}

}  // namespace claims
