// The paper's claims file through the analysis stage's entry point: every
// claim is decided on a complete synthetic evaluation, and a claim whose
// configuration is missing is "not evaluated" while the others still are.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "claims/claims.h"
#include "common/rng.h"

namespace {

const char* kPaperClaims = PERNAV_SOURCE_DIR "/experiments/claims/paper.toml";

claims::EvaluatedEpisode episode(common::Rng& rng, int mode, const std::string& scenario, double skill) {
  claims::EvaluatedEpisode e;
  e.human_mode = mode;
  e.scenario = scenario;
  const double u = rng.uniform();
  e.outcome = u < skill ? "success" : u < skill + 0.7 * (1 - skill) ? "collision" : "timeout";
  if (e.outcome == "collision") e.collided_with = rng.bernoulli(0.3) ? "human" : "furniture";
  if (!scenario.empty()) {
    e.t_star = rng.uniform(0.3, 1.0);
    e.f_t_star_m = rng.uniform(0.05, 0.5) * (1.5 - skill);
    e.frechet_m = *e.f_t_star_m + 0.2;
    e.discrete_frechet_m = *e.frechet_m + 0.01;
  }
  e.social = {{"path_length_m", rng.uniform(2, 6)}, {"intimate_share", rng.uniform(0, 0.1)}};
  return e;
}

// Random-mode and scenario jobs of each configuration and seed, as the analysis reads them.
std::vector<claims::EvaluatedRun> evaluation(const std::vector<std::string>& skip = {}) {
  const std::vector<std::pair<std::string, double>> configs = {{"VAE-HA", 0.7},
                                                               {"VAE-HU", 0.65},
                                                               {"VAE-NG", 0.68},
                                                               {"VAE-ND", 0.4},
                                                               {"LSTM-HP", 0.35},
                                                               {"VAE-FOV-120", 0.6},
                                                               {"VAE-HA/opposite_human", 0.6},
                                                               {"VAE-HA/no_human", 0.8}};
  const char* scenarios[] = {"couch_static", "desk_static", "armchair_encounter", "room_entrance"};
  common::Rng rng(5, "paper-claims-test");
  std::vector<claims::EvaluatedRun> runs;
  for (const auto& [name, skill] : configs) {
    if (std::find(skip.begin(), skip.end(), name) != skip.end()) continue;
    const bool ablation = name.find('/') != std::string::npos;
    for (int s = 0; s < 3; ++s) {
      const std::string seed = "seed" + std::to_string(s);
      if (!ablation) {
        runs.push_back({name, seed, false, {}});
        for (int mode = 1; mode <= 4; ++mode) {
          for (int i = 0; i < 8; ++i) runs.back().episodes.push_back(episode(rng, mode, "", skill));
        }
      }
      runs.push_back({name, seed, ablation, {}});
      for (const char* sc : scenarios) {
        for (int i = 0; i < 3; ++i) runs.back().episodes.push_back(episode(rng, 5, sc, skill));
      }
    }
  }
  return runs;
}

TEST(PaperClaims, EveryClaimIsDecided) {
  const auto j = nlohmann::json::parse(claims::evaluate_claims_file(kPaperClaims, evaluation()));
  ASSERT_EQ(j["claims"].size(), 12u);
  EXPECT_EQ(j["statistics"]["resamples"], 10000);
  for (const auto& c : j["claims"]) {
    EXPECT_NE(c["verdict"], "not evaluated") << c.dump(1);
    for (const auto& t : c["tests"]) {
      EXPECT_EQ(t["unit"], "seed") << c["id"];
      EXPECT_EQ(t["fewest_seeds"], 3) << c["id"];
      EXPECT_NE(t["summary"].get<std::string>().find("3 seeds: the interval is narrower"), std::string::npos);
      EXPECT_GT(t["seeds"].get<int>(), 0);
      EXPECT_LE(t["value"]["ci"][0].get<double>(), t["value"]["ci"][1].get<double>());
    }
  }
  // f(t*) figures carry t* and the episodes the sub-population kept.
  const auto& f = j["claims"][2]["tests"][0]["figures"][0];
  EXPECT_EQ(f["operand"], "VAE-HA");
  EXPECT_TRUE(f["t_star"]["point"].is_number());
  EXPECT_LT(f["episodes"].get<int>(), f["episodes_before_where"].get<int>());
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
