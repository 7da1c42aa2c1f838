// The evaluator: the seed bootstrap by hand, every comparison kind in its
// three verdicts, "not evaluated" for missing data, one seed, f(t*) with t*,
// sub-populations, conjunctions and the JSON.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "claims/claims.h"
#include "table.h"

namespace {
using claims::Verdict;
using claims_test::config;
using claims_test::near;
using claims_test::one_claim;

claims::TestResult run(const std::string& body, const claims::Table& t) {
  const claims::ClaimsFile f = one_claim(body);
  return claims::evaluate(f, t).at(0).tests.at(0);
}

// Seeds are drawn as whole runs. Seed 0 scores (0, 10) in the two strata,
// seed 1 (1, 20): row means 5 and 10.5. A resample of two rows has mean 5,
// 7.75 or 10.5 with probabilities 1/4, 1/2, 1/4, so the 80 % interval is
// [5, 10.5] (resampling each stratum apart would give [5.25, 10.25]).
TEST(Evaluate, SeedBootstrapByHand) {
  const claims::Table t{{config("A", {{{0}, {10}}, {{1}, {20}}})}};
  const claims::ClaimsFile f = one_claim("metric = \"success\"\ncompare = \"at_least\"\na = \"A\"\nthreshold = 4.9\n",
                                         "resamples = 20000\nconfidence = 0.8");
  const claims::TestResult r = claims::evaluate(f, t).at(0).tests.at(0);
  EXPECT_EQ(r.unit, "seed");
  EXPECT_DOUBLE_EQ(r.value.point, 7.75);
  EXPECT_DOUBLE_EQ(r.value.lo, 5.0);
  EXPECT_DOUBLE_EQ(r.value.hi, 10.5);
  EXPECT_EQ(r.verdict, Verdict::supported);
  EXPECT_EQ(r.seeds, 2u);
  EXPECT_EQ(r.episodes, 4u);
  ASSERT_EQ(r.figures.size(), 1u);
  EXPECT_DOUBLE_EQ(r.figures[0].iqm.point, 5.5);  // cells {0, 1, 10, 20}: mean(1, 10)
  EXPECT_FALSE(r.probability_of_improvement.has_value());
}

TEST(Evaluate, LessAndGreater) {
  const claims::Table t{{near("A", 0.2), near("B", 0.8), near("C", 0.2)}};
  const std::string m = "metric = \"success\"\n";
  EXPECT_EQ(run(m + "compare = \"less\"\na = \"A\"\nb = \"B\"\n", t).verdict, Verdict::supported);
  EXPECT_EQ(run(m + "compare = \"less\"\na = \"B\"\nb = \"A\"\n", t).verdict, Verdict::contradicted);
  EXPECT_EQ(run(m + "compare = \"less\"\na = \"A\"\nb = \"C\"\n", t).verdict, Verdict::inconclusive);
  EXPECT_EQ(run(m + "compare = \"greater\"\na = \"B\"\nb = [\"A\", \"C\"]\n", t).verdict, Verdict::supported);
  EXPECT_EQ(run(m + "compare = \"greater\"\na = [\"A\", \"B\"]\nb = \"C\"\n", t).verdict, Verdict::inconclusive);
  const claims::TestResult r = run(m + "compare = \"greater\"\na = \"A\"\nb = \"B\"\n", t);
  EXPECT_EQ(r.verdict, Verdict::contradicted);
  EXPECT_NEAR(r.value.point, -0.6, 1e-12);
  EXPECT_EQ(r.statement, "mean success: A - B");
  ASSERT_TRUE(r.probability_of_improvement.has_value());
  EXPECT_DOUBLE_EQ(r.probability_of_improvement->point, 0.0);  // no seed of A beats a seed of B
}

TEST(Evaluate, BestOfSet) {
  const claims::Table t{{near("A", 0.5), near("B", 0.7), near("C", 0.3), near("D", 0.7), near("D/no_human", 0.99)}};
  const std::string m = "metric = \"success\"\ncompare = \"best_of_set\"\n";
  // The ablation is not one of "every other configuration".
  const claims::TestResult r = run(m + "set = [\"A\", \"B\"]\nbest = \"highest\"\nothers = [\"C\"]\n", t);
  EXPECT_EQ(r.verdict, Verdict::supported);
  EXPECT_NEAR(r.value.point, 0.4, 1e-12);
  EXPECT_DOUBLE_EQ(r.probability_of_improvement->point, 1.0);
  const claims::TestResult tie = run(m + "set = [\"A\", \"B\"]\nbest = \"highest\"\n", t);
  EXPECT_EQ(tie.verdict, Verdict::inconclusive);  // D is as good
  EXPECT_EQ(tie.statement, "mean success: max(A, B) - max(C, D)");
  EXPECT_EQ(run(m + "set = [\"A\", \"C\"]\nbest = \"highest\"\n", t).verdict, Verdict::contradicted);
  EXPECT_EQ(run(m + "set = [\"C\"]\nbest = \"lowest\"\n", t).verdict, Verdict::supported);
  EXPECT_EQ(run(m + "set = [\"B\"]\nbest = \"lowest\"\n", t).verdict, Verdict::contradicted);
  const claims::TestResult with_ablations =
      run(m + "set = [\"B\"]\nbest = \"highest\"\npopulation = { ablations = true }\n", t);
  EXPECT_EQ(with_ablations.verdict, Verdict::contradicted);
  EXPECT_EQ(with_ablations.figures.size(), 5u);
}

TEST(Evaluate, NotWorse) {
  const claims::Table t{{near("A", 0.75), near("B", 0.8), near("C", 0.5), near("D", 0.7)}};
  const std::string m = "metric = \"success\"\ncompare = \"not_worse\"\nmargin = 0.1\n";
  EXPECT_EQ(run(m + "better = \"higher\"\na = \"A\"\nb = \"B\"\n", t).verdict, Verdict::supported);
  EXPECT_EQ(run(m + "better = \"higher\"\na = \"C\"\nb = \"B\"\n", t).verdict, Verdict::contradicted);
  EXPECT_EQ(run(m + "better = \"higher\"\na = \"D\"\nb = \"B\"\n", t).verdict, Verdict::inconclusive);
  // Lower is better: B's rate is not above A's by more than 0.1.
  const claims::TestResult r = run(m + "better = \"lower\"\na = \"B\"\nb = \"A\"\n", t);
  EXPECT_EQ(r.verdict, Verdict::supported);
  EXPECT_DOUBLE_EQ(r.boundary, 0.1);
  EXPECT_FALSE(r.claimed_above);
  EXPECT_EQ(run(m + "better = \"lower\"\na = \"B\"\nb = \"C\"\n", t).verdict, Verdict::contradicted);
}

TEST(Evaluate, Thresholds) {
  const claims::Table t{{near("A", 0.95)}};
  const std::string m = "metric = \"success\"\na = \"A\"\n";
  EXPECT_EQ(run(m + "compare = \"at_least\"\nthreshold = 0.9\n", t).verdict, Verdict::supported);
  EXPECT_EQ(run(m + "compare = \"at_least\"\nthreshold = 0.99\n", t).verdict, Verdict::contradicted);
  EXPECT_EQ(run(m + "compare = \"at_least\"\nthreshold = 0.95\n", t).verdict, Verdict::inconclusive);
  EXPECT_EQ(run(m + "compare = \"at_most\"\nthreshold = 0.99\n", t).verdict, Verdict::supported);
  EXPECT_EQ(run(m + "compare = \"at_most\"\nthreshold = 0.9\n", t).verdict, Verdict::contradicted);
  // The median of the cells: three seeds at 0 and two at 1 in both strata.
  const claims::Table split{{config("M", {{{0}, {0}}, {{0}, {0}}, {{0}, {0}}, {{1}, {1}}, {{1}, {1}}})}};
  const claims::TestResult r =
      run("metric = \"success\"\na = \"M\"\naggregate = \"median\"\ncompare = \"at_most\"\nthreshold = 0.5\n", split);
  EXPECT_DOUBLE_EQ(r.value.point, 0.0);
  EXPECT_NEAR(r.figures[0].mean.point, 0.4, 1e-12);
}

TEST(Evaluate, MissingDataIsNotEvaluated) {
  const claims::Table t{{near("A", 0.2), near("B", 0.8)}};
  const claims::TestResult missing =
      run("metric = \"success\"\ncompare = \"less\"\na = \"A\"\nb = [\"B\", \"Z\"]\n", t);
  EXPECT_EQ(missing.verdict, Verdict::not_evaluated);
  EXPECT_EQ(missing.reason, "no success episodes of Z in the population");
  // Present, but without episodes in the population or for the metric.
  EXPECT_EQ(
      run("metric = \"success\"\npopulation = { episodes = \"scenario\" }\ncompare = \"less\"\na = \"A\"\nb = \"B\"\n",
          t)
          .verdict,
      Verdict::not_evaluated);
  EXPECT_EQ(run("metric = \"t_star\"\ncompare = \"at_least\"\na = \"A\"\nthreshold = 0\n", t).verdict,
            Verdict::not_evaluated);
  // No other configuration to beat.
  const claims::TestResult alone =
      run("metric = \"success\"\ncompare = \"best_of_set\"\nset = [\"A\", \"B\"]\nbest = \"highest\"\n", t);
  EXPECT_EQ(alone.verdict, Verdict::not_evaluated);
  EXPECT_EQ(alone.reason, "no configuration has success episodes in the population");
  EXPECT_EQ(run("metric = \"success\"\ncompare = \"less\"\na = \"A\"\nb = \"B\"\n", claims::Table{}).verdict,
            Verdict::not_evaluated);
}

// With one seed the units are the episodes, resampled within their strata.
TEST(Evaluate, OneSeedUsesTheEpisodes) {
  const claims::Table t{{config("A", {{{0, 0, 0, 1}, {0, 0, 1, 0}}}), config("B", {{{1, 1, 1, 1}, {1, 0, 1, 1}}})}};
  const claims::ClaimsFile f = one_claim("metric = \"success\"\ncompare = \"less\"\na = \"A\"\nb = \"B\"\n");
  const auto results = claims::evaluate(f, t);
  const claims::TestResult& r = results.at(0).tests.at(0);
  EXPECT_EQ(r.unit, "episode");
  EXPECT_EQ(r.seeds, 2u);
  EXPECT_EQ(r.episodes, 16u);
  EXPECT_NEAR(r.value.point, 0.25 - 0.875, 1e-12);
  EXPECT_LT(r.value.lo, r.value.point);
  EXPECT_GT(r.value.hi, r.value.point);
  const auto j = nlohmann::json::parse(claims::results_json(f, results));
  EXPECT_EQ(j["claims"][0]["tests"][0]["unit"], "episode");
  EXPECT_NE(j["claims"][0]["ours"].get<std::string>().find("one seed: interval over episodes"), std::string::npos);
}

claims::Configuration frechet_config(const std::string& name, const std::vector<std::pair<double, double>>& t_f) {
  claims::Configuration c{name, false, {}};
  for (int s = 0; s < 2; ++s) {
    claims::Run run{std::string("seed").append(std::to_string(s)), {}};
    for (const auto& [t_star, f] : t_f) {
      run.episodes.push_back({"couch", 5, "couch", {{"t_star", t_star}, {"f_t_star_m", f + 0.01 * s}}});
    }
    c.runs.push_back(run);
  }
  return c;
}

// Leaving at once (t* = 0.05) gives a small f; the sub-population keeps the
// episodes that followed, and every f figure carries its t*.
TEST(Evaluate, FrechetCarriesTStarAndSubPopulations) {
  const claims::Table t{
      {frechet_config("A", {{0.9, 0.10}, {0.95, 0.12}}), frechet_config("B", {{0.05, 0.01}, {0.9, 0.15}})}};
  const std::string m = "metric = \"f_t_star_m\"\ncompare = \"best_of_set\"\nset = [\"A\"]\nbest = \"lowest\"\n";
  const claims::TestResult all = run(m, t);
  EXPECT_EQ(all.verdict, Verdict::contradicted);
  ASSERT_TRUE(all.figures[1].t_star.has_value());
  EXPECT_NEAR(all.figures[1].t_star->point, 0.475, 1e-12);
  const claims::TestResult followed =
      run(m + "population = { episodes = \"scenario\", where = \"t_star >= 0.5\" }\n", t);
  EXPECT_EQ(followed.verdict, Verdict::supported);
  EXPECT_EQ(followed.figures[1].episodes, 2u);
  EXPECT_EQ(followed.figures[1].episodes_before_where, 4u);
  EXPECT_NEAR(followed.figures[1].t_star->point, 0.9, 1e-12);
  // The share of episodes with t* >= 0.9: A 1, B 1/2.
  const claims::TestResult share =
      run("metric = \"t_star >= 0.9\"\ncompare = \"at_least\"\na = \"B\"\nthreshold = 0.5\n", t);
  EXPECT_DOUBLE_EQ(share.value.point, 0.5);
  EXPECT_EQ(share.verdict, Verdict::inconclusive);
  EXPECT_FALSE(share.figures[0].t_star.has_value());
}

TEST(Evaluate, PopulationsAndPooling) {
  claims::Configuration a = near("A", 0.9);
  const claims::Configuration scen = config("A", {{{0.2}}, {{0.25}}, {{0.3}}}, "success", true);
  for (size_t s = 0; s < 3; ++s)
    a.runs[s].episodes.insert(a.runs[s].episodes.end(), scen.runs[s].episodes.begin(), scen.runs[s].episodes.end());
  const claims::Table t{{a}};
  const claims::TestResult r =
      run("metric = \"success\"\ncompare = \"less\"\na = { config = \"A\", population = { episodes = \"scenario\" } }\n"
          "b = { config = \"A\", population = { episodes = \"random\" } }\n",
          t);
  EXPECT_EQ(r.verdict, Verdict::supported);
  EXPECT_NEAR(r.value.point, 0.25 - 0.9, 1e-12);
  // Pooled over configurations, two metrics on the same episodes.
  claims::Configuration x = near("X", 0.3, "collision"), y = near("Y/no_human", 0.1, "collision");
  for (auto* c : {&x, &y}) {
    for (auto& run : c->runs) {
      for (auto& e : run.episodes) e.values["timeout"] = 0.2;
    }
  }
  const claims::Table both{{x, y}};
  const std::string pooled =
      "metric = \"collision\"\ncompare = \"greater\"\na = { pool = \"all\" }\nb = { pool = \"all\", metric = "
      "\"timeout\" }\n";
  const claims::TestResult main_only = run(pooled, both);
  EXPECT_EQ(main_only.figures[0].operand, "pooled(X)");
  EXPECT_EQ(main_only.verdict, Verdict::supported);
  const claims::TestResult with_ablations = run(pooled + "population = { ablations = true }\n", both);
  EXPECT_EQ(with_ablations.figures[0].operand, "pooled(X, Y/no_human)");
  EXPECT_EQ(with_ablations.verdict, Verdict::inconclusive);  // (0.3 + 0.1) / 2 = 0.2
  EXPECT_EQ(with_ablations.episodes, 40u);
  EXPECT_FALSE(with_ablations.probability_of_improvement.has_value());
}

TEST(Evaluate, ConjunctionOfTests) {
  const claims::Table t{{near("A", 0.8)}};
  auto verdict = [&](double first, double second) {
    char body[256];
    std::snprintf(body, sizeof body,
                  "metric = \"success\"\ncompare = \"at_least\"\na = \"A\"\nthreshold = %g\n[[claim.also]]\n"
                  "metric = \"success\"\ncompare = \"at_most\"\na = \"A\"\nthreshold = %g\n",
                  first, second);
    return claims::evaluate(one_claim(body), t).at(0).verdict;
  };
  EXPECT_EQ(verdict(0.5, 0.9), Verdict::supported);
  EXPECT_EQ(verdict(0.8, 0.9), Verdict::inconclusive);
  EXPECT_EQ(verdict(0.5, 0.5), Verdict::contradicted);
  EXPECT_EQ(verdict(0.8, 0.5), Verdict::contradicted);
}

TEST(Evaluate, SameInputSameOutput) {
  const claims::Table t{{near("A", 0.2), near("B", 0.25)}};
  const claims::ClaimsFile f = one_claim("metric = \"success\"\ncompare = \"less\"\na = \"A\"\nb = \"B\"\n");
  EXPECT_EQ(claims::results_json(f, claims::evaluate(f, t)), claims::results_json(f, claims::evaluate(f, t)));
}

}  // namespace

