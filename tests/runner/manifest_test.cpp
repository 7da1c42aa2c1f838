#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "engine/manifest.h"
#include "job_names.h"
#include "pipeline/pipeline.h"
#include "plan.h"
#include "settings.h"
#include "stage_settings.h"

namespace fs = std::filesystem;
using runner::load_manifest;
using runner::Manifest;
using runner::ManifestError;

namespace {

class ManifestTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pernav_manifest_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "scenes");
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path write(const std::string& name, const std::string& text) {
    fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p;
  }

  // The problems of loading a manifest that must fail.
  std::vector<std::string> problems(const fs::path& file, const std::vector<std::string>& overrides = {}) {
    try {
      load_manifest(file, overrides);
    } catch (const ManifestError& e) {
      return e.problems();
    }
    ADD_FAILURE() << "expected errors in " << file;
    return {};
  }

  fs::path dir_;
};

bool contains(const std::vector<std::string>& list, const std::string& needle) {
  for (const auto& s : list) {
    if (s.find(needle) != std::string::npos) return true;
  }
  return false;
}

}  // namespace

TEST_F(ManifestTest, ValidManifestHasValuesAndDefaults) {
  auto f = write("m.toml", "[run]\nname = \"x\"\nseed = 5\n[sim]\nepisodes = 2\n");
  Manifest m = load_manifest(f);
  EXPECT_EQ(m.get<std::string>("run.name"), "x");
  EXPECT_EQ(m.get<int>("run.seed"), 5);
  EXPECT_EQ(m.get<int>("sim.max_steps"), 150);  // the default
  EXPECT_EQ(m.values().at("run.seed").line, 3);
}

TEST_F(ManifestTest, UnknownKeyNamesFileLineAndSuggests) {
  auto f = write("m.toml", "[run]\nname = \"x\"\n\n[sim]\nepisodez = 2\n");
  auto p = problems(f);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find(f.string() + ":5: sim.episodez: unknown key"), std::string::npos) << p[0];
  EXPECT_NE(p[0].find("did you mean 'sim.episodes'"), std::string::npos) << p[0];
}

TEST_F(ManifestTest, WrongTypesAndRangesAreAllReportedTogether) {
  auto f = write("m.toml",
                 "[run]\nname = 3\nseed = -1\n[sim]\nepisodes = 1.5\nhuman_modes = [1, 7]\n"
                 "camera_hfov_deg = \"wide\"\n");
  auto p = problems(f);
  EXPECT_EQ(p.size(), 5u);
  EXPECT_TRUE(contains(p, ":2: run.name: expected a string"));
  EXPECT_TRUE(contains(p, ":3: run.seed: out of range"));
  EXPECT_TRUE(contains(p, ":5: sim.episodes: expected an integer"));
  EXPECT_TRUE(contains(p, ":6: sim.human_modes: list element: out of range: 7 > 4"));
  EXPECT_TRUE(contains(p, ":7: sim.camera_hfov_deg: expected a number"));
}

TEST_F(ManifestTest, SyntaxErrorNamesLine) {
  auto f = write("m.toml", "[run]\nname = \"x\"\nseed = = 3\n");
  auto p = problems(f);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find(f.string() + ":3:"), std::string::npos) << p[0];
}

TEST_F(ManifestTest, MissingPathIsAnError) {
  auto f = write("m.toml", "[scenes]\ndir = \"nowhere\"\n");
  auto p = problems(f);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find(":2: scenes.dir: no such file or folder"), std::string::npos) << p[0];
}

TEST_F(ManifestTest, IncludesMergeAndTheIncludingFileWins) {
  write("base.toml", "[run]\nname = \"base\"\nseed = 9\n[sim]\nepisodes = 4\n");
  auto f = write("m.toml", "include = [\"base.toml\"]\n[run]\nname = \"top\"\n");
  Manifest m = load_manifest(f);
  EXPECT_EQ(m.get<std::string>("run.name"), "top");
  EXPECT_EQ(m.get<int>("run.seed"), 9);
  EXPECT_NE(m.values().at("run.seed").file.find("base.toml"), std::string::npos);
}

