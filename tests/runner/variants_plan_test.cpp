// Planning variants of the ci manifest. The persona cross-evaluation (issue
// 33): a persona's controller learns from its own files, the paper's jobs
// keep their keys (so personas.toml reuses paper.toml's run), the personas
// job reads the rows' scenario evaluations, and a persona that changes a
// situation, or names no folder, is refused before anything runs, naming the
// file or key. Held-out scenes (issue 37): only the held-out evaluations read
// them; every other job keeps its key.
#include <gtest/gtest.h>

#include <filesystem>
#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include "engine/graph.h"
#include "pipeline/pipeline.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kExperiments = fs::path(PERNAV_SOURCE_DIR) / "experiments";

class PersonasPlan : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pernav_personas_plan_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // ci.toml with the shipped folders named absolutely, plus `extra`.
  fs::path manifest(const std::string& extra, const fs::path& personas_dir = kExperiments / "demonstrations/personas") {
    const fs::path f = dir_ / "m.toml";
    std::ofstream(f) << "include = [\"" << (kExperiments / "ci.toml").string() << "\"]\n"
                     << "[scenes]\ndir = \"" << (kExperiments / "scenes").string() << "\"\n"
                     << "[demos]\nindex = \"" << (kExperiments / "demonstrations/index.toml").string() << "\"\n"
                     << "[analysis]\nclaims = \"" << (kExperiments / "claims/paper.toml").string() << "\"\n"
                     << "[eval]\nscenes_dir = \"" << (kExperiments / "heldout-scenes").string() << "\"\n"
                     << "[personas]\ndir = \"" << personas_dir.string() << "\"\n"
                     << "claims = \"" << (kExperiments / "claims/personas.toml").string() << "\"\n"
                     << extra;
    return f;
  }

  // Copies of the shipped personas, opposite_side's room_entrance_1.toml with `from` replaced by `to`.
  fs::path edited_persona(const std::string& from, const std::string& to) {
    const fs::path root = dir_ / "personas";
    fs::create_directories(root);
    for (const char* persona : {"opposite_side", "wide_berth"}) {
      fs::copy(kExperiments / "demonstrations/personas" / persona, root / persona, fs::copy_options::recursive);
      // Inherited files are named relative to the persona's folder: point them at the shipped paper files again.
      const fs::path index = root / persona / "index.toml";
      std::string text = read(index);
      const std::string abs = (kExperiments / "demonstrations").string() + "/";
      for (size_t at = text.find("../../"); at != std::string::npos; at = text.find("../../", at + abs.size())) {
        text.replace(at, 6, abs);
      }
      std::ofstream(index) << text;
    }
    const fs::path file = root / "opposite_side/room_entrance_1.toml";
    std::string demo = read(file);
    const size_t at = demo.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) demo.replace(at, from.size(), to);
    std::ofstream(file) << demo;
    return root;
  }

  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    return {std::istreambuf_iterator<char>(in), {}};
  }

  std::string plan_error(const fs::path& m, const std::vector<std::string>& overrides = {}) {
    try {
      runner::plan(runner::load_manifest(m, overrides));
    } catch (const std::exception& e) {
      return e.what();
    }
    ADD_FAILURE() << "expected a planning error for " << m;
    return "";
  }

  fs::path dir_;
};