namespace {

// The aggregate table uses the claims' units: the hand case of
// SeedBootstrapByHand, one seed over episodes, and t* beside f(t*).
TEST(Aggregates, EveryConfigurationPopulationAndMetric) {
  claims::Table t{{config("A", {{{0}, {10}}, {{1}, {20}}}), config("B", {{{0, 1, 1, 1}}})}};
  t.configurations.push_back(frechet_config("F", {{0.9, 0.1}, {0.2, 0.3}}));
  const claims::Settings s{20000, 0.8, 1};
  const auto rows = claims::aggregate_table(t, s);
  ASSERT_EQ(rows.size(), 4u);  // A success, B success, F t_star and f_t_star_m
  EXPECT_EQ(rows[0].configuration, "A");
  EXPECT_EQ(rows[0].population, "random");
  EXPECT_EQ(rows[0].unit, "seed");
  EXPECT_DOUBLE_EQ(rows[0].figure.mean.point, 7.75);
  EXPECT_DOUBLE_EQ(rows[0].figure.mean.lo, 5.0);
  EXPECT_DOUBLE_EQ(rows[0].figure.mean.hi, 10.5);
  EXPECT_EQ(rows[1].unit, "episode");
  EXPECT_DOUBLE_EQ(rows[1].figure.mean.point, 0.75);
  EXPECT_EQ(rows[2].population, "scenario");
  EXPECT_EQ(rows[2].figure.metric, "t_star");
  EXPECT_FALSE(rows[2].figure.t_star.has_value());
  EXPECT_EQ(rows[3].figure.metric, "f_t_star_m");
  ASSERT_TRUE(rows[3].figure.t_star.has_value());
  EXPECT_NEAR(rows[3].figure.t_star->point, 0.55, 1e-12);
  const auto j = nlohmann::json::parse(claims::aggregates_json(s, rows));
  EXPECT_EQ(j["rows"].size(), 4u);
  EXPECT_EQ(j["statistics"]["resamples"], 20000);
  EXPECT_EQ(j["rows"][3]["t_star"]["point"], rows[3].figure.t_star->point);
}

}  // namespace