TEST_F(ManifestTest, IncludeCycleIsAnError) {
  write("a.toml", "include = [\"b.toml\"]\n");
  write("b.toml", "include = [\"a.toml\"]\n");
  auto p = problems(dir_ / "a.toml");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find("include: cycle: a.toml -> b.toml -> a.toml"), std::string::npos) << p[0];
}

TEST_F(ManifestTest, MissingIncludeIsAnError) {
  auto f = write("m.toml", "include = [\"gone.toml\"]\n");
  auto p = problems(f);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find(f.string() + ":1: include: no such file"), std::string::npos) << p[0];
}

TEST_F(ManifestTest, OverridesWinAndAreValidated) {
  auto f = write("m.toml", "[run]\nseed = 1\n");
  Manifest m = load_manifest(f, {"run.seed=42", "run.name=bare_word", "sim.human_modes=[2,3]"});
  EXPECT_EQ(m.get<int>("run.seed"), 42);
  EXPECT_EQ(m.get<std::string>("run.name"), "bare_word");
  EXPECT_EQ(m.get<std::vector<int>>("sim.human_modes"), (std::vector<int>{2, 3}));
  auto p = problems(f, {"run.sed=3", "sim.episodes=x"});
  EXPECT_EQ(p.size(), 2u);
  EXPECT_TRUE(contains(p, "command line (--set): run.sed: unknown key"));
  EXPECT_TRUE(contains(p, "command line (--set): sim.episodes: expected an integer"));
}

TEST_F(ManifestTest, ArraysOfTablesAreRejectedWithTheirLine) {
  auto f = write("m.toml", "[run]\nname = \"x\"\n[sim]\nhuman_modes = [{a = 1}]\n");
  auto p = problems(f);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_NE(p[0].find(":4: sim.human_modes: arrays of tables"), std::string::npos) << p[0];
}

TEST_F(ManifestTest, CanonicalTextChangesWithAnyValue) {
  auto f = write("m.toml", "[run]\nseed = 1\n");
  const std::string a = load_manifest(f).canonical();
  const std::string b = load_manifest(f, {"run.seed=2"}).canonical();
  EXPECT_NE(a, b);
  EXPECT_EQ(a, load_manifest(f).canonical());
}

TEST_F(ManifestTest, PlannedFileRefusesAFileChangedSincePlanning) {
  write("s.toml", "name = \"x\"\n");
  const nlohmann::json ref = {{"file", "s.toml"}, {"sha256", runner::sha256_file(dir_ / "s.toml")}};
  EXPECT_EQ(runner::planned_file(ref, dir_), dir_ / "s.toml");
  write("s.toml", "name = \"y\"\n");
  try {
    runner::planned_file(ref, dir_);
    ADD_FAILURE() << "a changed file was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("s.toml: file changed since the job was planned"), std::string::npos)
        << e.what();
  }
}

TEST_F(ManifestTest, ManifestNamedWithoutAFolderResolvesAgainstTheWorkingDirectory) {
  write("scenes/a.toml", "");
  write("m.toml", "[scenes]\ndir = \"scenes\"\n");
  const fs::path before = fs::current_path();
  fs::current_path(dir_);
  Manifest m = load_manifest("m.toml");
  fs::current_path(before);
  EXPECT_TRUE(m.dir().is_absolute());
  EXPECT_EQ(fs::weakly_canonical(m.path("scenes.dir")), fs::weakly_canonical(dir_ / "scenes"));
}

// The analysis names its claims file by content hash, so editing the claims reruns it.
TEST_F(ManifestTest, AnalysisJobNamesTheClaimsFileByItsHash) {
  const fs::path experiments = fs::path(PERNAV_SOURCE_DIR) / "experiments";
  const runner::Graph g = runner::plan(load_manifest(experiments / "ci.toml"));
  const nlohmann::json& ref = g.at("analysis").params.at("claims");
  EXPECT_EQ(ref.at("file"), "claims/paper.toml");
  EXPECT_EQ(ref.at("sha256"), runner::sha256_file(experiments / "claims" / "paper.toml"));
}

