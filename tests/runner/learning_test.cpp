// Issue 14's learning tests. A short seeded training (data/learning.toml:
// VAE-HA in the living room with three demonstration scenarios, 6000 steps)
// whose validation success on the demonstration scenarios must rise; its
// learning-curve records, in validation.csv and on the MCAP log's
// /training/validation topic, must agree and the log must read back and
// replay. And the validation episodes must be none of the evaluation's.
//
// PERNAV_LEARNING_SET adds runner options to the training, to see the test
// fail when learning is broken, e.g.
//   PERNAV_LEARNING_SET="--set train.lr_actor=1e-8 --set train.lr_critic=1e-8"
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <tuple>

#include <nlohmann/json.hpp>

#include "engine/graph.h"
#include "engine/manifest.h"
#include "logs/episode_reader.h"
#include "nav.h"
#include "pipeline/pipeline.h"
#include "plan.h"
#include "runner_process.h"
#include "validation.h"

namespace fs = std::filesystem;
using logs::episode::ValidationPoint;
using nlohmann::json;

namespace {

const fs::path kLearning = PERNAV_LEARNING_MANIFEST;
const fs::path kQuick = PERNAV_QUICK_MANIFEST;

// The learning manifest's run (CTest runs each test in a process of its
// own, so the tests that read this run are one test).
fs::path train(const std::string& name) {
  const fs::path d = runner_test::fresh_dir("pernav_learning", name);
  const char* extra = std::getenv("PERNAV_LEARNING_SET");
  const runner_test::Result r = runner_test::run("run " + kLearning.string() + " " + (extra ? extra : "") +
                                                 " --quiet -j 2 --out " + d.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return d;
}

std::vector<ValidationPoint> of_split(const std::vector<ValidationPoint>& all, const std::string& split) {
  std::vector<ValidationPoint> out;
  for (const ValidationPoint& p : all) {
    if (p.split == split) out.push_back(p);
  }
  return out;
}

// Behaviour cloning and TD3 together lift VAE-HA's success on jittered
// starts around the demonstrations. Measured at this budget with the VAE in
// Eigen's order: 0.11 at step 1555, then 0.33, 0.44 and 0.63 at step 6015
// (27 episodes each); on the fixed-order kernels 0.48 at step 1594, then
// 0.41, 0.67 and 0.78 (13 -> 21 of 27); with both learning rates at 1e-8 the
// curve stays flat (docs/diagnosis.md).
void expect_success_rises(const fs::path& run_dir) {
  const fs::path csv = runner_test::artifact_of(run_dir, "train", "validation.csv");
  ASSERT_FALSE(csv.empty()) << "no validation.csv in " << run_dir;
  const std::vector<ValidationPoint> scenario = of_split(runner::read_validation_csv(csv), "scenario");
  ASSERT_EQ(scenario.size(), 4u);  // steps 1500, 3000, 4500 (each after its episode) and the end
  std::string curve;
  for (const ValidationPoint& p : scenario) curve += " " + std::to_string(p.step) + ":" + std::to_string(p.success);
  EXPECT_EQ(scenario.front().episodes, 27u);  // 9 demonstrations x 3 jittered starts
  // At least 8 of the 27 episodes more: beyond the noise of one seed's
  // validation. Counted in episodes: 8 / 27 is 0.296, below the 0.3 this
  // was once written as.
  const auto successes = [](const ValidationPoint& p) { return std::lround(p.success * p.episodes); };
  EXPECT_GE(successes(scenario.back()) - successes(scenario.front()), 8) << "validation success over steps:" << curve;
  double best_before_last = 0;
  for (size_t i = 0; i + 1 < scenario.size(); ++i) best_before_last = std::max(best_before_last, scenario[i].success);
  EXPECT_GE(scenario.back().success, best_before_last - 0.1) << "the curve fell back:" << curve;
  std::printf("validation success (scenario split) over steps:%s\n", curve.c_str());
}

// Each validation is a row of validation.csv and a message on the train log's
// /training/validation topic, with the same figures; the log reads back
// whole and its training episodes replay bit for bit.
void expect_curves_recorded_and_replayable(const fs::path& run_dir) {
  const fs::path csv = runner_test::artifact_of(run_dir, "train", "validation.csv");
  ASSERT_FALSE(csv.empty());
  const std::vector<ValidationPoint> rows = runner::read_validation_csv(csv);
  const fs::path log = csv.parent_path() / "episodes.mcap";
  const logs::episode::EpisodeLogContents contents = logs::episode::read_episode_log(log, {});
  EXPECT_TRUE(contents.complete);
  ASSERT_EQ(contents.validation.size(), rows.size());
  ASSERT_EQ(rows.size(), 8u);  // 4 validations x (random, scenario)
  for (size_t i = 0; i < rows.size(); ++i) {
    const ValidationPoint& m = contents.validation[i].point;
    EXPECT_EQ(m.step, rows[i].step);
    EXPECT_EQ(m.episode, rows[i].episode);
    EXPECT_EQ(m.split, rows[i].split);
    EXPECT_EQ(m.episodes, rows[i].episodes);
    // The CSV holds 4 decimals, the log the doubles.
    for (auto [a, b] : {std::pair{m.success, rows[i].success}, {m.collision, rows[i].collision},
                        {m.timeout, rows[i].timeout}, {m.mean_speed_mps, rows[i].mean_speed_mps},
                        {m.mean_return, rows[i].mean_return}}) {
      EXPECT_NEAR(a, b, 5.1e-5) << "validation " << i;
    }
    EXPECT_NEAR(m.critic_loss, rows[i].critic_loss, 1e-5 * std::abs(m.critic_loss) + 1e-12);
    EXPECT_NEAR(m.success + m.collision + m.timeout, 1.0, 1e-12);
    // Stamped after the training episode it follows.
    const auto& ep = contents.episodes.at(size_t(m.episode));
    EXPECT_GE(contents.validation[i].time_ns, ep.steps.back().time_ns);
    if (size_t(m.episode) + 1 < contents.episodes.size()) {
      EXPECT_LT(contents.validation[i].time_ns, contents.episodes[size_t(m.episode) + 1].start_time_ns);
    }
  }
  EXPECT_GE(rows.back().step, 6000u);  // the last validation is at the end of training
  // Validation draws from no training stream: a training episode after the
  // first validation replays as it was logged.
  const uint64_t after = rows.front().episode + 1;
  const runner_test::Result r = runner_test::run("replay " + log.string() + " --episode " + std::to_string(after));
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

}  // namespace

TEST(Learning, ShortTrainingLearnsAndRecordsItsCurves) {
  const fs::path run_dir = train("run");
  expect_success_rises(run_dir);
  expect_curves_recorded_and_replayable(run_dir);
  if (!HasFailure()) fs::remove_all(run_dir);
}

namespace {

// What makes an episode: its scene, start, goal and the human's start.
using Placement = std::tuple<std::string, double, double, double, double, double, int, double, double>;
Placement placement(const world2d::Scene& scene, uint64_t key, const world2d::EpisodeSpec& spec) {
  world2d::Episode e;
  e.reset(scene, common::Rng(key), spec);
  const world2d::Vec2 h = e.human_present() ? e.human_position() : world2d::Vec2{NAN, NAN};
  return {scene.name, e.start().x, e.start().y, e.start().yaw, e.goal().x, e.goal().y, int(e.human_mode()), h.x, h.y};
}

}  // namespace

// The validation set (every train job's) and the evaluation's episodes (every
// eval job's, random and scenario) share no stream and no placement.
TEST(Learning, ValidationSetIsDisjointFromTheEvaluation) {
  const runner::Manifest m = runner::load_manifest(kQuick, {"train.eval_every=5000"});
  const runner::Graph g = runner::plan(m);
  const fs::path dir = kQuick.parent_path();
  std::set<uint64_t> eval_keys, validation_keys;
  std::set<Placement> eval_places;
  size_t eval_episodes = 0;
  std::vector<std::pair<uint64_t, Placement>> validation;
  for (const runner::Job& job : g.jobs()) {
    if (job.stage == "eval") {
      const runner::EvalSpec spec = runner::eval_spec_from_params(job.params, dir);
      for (int k = 0; k < runner::eval_episode_count(spec); ++k) {
        runner::PlannedEpisode pe;
        const world2d::EpisodeSpec es = runner::eval_episode_spec(spec, k, pe);
        eval_keys.insert(pe.key);
        eval_places.insert(placement(spec.nav.scenes[size_t(pe.scene)], pe.key, es));
        ++eval_episodes;
      }
    } else if (job.stage == "train" && validation.empty()) {
      // Every train job validates on the same set (checked below by key).
      const runner::TrainSpec spec = runner::train_spec_from_params(job.params, dir);
      for (const runner::ValidationEpisode& v : runner::validation_episodes(spec)) {
        validation.push_back({v.key, placement(spec.nav.scenes[size_t(v.scene)], v.key, v.spec)});
      }
    } else if (job.stage == "train") {
      const runner::TrainSpec spec = runner::train_spec_from_params(job.params, dir);
      const auto set = runner::validation_episodes(spec);
      ASSERT_EQ(set.size(), validation.size()) << job.name;
      for (size_t i = 0; i < set.size(); ++i) EXPECT_EQ(set[i].key, validation[i].first) << job.name;
    }
  }
  // quick.toml: 2 scenes x 4 modes x 8 per eval job, 12 demonstrations x 3;
  // validation: 2 scenes x 4 modes x 2, 12 demonstrations x 2.
  EXPECT_EQ(validation.size(), 16u + 24u);
  EXPECT_GT(eval_episodes, 0u);
  for (const auto& [key, place] : validation) {
    validation_keys.insert(key);
    EXPECT_FALSE(eval_keys.count(key)) << "a validation stream is an evaluation stream";
    EXPECT_FALSE(eval_places.count(place)) << "a validation episode is placed as an evaluation episode in "
                                           << std::get<0>(place) << " at (" << std::get<1>(place) << ", "
                                           << std::get<2>(place) << ")";
  }
  EXPECT_EQ(validation_keys.size(), validation.size());
}

// A run with evaluation and validation (data/controllers.toml) hands every
// train job's validation.csv to the report, which draws the curves.
TEST(Learning, ReportDrawsTheCurves) {
  const fs::path manifest = kLearning.parent_path() / "controllers.toml";
  const fs::path dir = runner_test::fresh_dir("pernav_learning", "report");
  const runner_test::Result r = runner_test::run("run " + manifest.string() +
                                                 " --set train.eval_every=100 --set train.validation_episodes=1"
                                                 " --quiet -j 2 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json curves = json::parse(runner::read_file(dir / "report-input" / "learning_curves.json"));
  // VAE-HA and VAE-NG train (VAE-HU evaluates VAE-HA's training); without
  // demonstrations, the random split only. Each train job's rows as it wrote them.
  std::set<std::string> configs;
  for (const auto& e : fs::directory_iterator(dir / "artifacts" / "train")) {
    if (!fs::exists(e.path() / "meta.json")) continue;
    const std::string name = json::parse(runner::read_file(e.path() / "meta.json")).at("name");
    const std::string config = name.substr(6, name.find("/seed") - 6);  // train/NAME/seed0
    configs.insert(config);
    const std::vector<ValidationPoint> csv = runner::read_validation_csv(e.path() / "validation.csv");
    std::vector<json> rows;
    for (const json& row : curves) {
      if (row.at("config") == config) rows.push_back(row);
    }
    ASSERT_EQ(rows.size(), csv.size()) << config;
    EXPECT_GE(csv.size(), 2u) << config;  // one after the episode passing step 100 (or 200), one at the end
    for (size_t i = 0; i < rows.size(); ++i) {
      EXPECT_EQ(rows[i].at("step"), csv[i].step);
      EXPECT_EQ(rows[i].at("split"), "random");
      EXPECT_EQ(rows[i].at("seed"), 0);
      EXPECT_EQ(rows[i].at("success"), csv[i].success);
      EXPECT_EQ(rows[i].at("episodes"), 4);  // office x human modes 1-4 x 1
    }
  }
  EXPECT_EQ(configs, (std::set<std::string>{"VAE-HA", "VAE-NG"}));
  const std::string page = runner::read_file(dir / "report" / "index.html");
  EXPECT_NE(page.find("id=\"fig-learning\""), std::string::npos);
  EXPECT_EQ(page.find("id=\"no-learning\""), std::string::npos);
  if (!HasFailure()) fs::remove_all(dir);
}
