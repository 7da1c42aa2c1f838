// One generic evaluator: every comparison kind reduces to a statistic of the
// operands' aggregates, its bootstrap interval and a boundary (README:
// "Verdicts").
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <set>

#include "cells.h"

namespace claims {

std::string to_string(Verdict v) {
  switch (v) {
    case Verdict::supported:
      return "supported";
    case Verdict::contradicted:
      return "contradicted";
    case Verdict::inconclusive:
      return "inconclusive";
    default:
      return "not evaluated";
  }
}

namespace {
using detail::Cells;

// An operand: one configuration, or several pooled.
struct Operand {
  std::string label;
  std::vector<const Cells*> parts;
  std::vector<const Cells*> t_star;  // beside f(t*)
};

const Configuration* find(const Table& t, const std::string& name) {
  for (const auto& c : t.configurations) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

// The configurations a side names, or the table's in its population.
std::vector<std::string> names_of(const Side& s, const Table& t, const std::vector<std::string>& exclude) {
  if (!s.all) return s.configurations;
  std::vector<std::string> out;
  for (const auto& c : t.configurations) {
    if (c.ablation && !s.population.ablations) continue;
    if (std::find(exclude.begin(), exclude.end(), c.name) == exclude.end()) out.push_back(c.name);
  }
  return out;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// Builds a side's operands; returns the reason when it cannot be evaluated.
struct SideCells {
  std::vector<Operand> operands;
  std::vector<std::unique_ptr<Cells>> store;
};
std::string build(const Side& s, const Table& t, const std::vector<std::string>& exclude, bool by_episode,
                  SideCells& out) {
  const std::vector<std::string> names = names_of(s, t, exclude);
  std::vector<const Cells*> parts, stars;
  std::vector<std::string> missing, used;
  const bool with_t_star = s.metric.name == "f_t_star_m" && !s.metric.indicator;
  for (const auto& n : names) {
    const Configuration* c = find(t, n);
    auto cells = c ? std::make_unique<Cells>(detail::cells_of(*c, s.metric, s.population, by_episode)) : nullptr;
    if (!cells || cells->empty()) {
      if (!s.all) missing.push_back(n);
      continue;
    }
    parts.push_back(cells.get());
    used.push_back(n);
    out.store.push_back(std::move(cells));
    if (with_t_star) {
      out.store.push_back(
          std::make_unique<Cells>(detail::cells_of(*c, {"t_star", std::nullopt}, s.population, by_episode)));
      stars.push_back(out.store.back().get());
    }
  }
  if (!missing.empty()) return "no " + s.metric.label() + " episodes of " + joined(missing) + " in the population";
  if (parts.empty()) return "no configuration has " + s.metric.label() + " episodes in the population";
  if (s.combine == Combine::pooled) {
    out.operands.push_back({"pooled(" + joined(used) + ")", parts, stars});
  } else {
    for (size_t i = 0; i < parts.size(); ++i) {
      out.operands.push_back(
          {used[i], {parts[i]}, with_t_star ? std::vector<const Cells*>{stars[i]} : std::vector<const Cells*>{}});
    }
  }
  return "";
}

// The statistic of a test from the operands' aggregates, and the deciding pair.
struct Rule {
  std::function<double(const std::vector<double>&, const std::vector<double>&)> value;
  double boundary = 0.0;
  bool claimed_above = true;
  bool a_high = true, b_high = true;  // which end of each side decides
  bool improvement_higher = true;     // the claim's direction of "better"
  bool pairwise = true;               // a deciding pair of configurations has a P(improvement)
};

double extreme(const std::vector<double>& v, bool high) {
  return high ? *std::max_element(v.begin(), v.end()) : *std::min_element(v.begin(), v.end());
}

Rule rule_of(const Test& t) {
  Rule r;
  const bool h = t.higher_is_better;
  switch (t.compare) {
    case Compare::best_of_set:
      r.a_high = r.b_high = h, r.claimed_above = h, r.improvement_higher = h;
      break;
    case Compare::greater:
      r.a_high = false, r.b_high = true;
      break;
    case Compare::less:
      r.a_high = true, r.b_high = false, r.claimed_above = false, r.improvement_higher = false;
      break;
    case Compare::not_worse:
      r.a_high = !h, r.b_high = h, r.claimed_above = h, r.improvement_higher = h;
      r.boundary = h ? -t.margin : t.margin;
      break;
    case Compare::at_least:
      r.a_high = false, r.boundary = t.threshold;
      break;
    case Compare::at_most:
      r.a_high = true, r.claimed_above = false, r.boundary = t.threshold;
      break;
    case Compare::smaller_gap:
      r.claimed_above = false, r.pairwise = false;
      r.value = [](const std::vector<double>& a, const std::vector<double>& b) { return (a[0] - a[1]) - (b[0] - b[1]); };
      return r;
  }
  const bool two = t.compare != Compare::at_least && t.compare != Compare::at_most;
  r.value = [a_high = r.a_high, b_high = r.b_high, two](const std::vector<double>& a, const std::vector<double>& b) {
    return two ? extreme(a, a_high) - extreme(b, b_high) : extreme(a, a_high);
  };
  return r;
}

// A figure's point and its replicates.
struct Track {
  double point = NAN;
  std::vector<double> reps;
  // Replicates without a value (a figure not defined for the test) are no evidence.
  Interval interval(const Settings& s) {
    reps.erase(std::remove_if(reps.begin(), reps.end(), [](double x) { return std::isnan(x); }), reps.end());
    std::sort(reps.begin(), reps.end());
    const double tail = 0.5 * (1.0 - s.confidence);
    return {point, quantile(reps, tail), quantile(reps, 1.0 - tail)};
  }
};

// Strata matched by name; without a common one, all units of each side as one.
double improvement(const detail::Sample& x, const detail::Sample& y, bool higher) {
  Strata xs, ys;
  for (size_t i = 0; i < x.strata.size(); ++i) {
    for (size_t j = 0; j < y.strata.size(); ++j) {
      if (x.strata[i] == y.strata[j]) xs.push_back(x.values[i]), ys.push_back(y.values[j]);
    }
  }
  if (xs.empty()) {
    xs.emplace_back(), ys.emplace_back();
    for (const auto& v : x.values) xs[0].insert(xs[0].end(), v.begin(), v.end());
    for (const auto& v : y.values) ys[0].insert(ys[0].end(), v.begin(), v.end());
  }
  return higher ? probability_of_improvement(xs, ys) : probability_of_improvement(ys, xs);
}

// Every aggregate a test reports, on the original data (r = null) or a replicate.
struct Figures {
  std::vector<double> a, b;               // the test's aggregate per operand
  std::vector<double> mean, iqm, t_star;  // per operand, a's then b's
  double value = NAN, improvement = NAN;
};
Figures figures_of(const std::vector<Operand>& a, const std::vector<Operand>& b, const Test& t, const Rule& rule,
                   std::pair<size_t, size_t> pair, detail::Resampler* r) {
  Figures f;
  std::vector<detail::Sample> samples;
  for (const auto* side : {&a, &b}) {
    for (const Operand& o : *side) {
      samples.push_back(detail::sample(o.parts, r));
      (side == &a ? f.a : f.b).push_back(aggregate(samples.back().values, t.aggregate));
      f.mean.push_back(aggregate(samples.back().values, Aggregate::mean));
      f.iqm.push_back(aggregate(samples.back().values, Aggregate::iqm));
      f.t_star.push_back(o.t_star.empty() ? NAN : aggregate(detail::sample(o.t_star, r).values, Aggregate::mean));
    }
  }
  f.value = rule.value(f.a, f.b);
  if (rule.pairwise && !b.empty() && a[pair.first].parts.size() == 1 && b[pair.second].parts.size() == 1) {
    f.improvement = improvement(samples[pair.first], samples[a.size() + pair.second], rule.improvement_higher);
  }
  return f;
}

// "mean success: max(A, B) - C": what the test's value is.
std::string statement(const Test& t, const Rule& rule, const std::vector<Operand>& a, const std::vector<Operand>& b) {
  auto term = [](const std::vector<Operand>& ops, bool high) {
    if (ops.size() == 1) return ops[0].label;
    std::vector<std::string> labels;
    for (const auto& o : ops) labels.push_back(o.label);
    return std::string(high ? "max(" : "min(") + joined(labels) + ")";
  };
  const char* aggregates[] = {"mean", "IQM", "median"};
  std::string s = std::string(aggregates[int(t.aggregate)]) + " " + t.a.metric.label() + ": ";
  if (t.compare == Compare::smaller_gap) {
    return s + "(" + a[0].label + " - " + a[1].label + ") - (" + b[0].label + " - " + b[1].label + ")";
  }
  s += term(a, rule.a_high);
  if (b.empty()) return s;
  s += " - " + term(b, rule.b_high);
  if (t.b.metric.label() != t.a.metric.label()) s += " (" + t.b.metric.label() + ")";
  return s;
}

size_t arg_extreme(const std::vector<double>& v, bool high) {
  auto it = high ? std::max_element(v.begin(), v.end()) : std::min_element(v.begin(), v.end());
  return size_t(it - v.begin());
}

// Seed units when every operand's configuration has two seeds or more, else episodes.
std::string operands_of(const Test& t, const Table& table, SideCells& a, SideCells& b, std::string& unit,
                        size_t& fewest) {
  const bool two = t.compare != Compare::at_least && t.compare != Compare::at_most;
  for (bool by_episode : {false, true}) {
    a = {}, b = {};
    const std::vector<std::string> set =
        t.compare == Compare::best_of_set ? t.a.configurations : std::vector<std::string>{};
    std::string why = build(t.a, table, {}, by_episode, a);
    if (why.empty() && two) why = build(t.b, table, set, by_episode, b);
    if (!why.empty()) return why;
    fewest = SIZE_MAX;
    for (const auto& c : a.store) fewest = std::min(fewest, c->seeds.size());
    for (const auto& c : b.store) fewest = std::min(fewest, c->seeds.size());
    unit = by_episode ? "episode" : "seed";
    if (fewest >= 2) return "";
  }
  return "";
}

void describe(const std::vector<Operand>& ops, const Side& side, size_t offset, std::vector<Track>& mean,
              std::vector<Track>& iqm, std::vector<Track>& star, const Settings& s, TestResult& out) {
  for (size_t i = 0; i < ops.size(); ++i) {
    Figure f;
    f.operand = ops[i].label;
    f.metric = side.metric.label();
    std::set<std::string> seeds;
    for (const Cells* c : ops[i].parts) {
      for (const auto& x : c->seeds) seeds.insert(c->configuration + "/" + x);
      f.episodes += c->episodes.size();
      f.episodes_before_where += c->episodes_before_where;
    }
    f.seeds = seeds.size();
    f.mean = mean[offset + i].interval(s);
    f.iqm = iqm[offset + i].interval(s);
    if (!ops[i].t_star.empty()) f.t_star = star[offset + i].interval(s);
    out.figures.push_back(f);
  }
}

TestResult evaluate_test(const Test& t, const Table& table, const Settings& s, common::Rng rng) {
  TestResult out;
  SideCells a, b;
  out.reason = operands_of(t, table, a, b, out.unit, out.fewest_seeds);
  if (!out.reason.empty()) return out;
  const Rule rule = rule_of(t);
  out.boundary = rule.boundary, out.claimed_above = rule.claimed_above,
  out.statement = statement(t, rule, a.operands, b.operands);
  Figures point = figures_of(a.operands, b.operands, t, rule, {0, 0}, nullptr);
  const std::pair<size_t, size_t> pair = {arg_extreme(point.a, rule.a_high),
                                          point.b.empty() ? 0 : arg_extreme(point.b, rule.b_high)};
  point = figures_of(a.operands, b.operands, t, rule, pair, nullptr);
  const size_t n = point.mean.size();
  Track value{point.value, {}}, poi{point.improvement, {}};
  std::vector<Track> mean(n), iqm(n), star(n);
  for (size_t i = 0; i < n; ++i)
    mean[i].point = point.mean[i], iqm[i].point = point.iqm[i], star[i].point = point.t_star[i];
  detail::Resampler resampler(rng);
  for (int r = 0; r < s.resamples; ++r) {
    resampler.next();
    const Figures f = figures_of(a.operands, b.operands, t, rule, pair, &resampler);
    value.reps.push_back(f.value);
    poi.reps.push_back(f.improvement);
    for (size_t i = 0; i < n; ++i)
      mean[i].reps.push_back(f.mean[i]), iqm[i].reps.push_back(f.iqm[i]), star[i].reps.push_back(f.t_star[i]);
  }
  out.value = value.interval(s);
  if (!std::isnan(point.improvement)) out.probability_of_improvement = poi.interval(s);
  describe(a.operands, t.a, 0, mean, iqm, star, s, out);
  describe(b.operands, t.b, a.operands.size(), mean, iqm, star, s, out);
  std::set<std::string> seeds, episodes;
  for (const auto* side : {&a, &b}) {
    for (const Operand& o : side->operands) {
      for (const Cells* c : o.parts) {
        for (const auto& x : c->seeds) seeds.insert(c->configuration + "/" + x);
        for (const auto& x : c->episodes) episodes.insert(c->configuration + "/" + x);
      }
    }
  }
  out.seeds = seeds.size(), out.episodes = episodes.size();
  const bool above = out.value.lo > rule.boundary, below = out.value.hi < rule.boundary;
  out.verdict = (rule.claimed_above ? above : below)   ? Verdict::supported
                : (rule.claimed_above ? below : above) ? Verdict::contradicted
                                                       : Verdict::inconclusive;
  return out;
}

}  // namespace

std::vector<ClaimResult> evaluate(const ClaimsFile& file, const Table& table) {
  std::vector<ClaimResult> results;
  for (const Claim& c : file.claims) {
    ClaimResult r;
    r.claim = &c;
    for (size_t i = 0; i < c.tests.size(); ++i) {
      r.tests.push_back(evaluate_test(c.tests[i], table, file.statistics,
                                      common::Rng(file.statistics.seed, "claims-bootstrap/" + c.id, i)));
    }
    auto any = [&](Verdict v) {
      return std::any_of(r.tests.begin(), r.tests.end(), [&](const TestResult& t) { return t.verdict == v; });
    };
    // A conjunction: one contradicted part contradicts it; it is supported only when every part is.
    r.verdict = any(Verdict::contradicted)    ? Verdict::contradicted
                : any(Verdict::not_evaluated) ? Verdict::not_evaluated
                : any(Verdict::inconclusive)  ? Verdict::inconclusive
                                              : Verdict::supported;
    results.push_back(std::move(r));
  }
  return results;
}

}  // namespace claims