TEST_F(PersonasPlan, APersonasControllerLearnsFromItsOwnFilesAndThePapersJobsKeepTheirKeys) {
  // ci.toml as shipped, and without its persona controllers and matrix (the paper's run), side by side.
  std::string text = read(kExperiments / "ci.toml");
  for (const char* d : {"scenes", "heldout-scenes", "demonstrations", "claims"}) fs::create_symlink(kExperiments / d, dir_ / d);
  std::ofstream(dir_ / "with.toml") << text;
  const fs::path plain = dir_ / "plain.toml";
  std::ofstream(plain) << text.substr(0, text.find("[controllers.VAE-HA-opposite_side]"));
  const runner::Graph with = runner::plan(runner::load_manifest(dir_ / "with.toml"));
  const runner::Graph without = runner::plan(runner::load_manifest(plain));
  size_t compared = 0;
  for (const runner::Job& j : without.jobs()) {
    if (j.stage == "analysis") continue;  // it reads every evaluation, the persona rows' too
    const runner::Job* other = with.find(j.name);
    ASSERT_NE(other, nullptr) << j.name;
    EXPECT_EQ(other->key, j.key) << j.name;
    ++compared;
  }
  EXPECT_GT(compared, 30u);

  const runner::Job& demos = with.at("demos/with_goal_distance/persona_opposite_side");
  ASSERT_FALSE(demos.params.at("files").empty());
  size_t own = 0;
  for (const json& f : demos.params.at("files")) {
    own += f.at("file").get<std::string>().find("personas/opposite_side/") != std::string::npos;
  }
  EXPECT_EQ(own, 3u);  // room_entrance's three: ci's scenarios flip nowhere else
  const runner::Job& train = with.at("train/VAE-HA-opposite_side/seed0");
  EXPECT_NE(std::find(train.inputs.begin(), train.inputs.end(), demos.name), train.inputs.end());
  EXPECT_EQ(train.params.at("persona"), "opposite_side");
  EXPECT_FALSE(with.at("train/VAE-HA/seed0").params.contains("persona"));

  const runner::Job& matrix = with.at("personas");
  EXPECT_EQ(matrix.inputs, (std::vector<std::string>{"eval/VAE-HA/seed0/scenarios", "eval/VAE-HA-opposite_side/seed0/scenarios",
                                                     "eval/VAE-HA-wide_berth/seed0/scenarios", "eval/VAE-ND/seed0/scenarios"}));
  ASSERT_EQ(matrix.params.at("columns").size(), 3u);
  EXPECT_EQ(matrix.params.at("columns")[0].at("files"), with.at("eval/VAE-HA/seed0/scenarios").params.at("scenario_demos"));
}

// ci.toml's plan with `overrides` (--set), in dir with the shipped folders linked.
runner::Graph plan_with(const fs::path& dir, const std::vector<std::string>& overrides) {
  for (const char* d : {"scenes", "heldout-scenes", "demonstrations", "claims"}) {
    if (!fs::exists(dir / d)) fs::create_symlink(kExperiments / d, dir / d);
  }
  if (!fs::exists(dir / "ci.toml")) fs::copy_file(kExperiments / "ci.toml", dir / "ci.toml");
  return runner::plan(runner::load_manifest(dir / "ci.toml", overrides));
}

TEST_F(PersonasPlan, HeldOutScenesReachTheirEvaluationsOnly) {
  // Two of the training folder's scenes that ci.toml does not use, against none held out.
  const runner::Graph plain = plan_with(dir_, {"eval.scenes=[]"});
  const runner::Graph held = plan_with(dir_, {"eval.scenes_dir=\"" + (kExperiments / "scenes").string() + "\"", "eval.scenes=[\"kitchen\", \"bedroom\"]"});
  size_t heldout = 0, others = 0;
  for (const runner::Job& j : held.jobs()) {
    const std::string params = j.params.dump();
    const bool mentions = params.find("kitchen.toml") != std::string::npos || params.find("bedroom.toml") != std::string::npos;
    if (j.name.size() > 9 && j.name.substr(j.name.size() - 9) == "/held_out") {
      ++heldout;
      EXPECT_EQ(j.params.at("scenes").size(), 2u) << j.name;
      EXPECT_EQ(j.params.at("scenes")[0].at("name"), "kitchen") << j.name;
      EXPECT_EQ(j.params.at("evaluated_as").get<std::string>().find("/held_out") != std::string::npos, true) << j.name;
      continue;
    }
    EXPECT_FALSE(mentions) << j.name << " reads a held-out scene";
    if (j.stage == "analysis" || j.stage == "personas") continue;  // they read the held-out evaluations' results
    const runner::Job* before = plain.find(j.name);
    ASSERT_NE(before, nullptr) << j.name;
    EXPECT_EQ(before->key, j.key) << j.name;
    ++others;
  }
  EXPECT_EQ(heldout, 8u);  // every controller of ci.toml (the paper's six and the two personas'), one seed
  EXPECT_GT(others, 30u);
}