TEST_F(ManifestTest, MalformedClaimsFileFailsPlanningWithFileAndLine) {
  const fs::path bad = write("bad_claims.toml", "[[claim]]\nid = \"x\"\ntext = \"t\"\n");
  const Manifest m = load_manifest(fs::path(PERNAV_SOURCE_DIR) / "experiments" / "ci.toml",
                                   {"analysis.claims=\"" + bad.string() + "\""});
  try {
    runner::plan(m);
    ADD_FAILURE() << "a malformed claims file was planned";
  } catch (const ManifestError& e) {
    EXPECT_TRUE(contains(e.problems(), "bad_claims.toml:1: claim[1].compare: missing key")) << e.what();
  }
}

TEST(JobNames, EvalSeedIndexIsTheTrainingSeedOfTheName) {
  EXPECT_EQ(runner::job_names::eval_seed_index(runner::job_names::eval("VAE-HA", 0)), 0);
  EXPECT_EQ(runner::job_names::eval_seed_index(runner::job_names::scenario_eval("VAE-HA", 12, "no_human")), 12);
  EXPECT_EQ(runner::job_names::eval_seed_index("eval/seedling/seed3/scenarios"), 3);
  EXPECT_THROW(runner::job_names::eval_seed_index("analysis"), std::invalid_argument);
}

// The typed settings (stage_settings.h): each key's default is the member's,
// which for the agent, the VAE, the predictor and the rewards is the library
// configuration's.
TEST(Settings, KeyDefaultsAreTheLibraryConfigurations) {
  auto default_of = [](const std::string& key) {
    for (const runner::KeySpec& k : runner::manifest_schema()) {
      if (k.path == key) return k.default_value;
    }
    ADD_FAILURE() << "no key " << key;
    return nlohmann::json();
  };
  const learn::Td3Config td3;
  EXPECT_EQ(default_of("train.lr_actor"), td3.lr_actor);
  EXPECT_EQ(default_of("train.lambda_bc"), td3.lambda_bc);
  EXPECT_EQ(default_of("train.hidden"), nlohmann::json(td3.hidden));
  EXPECT_EQ(default_of("train.replay_capacity"), td3.replay_capacity);
  EXPECT_EQ(default_of("vae.beta"), learn::VaeConfig{}.beta);
  EXPECT_EQ(default_of("predictor.pose_weight"), learn::PredictorConfig{}.pose_weight);
  EXPECT_EQ(default_of("reward.goal"), world2d::RewardParams::training().goal);
  EXPECT_EQ(default_of("reward.goal_demonstration"), world2d::RewardParams::demonstration().goal);
  // The data controller's own defaults, not the navigation controller's.
  EXPECT_EQ(default_of("datactl.lr_actor"), 1e-3);
  EXPECT_EQ(default_of("datactl.steps"), 20000);
}

TEST_F(ManifestTest, SettingsAreReadOnceIntoTheirStructs) {
  auto f = write("m.toml",
                 "[train]\nlambda_bc = 3\nupdates_per_step = 2\n[vae]\nlatent = 16\n[reward]\ncollision = -4\n"
                 "[controllers.A]\ngoal_distance = false\n");
  const runner::PipelineSettings s = runner::PipelineSettings::read(load_manifest(f));
  EXPECT_EQ(s.train.td3.lambda_bc, 3.0);
  EXPECT_EQ(s.train.loop.updates_per_step, 2);
  EXPECT_EQ(s.vae.config.latent, 16);
  // reward.collision is the training's and the demonstrations'.
  EXPECT_EQ(s.reward.training.collision, -4.0);
  EXPECT_EQ(s.reward.demonstration.collision, -4.0);
  ASSERT_EQ(s.controllers.count("A"), 1u);
  EXPECT_FALSE(s.controllers.at("A").goal_distance);
  EXPECT_TRUE(s.controllers.at("A").demonstrations);
}

// A job's td3 parameters read back into the same learn::Td3Config; q_filter
// stays out at its default (job keys planned before it existed).
TEST(Settings, Td3ParametersRoundTripAndOmitQFilterAtItsDefault) {
  learn::Td3Config c;
  c.lambda_bc = 0.5;
  c.hidden = {32, 16};
  nlohmann::json p;
  runner::settings::write_params(c, runner::td3_params(), p);
  EXPECT_FALSE(p.contains("q_filter"));
  EXPECT_EQ(p.at("lambda_bc"), 0.5);
  learn::Td3Config back;
  runner::settings::read_params(p, runner::td3_params(), back);
  EXPECT_EQ(back.lambda_bc, 0.5);
  EXPECT_EQ(back.hidden, (std::vector<int>{32, 16}));
  c.q_filter = true;
  runner::settings::write_params(c, runner::td3_params(), p);
  EXPECT_EQ(p.at("q_filter"), true);
  runner::settings::read_params(p, runner::td3_params(), back);
  EXPECT_TRUE(back.q_filter);
}

