// The paper's claims as data (experiments/claims/README.md): a TOML claims
// file, statistics across training seeds (mean, IQM, stratified bootstrap,
// probability of improvement) and one evaluator that gives every claim a
// verdict from a plain table of episodes.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace claims {

// ---- The data table ------------------------------------------------------------
// One episode: its stratum of the bootstrap and its metric values. A metric
// that is not defined for the episode (f(t*) of a random-mode episode, the
// time to goal of a collision) is absent.
struct Episode {
  std::string stratum;   // the scenario, or "human mode N" for random-mode episodes
  int human_mode = 0;    // 1-4 random modes; 5 the demonstration's behaviour (scenario episodes)
  std::string scenario;  // empty for random-mode episodes
  std::map<std::string, double> values;
};
// One training seed of a configuration (a run): the unit of the statistics.
struct Run {
  std::string seed;
  std::vector<Episode> episodes;
};
struct Configuration {
  std::string name;       // "VAE-HA", or "VAE-HA/no_human" for an ablation
  bool ablation = false;  // left out of implicit configuration lists ("every other", "all")
  std::vector<Run> runs;
};
struct Table {
  std::vector<Configuration> configurations;
};

// The metric names a claims file may use (README: definitions).
const std::vector<std::string>& metric_names();

// ---- The claims file -------------------------------------------------------------
enum class Op { at_least, above, at_most, below };  // >=, >, <=, <
struct Condition {
  std::string metric;
  Op op = Op::at_least;
  double value = 0.0;
  bool holds(double x) const;
};
// A metric, or with `indicator` the per-episode 0/1 value of "metric OP value"
// (its mean is the share of episodes for which the condition holds).
struct Metric {
  std::string name;
  std::optional<Condition> indicator;
  std::string label() const;
};
enum class Episodes { all, random, scenario };
struct Population {
  Episodes episodes = Episodes::all;
  std::vector<int> human_modes;        // empty: any
  std::vector<std::string> scenarios;  // empty: any
  std::optional<Condition> where;      // a sub-population, e.g. t_star >= 0.5
  bool ablations = false;              // implicit configuration lists include ablations
};
enum class Combine { one, every, pooled };
// One side of a comparison: configurations under a metric and a population.
// every: each configuration must satisfy the comparison; pooled: their runs
// form one population. `all`: every configuration of the table in the
// population (instead of `configurations`).
struct Side {
  Combine combine = Combine::one;
  std::vector<std::string> configurations;
  bool all = false;
  Metric metric;
  Population population;
};
// smaller_gap: a and b are [FIRST, SECOND] each; the claim is that a's
// first-minus-second difference is below b's (a held-out scene's gap to the
// training scenes, issue 37).
enum class Compare { best_of_set, less, greater, not_worse, at_least, at_most, smaller_gap };
enum class Aggregate { mean, iqm, median };
// One comparison. best_of_set: a = the set, b = the others (all by default),
// `higher_is_better` from best = "highest". not_worse: "a is not worse than b
// by more than margin" with `higher_is_better` from better = "higher".
struct Test {
  Compare compare = Compare::less;
  Aggregate aggregate = Aggregate::mean;
  Side a, b;
  bool higher_is_better = true;
  double margin = 0.0;
  double threshold = 0.0;
  int line = 0;
};
struct Claim {
  std::string id, text, paper;
  std::vector<Test> tests;  // the claim's comparison, then its [[claim.also]]: all must hold
  int line = 0;
};
struct Settings {
  int resamples = 10000;
  double confidence = 0.95;
  uint64_t seed = 1;
};
struct ClaimsFile {
  std::string path;
  Settings statistics;
  std::vector<Claim> claims;
};

// Every problem of a file, each "FILE:LINE: KEY: problem"; what() joins them by newlines.
class ClaimsError : public std::runtime_error {
 public:
  explicit ClaimsError(std::vector<std::string> errors);
  const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::vector<std::string> errors_;
};

ClaimsFile load_claims(const std::string& path);
ClaimsFile parse_claims(std::string_view text, const std::string& file_name);