TEST_F(PersonasPlan, AHeldOutSceneThatTheRunTrainsInIsRefused) {
  try {
    plan_with(dir_, {"eval.scenes_dir=\"" + (kExperiments / "scenes").string() + "\"", "eval.scenes=[\"office\"]"});
    ADD_FAILURE() << "office is in ci's scenes.use";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("eval.scenes: 'office' is in scenes.use"), std::string::npos) << e.what();
  }
  try {
    plan_with(dir_, {"eval.scenes=[\"no_such_room\"]"});
    ADD_FAILURE() << "no_such_room has no file";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("eval.scenes: no scene file"), std::string::npos) << e.what();
  }
}

TEST_F(PersonasPlan, ADifferentStartDelayIsTheRobotsChoice) {
  const fs::path personas = edited_persona("cruise_speed_mps = 0.5\n", "cruise_speed_mps = 0.5\nstart_delay_s = 0.3\n");
  EXPECT_NO_THROW(runner::plan(runner::load_manifest(manifest("", personas))));
}

TEST_F(PersonasPlan, APersonaThatMovesTheHumanIsRefusedNamingTheFile) {
  const fs::path personas = edited_persona("[2.5, 5.0, 3.25]", "[2.5, 5.1, 3.25]");
  const std::string e = plan_error(manifest("", personas));
  EXPECT_NE(e.find("opposite_side/room_entrance_1.toml: persona 'opposite_side': its human.trajectory differs"),
            std::string::npos)
      << e;
}

TEST_F(PersonasPlan, APersonaThatMovesTheGoalIsRefused) {
  const fs::path personas = edited_persona("[3.8, 2.4]]", "[3.8, 2.5]]");
  const std::string e = plan_error(manifest("", personas));
  EXPECT_NE(e.find("its goal (robot.path's last point) differs"), std::string::npos) << e;
}

TEST_F(PersonasPlan, AnUnknownPersonaNamesTheKeyAndLine) {
  const std::string e = plan_error(manifest("[controllers.VAE-HA-nobody]\npersona = \"nobody\"\n"));
  EXPECT_NE(e.find("controllers.VAE-HA-nobody.persona: no persona 'nobody'"), std::string::npos) << e;
  EXPECT_NE(e.find("m.toml:"), std::string::npos) << e;
}

TEST_F(PersonasPlan, ARowWithoutScenarioEvaluationIsRefused) {
  const std::string e = plan_error(manifest(""), {"eval.episodes_per_demo=0"});
  EXPECT_NE(e.find("personas.controllers: VAE-HA has no scenario evaluation"), std::string::npos) << e;
}

}  // namespace

// The generalization experiment (issue 37 item 4): a controller with
// extra_scenes trains, with everything upstream of its training, in
// scenes.use plus its scene set; the paper arm's jobs read no generated
// scene and keep paper.toml's keys; no job but a held-out evaluation reads a
// held-out scene. The expected scene lists are generalization_ci.toml's.
namespace {

class GeneralizationPlan : public PersonasPlan {};

// Every scene name a job's parameters name, in order.
std::vector<std::string> scene_names(const json& params) {
  std::vector<std::string> names;
  if (params.contains("scene")) names.push_back(params.at("scene").at("name").get<std::string>());
  if (params.contains("scenes")) {
    for (const json& s : params.at("scenes")) names.push_back(s.at("name").get<std::string>());
  }
  return names;
}

bool is_heldout_eval(const runner::Job& j) {
  return j.name.size() > 9 && j.name.substr(j.name.size() - 9) == "/held_out";
}

}  // namespace