namespace {

// (A - A/held_out) - (B - B/held_out): A's gap 0.1 against B's 0.3.
TEST(Evaluate, SmallerGap) {
  const claims::Table t{{near("A", 0.8), near("A/held_out", 0.7), near("B", 0.9), near("B/held_out", 0.6),
                         near("C", 0.85), near("C/held_out", 0.75)}};
  const std::string m = "metric = \"success\"\ncompare = \"smaller_gap\"\n";
  const claims::TestResult r = run(m + "a = [\"A\", \"A/held_out\"]\nb = [\"B\", \"B/held_out\"]\n", t);
  EXPECT_EQ(r.verdict, Verdict::supported);
  EXPECT_NEAR(r.value.point, -0.2, 1e-12);
  EXPECT_EQ(r.statement, "mean success: (A - A/held_out) - (B - B/held_out)");
  EXPECT_FALSE(r.probability_of_improvement.has_value());
  EXPECT_EQ(r.figures.size(), 4u);
  EXPECT_EQ(run(m + "a = [\"B\", \"B/held_out\"]\nb = [\"A\", \"A/held_out\"]\n", t).verdict, Verdict::contradicted);
  EXPECT_EQ(run(m + "a = [\"A\", \"A/held_out\"]\nb = [\"C\", \"C/held_out\"]\n", t).verdict, Verdict::inconclusive);
  EXPECT_EQ(run(m + "a = [\"A\", \"A/held_out\"]\nb = [\"D\", \"D/held_out\"]\n", t).verdict, Verdict::not_evaluated);
}

}  // namespace