TEST(Settings, KeyOfNamesTheKeyOfAMember) {
  using runner::TrainSettings;
  EXPECT_EQ(runner::settings::key_of("train", runner::train_fields(), &TrainSettings::td3, &learn::Td3Config::lambda_bc),
            "train.lambda_bc");
  EXPECT_EQ(runner::settings::key_of("train", runner::train_fields(), &TrainSettings::human_modes), "train.human_modes");
  EXPECT_EQ(runner::settings::key_of("train", runner::train_fields(), &TrainSettings::validation,
                                     &runner::ValidationSpec::every_steps),
            "train.eval_every");
}

// The report's "changed from the paper" list: only keys whose default is the
// paper's value, and only where the manifest sets another.
TEST_F(ManifestTest, DeparturesFromThePaperAreThePapersKeysSetOtherwise) {
  using runner::settings::departures;
  // Steps and seeds are the reproduction's to choose, not the paper's.
  auto ours = write("ours.toml", "[run]\nname = \"x\"\n[train]\nsteps = 500\nseeds = 3\n");
  runner::PipelineSettings s = runner::PipelineSettings::read(load_manifest(ours));
  EXPECT_TRUE(departures("train", runner::train_fields(), s.train).empty());
  EXPECT_TRUE(departures("reward", runner::reward_fields(), s.reward).empty());

  auto changed = write("changed.toml",
                       "[run]\nname = \"x\"\n[train]\nlambda_bc = 1.0\nhindsight_goals = 4\ncritic_layer_norm = true\n"
                       "keep_best = true\n[reward]\ntimeout = -1.0\n");
  s = runner::PipelineSettings::read(load_manifest(changed));
  const auto train = departures("train", runner::train_fields(), s.train);
  ASSERT_EQ(train.size(), 4u);
  EXPECT_EQ(train[0].key, "train.lambda_bc");
  EXPECT_EQ(train[0].value, 1.0);
  EXPECT_EQ(train[0].paper, 2.5);
  EXPECT_EQ(train[1].key, "train.critic_layer_norm");
  EXPECT_EQ(train[2].key, "train.hindsight_goals");
  EXPECT_EQ(train[2].value, 4);
  EXPECT_EQ(train[2].paper, 0);
  EXPECT_EQ(train[3].key, "train.keep_best");  // the report names the actor the evaluation drove
  const auto reward = departures("reward", runner::reward_fields(), s.reward);
  ASSERT_EQ(reward.size(), 1u);
  EXPECT_EQ(reward[0].key, "reward.timeout");
  EXPECT_EQ(reward[0].paper, -2.5);

  // A configuration's own state (VAE-NG without d_G) is the paper's; a memory in the state is not.
  auto memory = write("memory.toml", "[run]\nname = \"x\"\n[controllers.VAE-NG]\ngoal_distance = false\n"
                                     "[controllers.VAE-M]\nmemory_lag_steps = 5\ntime_left = true\n"
                                     "obstacle_memory_steps = 10\n");
  s = runner::PipelineSettings::read(load_manifest(memory));
  EXPECT_TRUE(departures("controllers.VAE-NG", runner::controller_fields(), s.controllers.at("VAE-NG")).empty());
  const auto m = departures("controllers.VAE-M", runner::controller_fields(), s.controllers.at("VAE-M"));
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[0].key, "controllers.VAE-M.memory_lag_steps");
  EXPECT_EQ(m[0].value, 5);
  EXPECT_EQ(m[1].key, "controllers.VAE-M.time_left");
  EXPECT_EQ(m[1].value, true);
  EXPECT_EQ(m[2].key, "controllers.VAE-M.obstacle_memory_steps");
  EXPECT_EQ(m[2].value, 10);
}