TEST_F(GeneralizationPlan, TheGeneratedArmsUpstreamJobsReadTheGeneratedScenesAndThePaperArmsDoNot) {
  const runner::Graph g = runner::plan(runner::load_manifest(kExperiments / "generalization_ci.toml"));
  const std::vector<std::string> hand = {"living_room", "office"}, generated = {"home_s1_00", "home_s1_01"};
  std::vector<std::string> both = hand;
  both.insert(both.end(), generated.begin(), generated.end());

  const runner::Graph arm = g.needed_by({"train/VAE-HA-generated/seed0"});
  std::map<std::string, size_t> stages;
  std::set<std::string> sim_scenes;
  for (const runner::Job& j : arm.jobs()) {
    ++stages[j.stage];
    if (j.stage == "sim") sim_scenes.insert(scene_names(j.params).at(0));
    if (j.stage == "datactl" || j.stage == "train") EXPECT_EQ(scene_names(j.params), both) << j.name;
  }
  EXPECT_EQ(sim_scenes, std::set<std::string>(both.begin(), both.end()));
  EXPECT_EQ(stages["sim"], 8u);  // 4 scenes x human modes 1, 3
  EXPECT_EQ(stages["datactl"], 1u);
  EXPECT_EQ(stages["vae"], 1u);
  EXPECT_EQ(stages["demos"], 1u);
  EXPECT_EQ(g.at("eval/VAE-HA-generated/seed0").params.at("scenes").size(), 4u);  // evaluated in its training scenes

  for (const std::string& target : {"train/VAE-HA/seed0", "eval/VAE-HA/seed0", "eval/VAE-HA/seed0/scenarios"}) {
    const runner::Graph upstream = g.needed_by({target});
    for (const runner::Job& j : upstream.jobs()) {
      for (const std::string& s : scene_names(j.params)) {
        EXPECT_EQ(std::find(generated.begin(), generated.end(), s), generated.end()) << j.name << " reads " << s;
      }
      EXPECT_EQ(j.params.dump().find("generated-scenes"), std::string::npos) << j.name;
      EXPECT_EQ(arm.find(j.name), nullptr) << j.name << " is upstream of both arms";
    }
  }
}

TEST_F(GeneralizationPlan, NoJobButAHeldOutEvaluationReadsAHeldOutScene) {
  const runner::Graph g = runner::plan(runner::load_manifest(kExperiments / "generalization_ci.toml"));
  const std::set<std::string> heldout = {"open_plan", "hallway", "generated/home_s2_00"};
  size_t evaluations = 0;
  for (const runner::Job& j : g.jobs()) {
    if (j.stage == "analysis") continue;  // it reads the held-out evaluations' results
    const std::vector<std::string> names = scene_names(j.params);
    const bool reads = std::any_of(names.begin(), names.end(), [&](const std::string& n) { return heldout.count(n); });
    if (is_heldout_eval(j)) {
      ++evaluations;
      EXPECT_EQ(std::set<std::string>(names.begin(), names.end()), heldout) << j.name;
      continue;
    }
    EXPECT_FALSE(reads) << j.name << " reads a held-out scene";
    EXPECT_EQ(j.params.dump().find("heldout-scenes"), std::string::npos) << j.name;
  }
  EXPECT_EQ(evaluations, 2u);  // both arms, one seed
}

TEST_F(GeneralizationPlan, ThePaperArmKeepsPaperTomlsKeys) {
  const runner::Graph paper = runner::plan(runner::load_manifest(kExperiments / "paper.toml"));
  const runner::Graph gen = runner::plan(runner::load_manifest(kExperiments / "generalization.toml"));
  size_t compared = 0;
  for (const runner::Job& j : paper.jobs()) {
    if (j.stage == "analysis") continue;  // it reads every evaluation, the new arm's too
    const runner::Job* other = gen.find(j.name);
    ASSERT_NE(other, nullptr) << j.name;
    EXPECT_EQ(other->key, j.key) << j.name;
    ++compared;
  }
  EXPECT_GT(compared, 150u);
  EXPECT_EQ(gen.at("train/VAE-HA-generated/seed4").params.at("scenes").size(), 30u);
}

