// The paper's claims file through the analysis stage's entry point: every
// claim gets the verdict worked out by hand on a complete synthetic
// evaluation, and a claim whose configuration is missing is "not evaluated"
// while the others still are.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <nlohmann/json.hpp>

#include "claims/claims.h"

namespace {

const char* kPaperClaims = PERNAV_SOURCE_DIR "/experiments/claims/paper.toml";

// The synthetic evaluation is deterministic, so that every claim's verdict
// and value can be worked out by hand (below, per claim). A configuration has
// three seeds; per seed, 8 random-mode episodes in each human mode 1-4 and 3
// scenario episodes in each of four scenarios. In a cell (seed x mode or
// scenario) of n episodes with k successes, episode i is a success when
// i < k, else failure j = i - k is a timeout when j % 3 == 2 and a collision
// otherwise, with the human for j == 0 (furniture after), so a cell with
// failures has more collisions than timeouts. Scenario episode i has
// t* = {0.3, 0.6, 0.95}[i] and f(t*) = f + 0.01 seed + 0.001 i.
struct Synthetic {
  std::string name;
  int random_successes[3];  // of 8, per seed (-1: no random-mode runs, an ablation)
  int scenario_successes;   // of 3
  double f;                 // f(t*) base
};
const Synthetic kSynthetic[] = {
    //                              seed0 seed1 seed2  scn    f
    {"VAE-HA",                   {6, 6, 6},    2, 0.10},  // success 0.75, collision 0.25
    {"VAE-HU",                   {5, 5, 5},    2, 0.20},  // 0.625, 0.25 (2 of 8), timeout 1 of 8
    {"VAE-NG",                   {5, 6, 7},    2, 0.15},  // 0.625 / 0.75 / 0.875; collision 0.25 / 0.25 / 0.125
    {"VAE-ND",                   {3, 3, 3},    1, 0.40},  // 0.375, collision 4 of 8 = 0.5
    {"LSTM-HP",                  {2, 2, 2},    1, 0.40},  // 0.25, collision 4 of 8 = 0.5
    {"VAE-FOV-120",              {4, 4, 4},    2, 0.25},  // 0.5, collision 3 of 8 = 0.375
    {"VAE-HA/opposite_human",    {-1, -1, -1}, 2, 0.30},  // scenario: success 2/3, human collision 1/3
    {"VAE-HA/no_human",          {-1, -1, -1}, 3, 0.30},  // scenario: no failure
};

claims::EvaluatedEpisode episode(int mode, const std::string& scenario, int i, int successes, int seed, double f) {
  claims::EvaluatedEpisode e;
  e.human_mode = mode;
  e.scenario = scenario;
  const int j = i - successes;
  e.outcome = j < 0 ? "success" : j % 3 == 2 ? "timeout" : "collision";
  if (e.outcome == "collision") e.collided_with = j == 0 ? "human" : "furniture";
  if (!scenario.empty()) {
    e.t_star = std::array{0.3, 0.6, 0.95}[size_t(i)];
    e.f_t_star_m = f + 0.01 * seed + 0.001 * i;
    e.frechet_m = *e.f_t_star_m + 0.2;
    e.discrete_frechet_m = *e.frechet_m + 0.01;
  }
  e.social = {{"path_length_m", 2.0 + 0.5 * i}, {"intimate_share", 0.01 * i}};
  return e;
}

// Random-mode and scenario jobs of each configuration and seed, as the analysis reads them.
std::vector<claims::EvaluatedRun> evaluation(const std::vector<std::string>& skip = {}) {
  const char* scenarios[] = {"couch_static", "desk_static", "armchair_encounter", "room_entrance"};
  std::vector<claims::EvaluatedRun> runs;
  for (const auto& c : kSynthetic) {
    if (std::find(skip.begin(), skip.end(), c.name) != skip.end()) continue;
    const bool ablation = c.name.find('/') != std::string::npos;
    for (int s = 0; s < 3; ++s) {
      const std::string seed = "seed" + std::to_string(s);
      if (!ablation) {
        runs.push_back({c.name, seed, false, {}});
        for (int mode = 1; mode <= 4; ++mode) {
          for (int i = 0; i < 8; ++i) runs.back().episodes.push_back(episode(mode, "", i, c.random_successes[s], s, c.f));
        }
      }
      runs.push_back({c.name, seed, ablation, {}});
      for (const char* sc : scenarios) {
        for (int i = 0; i < 3; ++i) runs.back().episodes.push_back(episode(5, sc, i, c.scenario_successes, s, c.f));
      }
    }
  }
  return runs;
}

// A claim's verdict and the point value of each of its tests, worked out by
// hand from kSynthetic. A configuration's mean is over its (seed, stratum)
// scores; a seed's scores are alike in every stratum, so a resampled mean lies
// between the configuration's lowest and highest seed. Where every seed of
// the configurations involved scores alike the interval is the point.
struct Expected {
  const char* id;
  const char* verdict;
  std::vector<double> values;
};
const Expected kExpected[] = {
    // best of {HA 0.75, HU 0.625, NG 0.625..0.875} - best of {ND 0.375, LSTM 0.25,
    // FOV 0.5}: HA alone keeps it >= 0.75 - 0.5 = 0.25 in every resample.
    {"best_success", "supported", {0.25}},
    // ND 0.375 - min(HA 0.75, HU 0.625, NG >= 0.625) = -0.25 < 0 in every resample.
    {"nd_less_success", "supported", {-0.25}},
    // f on t* >= 0.5 (episodes 1, 2: f + 0.01 seed + 0.0015): HA 0.1115 (at most
    // 0.1215 by seed) - min of the others, NG 0.1615 (at least 0.1515): < -0.03.
    {"ha_smallest_f", "supported", {0.1115 - 0.1615}},
    // ND and LSTM-HP have the same f (0.4115, seeds 0.4015..0.4215), drawn apart:
    // ND - max(others) is 0 at the point and either sign across resamples.
    {"nd_largest_f", "inconclusive", {0.0}},
    // HA's share of t* >= 0.9 is 1 of 3 in every cell: 1/3 < 0.5.
    {"t_star_followed", "contradicted", {1.0 / 3}},
    // Every (seed, stratum) unit with failures has more collisions than timeouts
    // and none has fewer, so the pooled difference is > 0 in every resample.
    // Sum of (C - T) / n over the 168 units: random (12 units per configuration)
    // HA 12 x 2/8, HU 12 x 1/8, NG 4 x (1 + 2 + 1)/8, ND 12 x 3/8, LSTM 12 x 2/8,
    // FOV 12 x 2/8 = 17; scenario (12 units each) 5 configurations x 12 x 1/3
    // (k = 2) + ND, LSTM 2 x 12 x 2/3 (k = 1) + no_human 0 = 36.
    {"collisions_over_timeouts", "supported", {53.0 / 168}},
    // min(HA 0.25, HU 0.25, NG 0.125..0.25) - min(ND 0.5, LSTM 0.5, FOV 0.375):
    // at most 0.25 - 0.375 < 0. Point: NG (2 + 2 + 1) / 24 - 0.375.
    {"lowest_collision", "supported", {5.0 / 24 - 0.375}},
    // HA scenario 2/3 - HA random 0.75 = -1/12 in every seed: mode 5 is not best.
    {"demo_behaviour_best", "contradicted", {2.0 / 3 - 0.75}},
    // HA collision 0.25 - FOV 0.375 = -0.125 < margin 0.05.
    {"fov_no_better", "supported", {-0.125}},
    // LSTM 0.25 - min(HA, HU, NG) 0.625 = -0.375.
    {"lstm_less_success", "supported", {-0.375}},
    // NG (0.625 + 0.75 + 0.875) / 3 - HA 0.75 = 0 at the point; a resample of NG's
    // seeds falls to 0.625 or 0.7083 (4 of 27 draws), below -0.05, or rises as
    // far above: the interval holds -0.05.
    {"ng_not_worse", "inconclusive", {0.0}},
    // opposite_human: per scenario cell 1 human collision of 3 (< 0.5) and 2
    // successes of 3 (> 0.5): both parts supported.
    {"gives_way", "supported", {1.0 / 3, 2.0 / 3}},
};

TEST(PaperClaims, EveryClaimIsDecided) {
  const auto j = nlohmann::json::parse(claims::evaluate_claims_file(kPaperClaims, evaluation()));
  ASSERT_EQ(j["claims"].size(), 12u);
  ASSERT_EQ(std::size(kExpected), 12u);
  EXPECT_EQ(j["statistics"]["resamples"], 10000);
  for (size_t i = 0; i < j["claims"].size(); ++i) {
    const auto& c = j["claims"][i];
    const Expected& want = kExpected[i];
    ASSERT_EQ(c["id"], want.id);
    EXPECT_EQ(c["verdict"], want.verdict) << c.dump(1);
    ASSERT_EQ(c["tests"].size(), want.values.size()) << c["id"];
    for (size_t k = 0; k < want.values.size(); ++k) {
      const auto& t = c["tests"][k];
      EXPECT_NEAR(t["value"]["point"].get<double>(), want.values[k], 1e-12) << c["id"] << " test " << k;
      EXPECT_EQ(t["unit"], "seed") << c["id"];
      EXPECT_EQ(t["fewest_seeds"], 3) << c["id"];
      EXPECT_NE(t["summary"].get<std::string>().find("3 seeds: the interval is narrower"), std::string::npos);
      EXPECT_GT(t["seeds"].get<int>(), 0);
      EXPECT_LE(t["value"]["ci"][0].get<double>(), t["value"]["ci"][1].get<double>());
    }
  }
  // gives_way: both parts of the conjunction are supported on their own.
  EXPECT_EQ(j["claims"][11]["tests"][0]["verdict"], "supported");
  EXPECT_EQ(j["claims"][11]["tests"][1]["verdict"], "supported");
  // f(t*) figures carry t* and the episodes the sub-population kept.
  const auto& f = j["claims"][2]["tests"][0]["figures"][0];
  EXPECT_EQ(f["operand"], "VAE-HA");
  EXPECT_TRUE(f["t_star"]["point"].is_number());
  EXPECT_EQ(f["episodes"], 24);  // t* >= 0.5: episodes 1 and 2 of each scenario cell
  EXPECT_EQ(f["episodes_before_where"], 36);
  // "Every other configuration" leaves the ablations out: VAE-HA against five.
  EXPECT_EQ(j["claims"][2]["tests"][0]["figures"].size(), 6u);
  // Collisions against timeouts pools everything, ablations too.
  EXPECT_EQ(j["claims"][5]["tests"][0]["episodes"], 6 * 3 * (32 + 12) + 2 * 3 * 12);
}

TEST(PaperClaims, MissingConfigurationsAreNotEvaluated) {
  const auto j = nlohmann::json::parse(
      claims::evaluate_claims_file(kPaperClaims, evaluation({"VAE-FOV-120", "VAE-HA/opposite_human"})));
  for (const auto& c : j["claims"]) {
    const bool missing = c["id"] == "fov_no_better" || c["id"] == "gives_way";
    EXPECT_EQ(c["verdict"] == "not evaluated", missing) << c["id"];
    EXPECT_EQ(c["holds"].is_null(), missing || c["verdict"] == "inconclusive") << c["id"];
  }
  EXPECT_EQ(j["claims"][8]["tests"][0]["reason"], "no collision episodes of VAE-FOV-120 in the population");
  EXPECT_EQ(claims::evaluate_claims_file(kPaperClaims, {}).find("\"supported\""), std::string::npos);
}

TEST(PaperClaims, TableFromEpisodes) {
  claims::EvaluatedEpisode e;
  e.human_mode = 2;
  e.outcome = "collision";
  e.collided_with = "human";
  e.social = {{"mean_jerk", 1.5}};
  claims::EvaluatedEpisode s = e;
  s.human_mode = 5, s.scenario = "couch_static", s.outcome = "success", s.t_star = 0.8;
  const claims::Table t =
      claims::make_table({{"A", "seed0", false, {e}}, {"A", "seed0", false, {s}}, {"A", "seed1", false, {e}}});
  ASSERT_EQ(t.configurations.size(), 1u);
  ASSERT_EQ(t.configurations[0].runs.size(), 2u);
  const auto& eps = t.configurations[0].runs[0].episodes;
  ASSERT_EQ(eps.size(), 2u);
  EXPECT_EQ(eps[0].stratum, "human mode 2");
  EXPECT_EQ(eps[0].values.at("collision_human"), 1.0);
  EXPECT_EQ(eps[0].values.at("collision_wall"), 0.0);
  EXPECT_EQ(eps[0].values.at("success"), 0.0);
  EXPECT_EQ(eps[0].values.at("mean_jerk"), 1.5);
  EXPECT_EQ(eps[0].values.count("t_star"), 0u);
  EXPECT_EQ(eps[1].stratum, "couch_static");
  EXPECT_EQ(eps[1].values.at("t_star"), 0.8);
  EXPECT_EQ(eps[1].values.at("collision_human"), 0.0);
}

}  // namespace
