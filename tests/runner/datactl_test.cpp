// The TD3 obstacle-avoidance data controller (datactl.h) through run_local:
// planning, training, sim jobs driven by its policy, -j independence, replay
// of both kinds of episode, and that training makes it a better driver than
// the untrained network on a fixed seeded evaluation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "datactl.h"
#include "engine/manifest.h"
#include "pipeline/pipeline.h"
#include "plan.h"
#include "runner_process.h"

namespace fs = std::filesystem;
using nlohmann::json;
using runner_test::run;

namespace {

const fs::path kManifest = PERNAV_TEST_MANIFEST;

// One run of the test manifest with -j 2, shared by the tests below.
const fs::path& trained_run() {
  static const fs::path dir = [] {
    const fs::path d = runner_test::fresh_dir("pernav_datactl", "j2");
    const runner_test::Result r = run("run " + kManifest.string() + " --out " + d.string() + " --quiet -j 2");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return d;
  }();
  return dir;
}

}  // namespace

TEST(Datactl, PlansOneControllerJobThatEverySimJobDrivesWith) {
  const runner::Graph g = runner::plan(runner::load_manifest(kManifest));
  ASSERT_EQ(g.jobs().size(), 3u);
  const runner::Job& datactl = g.at("datactl");
  EXPECT_EQ(datactl.stage, "datactl");
  EXPECT_TRUE(datactl.inputs.empty());
  EXPECT_EQ(datactl.params.at("human_modes"), json({3, 4}));
  EXPECT_EQ(datactl.params.at("td3").at("lambda_bc"), 0.0);
  EXPECT_EQ(datactl.params.at("td3").at("batch_demo"), 0);
  for (const char* name : {"sim/office/mode3", "sim/office/mode4"}) {
    EXPECT_EQ(g.at(name).inputs, std::vector<std::string>{"datactl"});
    EXPECT_EQ(g.at(name).params.at("controller"), "td3");
  }
  // The scripted default plans no controller and leaves sim parameters (and
  // so their keys) as they were before the key existed.
  const runner::Graph scripted = runner::plan(runner::load_manifest(kManifest, {"sim.controller=\"scripted\""}));
  EXPECT_EQ(scripted.jobs().size(), 2u);
  EXPECT_EQ(scripted.find("datactl"), nullptr);
  EXPECT_FALSE(scripted.at("sim/office/mode3").params.contains("controller"));
  EXPECT_TRUE(scripted.at("sim/office/mode3").inputs.empty());
  // A controller parameter changes the sim jobs' keys through their input.
  const runner::Graph more = runner::plan(runner::load_manifest(kManifest, {"datactl.steps=7000"}));
  EXPECT_NE(more.at("datactl").key, datactl.key);
  EXPECT_NE(more.at("sim/office/mode3").key, g.at("sim/office/mode3").key);
}

// The data controller's terminal rewards are its own, so a search over the
// navigation controller's reward (runner tune) reuses datactl and the sim
// datasets; by default they are the paper's training values (Sec. III-D,
// c = 10: collision -c/2, goal +c/2, timeout -c/4).
TEST(Datactl, HasItsOwnRewardSoTheNavigationRewardLeavesItsKey) {
  const runner::Graph g = runner::plan(runner::load_manifest(kManifest));
  const json& reward = g.at("datactl").params.at("reward");
  EXPECT_EQ(reward.at("collision"), -5.0);
  EXPECT_EQ(reward.at("goal"), 5.0);
  EXPECT_EQ(reward.at("timeout"), -2.5);
  EXPECT_EQ(reward.at("demonstration_state_bonus"), 0.0);
  for (const char* navigation : {"reward.collision=-9.0", "reward.timeout=-1.0", "reward.goal=7.0"}) {
    const runner::Graph tuned = runner::plan(runner::load_manifest(kManifest, {navigation}));
    EXPECT_EQ(tuned.at("datactl").key, g.at("datactl").key) << navigation;
    EXPECT_EQ(tuned.at("sim/office/mode3").key, g.at("sim/office/mode3").key) << navigation;
  }
  const runner::Graph own = runner::plan(runner::load_manifest(kManifest, {"datactl.collision_reward=-9.0"}));
  EXPECT_EQ(own.at("datactl").params.at("reward").at("collision"), -9.0);
  EXPECT_NE(own.at("sim/office/mode3").key, g.at("sim/office/mode3").key);
}