TEST_F(GeneralizationPlan, BadSceneSetsAreRefusedNamingTheKey) {
  std::string e = plan_error(manifest("[controllers.VAE-HA-x]\nextra_scenes = \"nope\"\n"));
  EXPECT_NE(e.find("m.toml:"), std::string::npos) << e;
  EXPECT_NE(e.find("controllers.VAE-HA-x.extra_scenes: no scene set 'nope'"), std::string::npos) << e;
  const std::string set = "[scene_sets.more]\ndir = \"" + (kExperiments / "scenes").string() + "\"\n";
  e = plan_error(manifest(set + "use = [\"office\"]\n[controllers.VAE-HA-x]\nextra_scenes = \"more\"\n"));
  EXPECT_NE(e.find("scene_sets.more.use: 'office' is in scenes.use already"), std::string::npos) << e;
  e = plan_error(manifest(set + "use = [\"no_such_room\"]\n[controllers.VAE-HA-x]\nextra_scenes = \"more\"\n"));
  EXPECT_NE(e.find("scene_sets.more.use: no scene file"), std::string::npos) << e;
  // A held-out scene that a scene set trains in, by name.
  e = plan_error(manifest(set + "use = [\"kitchen\"]\n[controllers.VAE-HA-x]\nextra_scenes = \"more\"\n"),
                 {"eval.scenes_dir=\"" + (kExperiments / "scenes").string() + "\"", "eval.scenes=[\"kitchen\"]"});
  EXPECT_NE(e.find("eval.scenes: 'kitchen' is in scene_sets.more.use"), std::string::npos) << e;
  e = plan_error(manifest(""), {"eval.scenes_controllers=[\"nobody\"]"});
  EXPECT_NE(e.find("eval.scenes_controllers: no controller named 'nobody'"), std::string::npos) << e;
}

// A search's own episodes (eval.seed, runner tune): every evaluation, held-out
// ones included, meets episodes of that seed, and nothing upstream of the
// evaluations changes, so a search shares the report's datasets, VAE and
// trainings but never sees its episodes. Unset, the episodes are run.seed's
// (generalization_ci.toml takes ci.toml's seed = 11).
TEST(EvalSeed, ChangesTheEvaluationsOnly) {
  const fs::path manifest = kExperiments / "generalization_ci.toml";
  const runner::Graph report = runner::plan(runner::load_manifest(manifest));
  const runner::Graph search = runner::plan(runner::load_manifest(manifest, {"eval.seed=7"}));
  size_t evaluations = 0, upstream = 0;
  for (const runner::Job& j : report.jobs()) {
    const runner::Job& other = search.at(j.name);
    if (j.stage == "eval") {
      EXPECT_EQ(j.params.at("seed"), 11) << j.name;
      EXPECT_EQ(other.params.at("seed"), 7) << j.name;
      EXPECT_NE(other.key, j.key) << j.name;
      ++evaluations;
    } else if (j.stage != "analysis") {
      EXPECT_EQ(other.key, j.key) << j.name;
      ++upstream;
    }
  }
  EXPECT_GT(evaluations, 3u);
  EXPECT_GT(upstream, 10u);
}

// controllers.NAME.set (issue 39): a controller with its own train.* and
// reward.* values beside the one it varies, as a tuned point beside Table I.
// The expected values are the literals set; the others' jobs keep their keys.
namespace {

class ControllerSetPlan : public PersonasPlan {
 protected:
  runner::Graph plan_set(const std::string& set) {
    return plan_with(dir_, {"controllers.VAE-HA-tuned.set=" + set});
  }
  std::string set_error(const std::string& set) {
    try {
      plan_set(set);
    } catch (const std::exception& e) {
      return e.what();
    }
    ADD_FAILURE() << "expected a planning error for " << set;
    return "";
  }
};

}  // namespace