// ---- Statistics ------------------------------------------------------------------
struct Interval {
  double point = 0.0, lo = 0.0, hi = 0.0;
};
// Scores by stratum: scores[k] holds the units (seeds, or episodes) of stratum k.
using Strata = std::vector<std::vector<double>>;
double mean(const std::vector<double>& v);
double iqm(std::vector<double> v);  // trims floor(n/4) at each end (rliable's IQM)
double median(std::vector<double> v);
double aggregate(const Strata& scores, Aggregate how);  // over all units of all strata
// The percentile interval of `aggregate` over resamples that draw each
// stratum's units with replacement, keeping the strata's sizes.
Interval stratified_bootstrap(const Strata& scores, Aggregate how, const Settings& settings, uint64_t stream);
// P(X > Y) (Agarwal et al. 2021): per stratum the share of pairs (x, y) with
// x > y, ties counting one half, averaged over the strata both have.
double probability_of_improvement(const Strata& x, const Strata& y);
// The p-quantile of sorted values, linear between order statistics.
double quantile(const std::vector<double>& sorted, double p);

// ---- Verdicts --------------------------------------------------------------------
enum class Verdict { supported, contradicted, inconclusive, not_evaluated };
std::string to_string(Verdict v);

// One operand of a test (a configuration, or a pooled set): its aggregates.
struct Figure {
  std::string operand;
  std::string metric;
  size_t seeds = 0, episodes = 0;
  size_t episodes_before_where = 0;  // in the population before its sub-population condition
  Interval mean, iqm;
  std::optional<Interval> t_star;  // beside every f(t*) figure: the same episodes' mean t*
};
struct TestResult {
  Verdict verdict = Verdict::not_evaluated;
  std::string reason;     // why not evaluated
  std::string statement;  // what `value` is, e.g. "VAE-ND - min(VAE-HA, VAE-HU)"
  std::string unit;       // "seed", or "episode" when a configuration has one seed
  Interval value;         // the claim's statistic and its interval
  double boundary = 0.0;  // the claim holds when value is above (below) it
  bool claimed_above = true;
  std::optional<Interval> probability_of_improvement;  // of the deciding pair, in the claim's direction
  size_t seeds = 0, episodes = 0;                      // behind the whole test
  size_t fewest_seeds = 0;                             // of one configuration: few seeds, too narrow an interval
  std::vector<Figure> figures;
};
struct ClaimResult {
  const Claim* claim = nullptr;
  Verdict verdict = Verdict::not_evaluated;
  std::vector<TestResult> tests;
};
std::vector<ClaimResult> evaluate(const ClaimsFile& file, const Table& table);
// The results as the report draws them (README: "Output").
std::string results_json(const ClaimsFile& file, const std::vector<ClaimResult>& results);

// ---- The aggregate table ------------------------------------------------------------
// Every configuration x population (random modes, scenarios) x metric with
// episodes: mean and IQM over the units with their intervals, t* beside f(t*).
struct AggregateRow {
  std::string configuration;
  std::string population;  // "random" or "scenario"
  std::string unit;        // "seed", or "episode" with one seed
  Figure figure;
};
std::vector<AggregateRow> aggregate_table(const Table& table, const Settings& settings);
std::string aggregates_json(const Settings& settings, const std::vector<AggregateRow>& rows);

// ---- From the evaluation jobs' episodes (for the analysis stage) ----------------
// One episode as the analysis stage has it after reading an eval job's
// episodes.json and computing its metrics.
struct EvaluatedEpisode {
  int human_mode = 0;         // scenario episodes: 5
  std::string scenario;       // empty for random-mode episodes
  std::string outcome;        // "success", "collision" or "timeout"
  std::string collided_with;  // "wall", "furniture", "human" (collisions only)
  std::optional<double> t_star, f_t_star_m, frechet_m, discrete_frechet_m;
  std::map<std::string, double> social;  // path_length_m, time_to_goal_s, ... (metric_names())
};
// All episodes of one evaluation run: configuration (the eval job's
// `evaluated_as`), training seed, and whether it is an ablation.
struct EvaluatedRun {
  std::string configuration;
  std::string seed;
  bool ablation = false;
  std::vector<EvaluatedEpisode> episodes;
};
// Runs of the same configuration and seed (random-mode and scenario jobs) merge.
Table make_table(const std::vector<EvaluatedRun>& runs);
// load_claims + make_table + evaluate + results_json.
std::string evaluate_claims_file(const std::string& claims_path, const std::vector<EvaluatedRun>& runs);

}  // namespace claims