TEST(Datactl, ResultsDoNotDependOnJobCount) {
  const fs::path dir = runner_test::fresh_dir("pernav_datactl", "j1");
  const runner_test::Result r = run("run " + kManifest.string() + " --out " + dir.string() + " --quiet -j 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto hashes = runner_test::content_hashes(dir);
  EXPECT_EQ(hashes.size(), 3u);
  EXPECT_EQ(hashes, runner_test::content_hashes(trained_run()));
  fs::remove_all(dir);
}

TEST(Datactl, TrainingAndPolicyEpisodesReplayBitExact) {
  // Every episode of the training log and of both sim jobs' logs (the
  // manifest plans sim/office/mode3 and mode4, 2 episodes each).
  const fs::path train_log = runner_test::artifact_of(trained_run(), "datactl", "episodes.mcap");
  ASSERT_FALSE(train_log.empty());
  const std::string episodes = runner::read_file(train_log.parent_path() / "episodes.csv");
  const int count = int(std::count(episodes.begin(), episodes.end(), '\n')) - 1;
  ASSERT_GT(count, 10);
  std::vector<std::pair<fs::path, int>> logs{{train_log, count}};
  for (const auto& e : fs::directory_iterator(trained_run() / "artifacts" / "sim")) {
    EXPECT_TRUE(fs::exists(e.path() / "episodes.mcap")) << e.path() << ": a sim job without its log";
    logs.emplace_back(e.path() / "episodes.mcap", 2);
  }
  EXPECT_EQ(logs.size(), 3u);
  for (const auto& [log, n] : logs) {
    const runner_test::Result r = run("replay " + log.string() + " --all");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    const std::string all = std::to_string(n) + " of " + std::to_string(n) + " episodes bit-exact (";
    EXPECT_EQ(r.output.rfind(all, 0), 0u) << log << ":\n" << r.output;
  }
}

TEST(Datactl, TrainedControllerBeatsTheUntrainedNetwork) {
  const fs::path ckpt = runner_test::artifact_of(trained_run(), "datactl", "agent.ckpt");
  ASSERT_FALSE(ckpt.empty());
  const runner::TrainedDatactl trained = runner::load_datactl(ckpt.parent_path(), kManifest.parent_path());
  learn::Td3Agent untrained(trained.spec.train.td3);  // the same initial weights, never updated
  // 10 episodes each with a static and with no human, from a seed no training episode used.
  auto evaluate = [&](const runner::Controller& c) { return runner::evaluate_datactl(trained.spec, 424242, 10, c); };
  const runner::DatactlRates after = evaluate(runner::datactl_controller(*trained.agent, trained.spec));
  const runner::DatactlRates before = evaluate(runner::datactl_controller(untrained, trained.spec));
  const runner::DatactlRates scripted = evaluate({});
  ASSERT_EQ(after.episodes, 20);
  std::printf("of 20 episodes: trained %d success %d collision %d timeout; untrained %d/%d/%d; scripted %d/%d/%d\n",
              after.success, after.collision, after.timeout, before.success, before.collision, before.timeout,
              scripted.success, scripted.collision, scripted.timeout);
  // Measured at this budget: trained 13 successes and 2 collisions, the
  // untrained network 0 and 19 (it drives straight into the walls). The
  // bars leave room for a changed stream.
  EXPECT_GE(after.success, before.success + 6);
  EXPECT_LE(after.collision, before.collision - 8);
}