TEST_F(ControllerSetPlan, ItsTrainingAndDemonstrationBufferTakeItsValuesAndTheOthersKeepTheirKeys) {
  const runner::Graph plain = plan_with(dir_, {});
  const runner::Graph g =
      plan_set("[\"train.lambda_bc=2.5\", \"reward.collision=-7\", \"reward.demonstration_state_bonus=0.25\"]");
  const runner::Job& tuned = g.at("train/VAE-HA-tuned/seed0");
  EXPECT_EQ(tuned.params.at("td3").at("lambda_bc"), 2.5);
  EXPECT_EQ(tuned.params.at("td3").at("lambda_rl"), plain.at("train/VAE-HA/seed0").params.at("td3").at("lambda_rl"));
  EXPECT_EQ(tuned.params.at("reward").at("collision"), -7.0);
  EXPECT_EQ(tuned.params.at("reward").at("demonstration_state_bonus"), 0.0);  // training's own bonus term
  EXPECT_EQ(g.at("eval/VAE-HA-tuned/seed0").params.at("reward").at("collision"), -7.0);

  // Its own demonstration buffer, with the collision and the bonus set.
  std::string demos;
  for (const std::string& in : tuned.inputs) {
    if (in.rfind("demos/", 0) == 0) demos = in;
  }
  ASSERT_EQ(demos.rfind("demos/with_goal_distance/reward_", 0), 0u) << demos;
  EXPECT_EQ(g.at(demos).params.at("reward").at("collision"), -7.0);
  EXPECT_EQ(g.at(demos).params.at("reward").at("demonstration_state_bonus"), 0.25);

  size_t compared = 0;
  for (const runner::Job& j : plain.jobs()) {
    if (j.stage == "analysis" || j.stage == "personas") continue;  // they read the new controller's evaluations
    EXPECT_EQ(g.at(j.name).key, j.key) << j.name;
    ++compared;
  }
  EXPECT_GT(compared, 30u);
}

TEST_F(ControllerSetPlan, TheSameDemonstrationRewardSharesTheBuffer) {
  const runner::Graph g = plan_set("[\"train.lambda_rl=12\"]");
  const runner::Job& tuned = g.at("train/VAE-HA-tuned/seed0");
  EXPECT_EQ(tuned.params.at("td3").at("lambda_rl"), 12.0);
  EXPECT_NE(std::find(tuned.inputs.begin(), tuned.inputs.end(), "demos/with_goal_distance"), tuned.inputs.end());
}

// Values in TOML syntax, as a manifest or --set writes them: digit
// separators, a plus sign, an exponent.
TEST_F(ControllerSetPlan, ValuesAreReadAsTheManifestReadsThem) {
  const runner::Graph g = plan_set(
      "[\"train.lambda_rl=+1_2.5\", \"train.lambda_bc=25e-1\", \"train.warmup_steps=1_000\"]");
  const runner::Job& tuned = g.at("train/VAE-HA-tuned/seed0");
  EXPECT_EQ(tuned.params.at("td3").at("lambda_rl"), 12.5);
  EXPECT_EQ(tuned.params.at("td3").at("lambda_bc"), 2.5);
  EXPECT_EQ(tuned.params.at("warmup_steps"), 1000);
  EXPECT_NE(set_error("[\"train.warmup_steps=1_000.5\"]").find("train.warmup_steps: '1_000.5': expected an integer"),
            std::string::npos);
}

TEST_F(ControllerSetPlan, BadEntriesAreRefusedNamingTheKey) {
  EXPECT_NE(set_error("[\"train.seeds=3\"]").find("controllers.VAE-HA-tuned.set: train.seeds is every controller's"),
            std::string::npos);
  EXPECT_NE(set_error("[\"train.no_such_key=1\"]").find("'train.no_such_key' is not a key of train or reward"),
            std::string::npos);
  EXPECT_NE(set_error("[\"reward.collision=low\"]").find("reward.collision: 'low': expected a number"), std::string::npos);
  EXPECT_NE(set_error("[\"reward.collision=5\"]").find("reward.collision: '5': out of range: 5.0 > 0.0"),
            std::string::npos);
  EXPECT_NE(set_error("[\"lambda_bc\"]").find("'lambda_bc' is not KEY=VALUE"), std::string::npos);
  const std::string e = [&] {
    try {
      plan_with(dir_, {"controllers.VAE-HU.set=[\"train.lambda_bc=2\"]"});
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  }();
  EXPECT_NE(e.find("controllers.VAE-HU.set: differs from controllers.VAE-HA's"), std::string::npos) << e;
}
