// runner tune: bad [tune] sections fail before anything runs; on the
// tune_synthetic objective (through the real binary and its local backend)
// every algorithm finds the known optimum, a killed search resumes to the
// uninterrupted trace, a repeated search gives the same trace; a tiny search
// on the demo manifest runs end to end.
#include <gtest/gtest.h>

#include "../runner/runner_process.h"
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "engine/graph.h"
#include "logs/mcap.h"
#include "engine/manifest.h"
#include "pipeline/pipeline.h"
#include "pipeline/tune.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kRunner = PERNAV_RUNNER_EXE;
const fs::path kSynthetic = fs::path(PERNAV_TUNE_DATA) / "synthetic.toml";
const fs::path kDemo = fs::path(PERNAV_SOURCE_DIR) / "experiments" / "demo.toml";

using runner_test::Result;
using runner_test::run;

fs::path fresh_dir(const std::string& name) { return runner_test::fresh_dir("pernav_tune", name); }

// A manifest: the synthetic one with `extra` appended (TOML).
fs::path write_manifest(const std::string& name, const std::string& extra) {
  const fs::path dir = fresh_dir("manifests");
  fs::create_directories(dir);
  const fs::path file = dir / (name + ".toml");
  std::ofstream(file) << runner::read_file(kSynthetic) << "\n" << extra;
  return file;
}

std::string spec_error(const fs::path& manifest, const std::vector<std::string>& overrides = {}) {
  try {
    runner::read_tune_spec(runner::load_manifest(manifest, overrides));
  } catch (const runner::ManifestError& e) {
    return e.what();
  }
  return "";
}

// trace.csv without its last column (jobs_wall_s: the time the jobs took,
// which only a rerun in the same folder repeats).
std::string trace_without_wall(const fs::path& run_dir) {
  std::stringstream in(runner::read_file(run_dir / "tune" / "trace.csv"));
  std::string line, out;
  while (std::getline(in, line)) out += line.substr(0, line.rfind(',')) + "\n";
  return out;
}

json trace(const fs::path& run_dir) { return json::parse(runner::read_file(run_dir / "tune" / "trace.json")); }

// The manifests write_manifest made go when the tests end.
class RemoveManifests : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(fresh_dir("manifests")); }
};
const auto* const kRemoveManifests = ::testing::AddGlobalTestEnvironment(new RemoveManifests);

}  // namespace

TEST(TuneSpec, ReadsTheSyntheticManifest) {
  const runner::TuneSpec spec = runner::read_tune_spec(runner::load_manifest(kSynthetic));
  ASSERT_EQ(spec.parameters.size(), 2u);
  EXPECT_EQ(spec.parameters[0].name, "goal");
  EXPECT_TRUE(spec.parameters[1].log_scale);
  EXPECT_EQ(spec.weights.at("success"), 1.0);
  EXPECT_EQ(spec.weights.at("f_t_star_m"), -0.25);
  const auto keys = runner::candidate_keys(spec, {4.0, 9.0});
  EXPECT_EQ(keys.at("reward.goal"), 4.0);
  EXPECT_EQ(keys.at("train.lambda_rl"), 9.0);
}

TEST(TuneSpec, LambdaRatioAndScaleSetBothLambdas) {
  const fs::path m = write_manifest("ratio", "");
  const std::vector<std::string> o = {"tune.parameters.lambda_rl.lower=1", "tune.parameters.lambda_ratio.lower=1",
                                      "tune.parameters.lambda_ratio.upper=5"};
  // lambda_rl and lambda_ratio together is an error; the ratio alone keeps the manifest's scale (2 + 2.5).
  EXPECT_NE(spec_error(m, o).find("not both"), std::string::npos);
  const fs::path r = write_manifest("ratio_only", "");
  std::string text = runner::read_file(r);
  const std::string from = "[tune.parameters.lambda_rl]";
  text.replace(text.find(from), from.size(), "[tune.parameters.lambda_ratio]");
  std::ofstream(r) << text;
  const runner::TuneSpec spec = runner::read_tune_spec(runner::load_manifest(r));
  const auto keys = runner::candidate_keys(spec, {5.0, 3.0});
  EXPECT_DOUBLE_EQ(keys.at("train.lambda_rl"), 4.5 * 3 / 4);
  EXPECT_DOUBLE_EQ(keys.at("train.lambda_bc"), 4.5 / 4);
}

TEST(TuneSpec, BadSectionsAreErrorsNamingFileAndLine) {
  struct Case {
    std::string extra, expected;
  };
  const std::vector<Case> cases = {
      {"[tune.parameters.lambda_xx]\nlower = 1.0\nupper = 2.0\n", "unknown parameter 'lambda_xx'"},
      {"[tune.parameters.collision]\nlower = -1.0\nupper = -10.0\n", "bounds reversed"},
      {"[tune.parameters.timeout]\nlower = -1.0\nupper = 0.0\nlog = true\n", "positive lower bound"},
      {"[tune.parameters.timeout]\nlower = -2000.0\nupper = 0.0\n", "leave the range of reward.timeout"},
      {"[tune.constraints.few_collisions]\nmetric = \"collision\"\nat_most = 0.2\n",
       "LN_BOBYQA does not take inequality constraints"},
  };
  for (const Case& c : cases) {
    const fs::path m = write_manifest("bad", c.extra);
    const std::string e = spec_error(m);
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.extra << " gave: " << e;
    EXPECT_NE(e.find(m.string() + ":"), std::string::npos) << e;
  }
  const fs::path m = write_manifest("algorithms", "");
  EXPECT_NE(spec_error(m, {"tune.algorithm=GN_NOPE"}).find("'GN_NOPE' is not an NLopt algorithm"), std::string::npos);
  EXPECT_NE(spec_error(m, {"tune.algorithm=LD_LBFGS"}).find("needs gradients"), std::string::npos);
  EXPECT_NE(spec_error(m, {"tune.local_algorithm=LN_SBPLX"}).find("needs a global tune.algorithm"), std::string::npos);
  EXPECT_NE(spec_error(m, {"tune.algorithm=GN_DIRECT_L", "tune.local_algorithm=GN_CRS2_LM"}).find("not a local"),
            std::string::npos);
  // The algorithms that take constraints are accepted with one.
  const fs::path c = write_manifest("constrained", "[tune.constraints.few_collisions]\nmetric = \"collision\"\n"
                                                   "at_most = 0.2\n");
  EXPECT_EQ(spec_error(c, {"tune.algorithm=LN_COBYLA"}), "");
  EXPECT_EQ(spec_error(c, {"tune.algorithm=GN_ISRES"}), "");
}

TEST(TuneSpec, ValidationMustBeSeparateFromTheReportsScenarios) {
  const std::vector<std::string> base = {"tune.parameters.lambda_bc.lower=0.5", "tune.parameters.lambda_bc.upper=10"};
  auto with = [&](std::vector<std::string> more) {
    more.insert(more.begin(), base.begin(), base.end());
    return more;
  };
  // The default objective reads f(t*), which needs validation scenarios.
  EXPECT_NE(spec_error(kDemo, base).find("f_t_star_m needs validation scenarios"), std::string::npos);
  EXPECT_NE(spec_error(kDemo, with({"tune.validation=[\"couch_static\"]"})).find("also in demos.use"),
            std::string::npos);
  EXPECT_EQ(spec_error(kDemo, with({"tune.validation=[\"armchair_encounter\"]"})), "");
  // A validation scenario in a scene the run does not load fails at planning, before anything runs.
  const fs::path out = fresh_dir("bad_validation");
  const Result r = run("tune " + kDemo.string() + " --out " + out.string() +
                       " --set tune.parameters.lambda_bc.lower=0.5 --set tune.parameters.lambda_bc.upper=10"
                       " --set 'tune.validation=[\"corridor_keep_right\"]'");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("scenes.use does not list"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

// Each algorithm, from the same start, within its budget: the best point's
// distance from the optimum (7.5, 5), relative, at most the tolerance.
struct AlgorithmCase {
  std::string name, overrides;
  double tolerance;
};

void PrintTo(const AlgorithmCase& c, std::ostream* os) { *os << c.name << " " << c.overrides; }

class TuneAlgorithm : public ::testing::TestWithParam<AlgorithmCase> {};

TEST_P(TuneAlgorithm, FindsTheKnownOptimum) {
  const AlgorithmCase& c = GetParam();
  const fs::path out = fresh_dir("algorithm_" + c.name);
  const Result r = run("tune " + kSynthetic.string() + " --out " + out.string() + " -j 2 " + c.overrides);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json t = trace(out);
  ASSERT_GE(t.at("best").get<int>(), 0);
  const json& best = t.at("evaluations")[t.at("best").get<size_t>()].at("parameters");
  const double rl = best.at("lambda_rl").get<double>(), goal = best.at("goal").get<double>();
  EXPECT_NEAR(rl / 7.5, 1.0, c.tolerance) << "lambda_rl " << rl << "\n" << r.output;
  EXPECT_NEAR(goal / 5.0, 1.0, c.tolerance) << "goal " << goal << "\n" << r.output;
  EXPECT_LE(t.at("evaluations").size(), 60u);
  std::printf("%s: best lambda_rl %.6g goal %.6g after %zu evaluations (%s)\n", c.name.c_str(), rl, goal,
              t.at("evaluations").size(), t.at("stop_reason").get<std::string>().c_str());
  fs::remove_all(out);
}

INSTANTIATE_TEST_SUITE_P(
    Algorithms, TuneAlgorithm,
    ::testing::Values(AlgorithmCase{"LN_BOBYQA", "", 0.01}, AlgorithmCase{"LN_SBPLX", "--set tune.algorithm=LN_SBPLX", 0.01},
                      AlgorithmCase{"GN_DIRECT_L", "--set tune.algorithm=GN_DIRECT_L", 0.05},
                      AlgorithmCase{"GN_CRS2_LM", "--set tune.algorithm=GN_CRS2_LM", 0.1},
                      AlgorithmCase{"GN_DIRECT_L_then_LN_BOBYQA",
                                    "--set tune.algorithm=GN_DIRECT_L --set tune.local_algorithm=LN_BOBYQA", 0.01},
                      AlgorithmCase{"LN_COBYLA_constrained",
                                    "--set tune.algorithm=LN_COBYLA --set tune.constraints.c.metric=collision"
                                    " --set tune.constraints.c.at_most=0.5",
                                    0.02}),
    [](const auto& info) { return info.param.name; });

TEST(TuneSearch, KilledSearchResumesToTheSameTrace) {
  const std::string args = " --set tune.algorithm=GN_CRS2_LM --set tune.xtol=0 -j 2";
  const fs::path reference = fresh_dir("resume_reference"), resumed = fresh_dir("resumed");
  const Result r = run("tune " + kSynthetic.string() + " --out " + reference.string() + args);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const size_t total = trace(reference).at("evaluations").size();

  const pid_t pid = ::fork();
  if (pid == 0) {
    const std::string cmd = "exec " + kRunner.string() + " tune " + kSynthetic.string() + " --out " +
                            resumed.string() + args + " > /dev/null 2>&1";
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), nullptr);
    ::_exit(127);
  }
  size_t done_at_kill = 0;
  for (int i = 0; i < 20000 && done_at_kill < 5; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    try {
      done_at_kill = trace(resumed).at("evaluations").size();
    } catch (const std::exception&) {
    }
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the search ended before it was killed";
  ASSERT_LT(trace(resumed).at("evaluations").size(), total);
  // Its jobs die with it; a temporary folder names the process writing it.
  std::error_code ec;  // no artifacts folder: no job had started
  for (const auto& e : fs::recursive_directory_iterator(resumed / "artifacts", ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(".tmp-", 0) != 0) continue;
    const pid_t job = std::atoi(name.c_str() + name.rfind('-') + 1);
    ASSERT_TRUE(runner_test::wait_until_gone(job)) << e.path() << ": job " << job << " outlived its runner";
  }

  const Result again = run("tune " + kSynthetic.string() + " --out " + resumed.string() + args);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("from the earlier trace"), std::string::npos) << again.output;
  EXPECT_EQ(trace_without_wall(resumed), trace_without_wall(reference));
  fs::remove_all(reference);
  fs::remove_all(resumed);
}

TEST(TuneSearch, SameSearchTwiceGivesTheSameTrace) {
  const std::string args = " --set tune.algorithm=GN_CRS2_LM --set tune.max_evaluations=30 -j 2";
  const fs::path a = fresh_dir("twice_a"), b = fresh_dir("twice_b");
  ASSERT_EQ(run("tune " + kSynthetic.string() + " --out " + a.string() + args).exit_code, 0);
  ASSERT_EQ(run("tune " + kSynthetic.string() + " --out " + b.string() + args).exit_code, 0);
  EXPECT_EQ(trace_without_wall(a), trace_without_wall(b));
  // Another optimizer seed is another search (CRS2 draws its population).
  const fs::path c = fresh_dir("twice_c");
  ASSERT_EQ(run("tune " + kSynthetic.string() + " --out " + c.string() + args + " --set tune.seed=2").exit_code, 0);
  EXPECT_NE(trace_without_wall(a), trace_without_wall(c));

  // Again in the same folder: every file the same, byte for byte.
  std::map<std::string, std::string> before;
  for (const char* f : {"trace.json", "trace.csv", "evaluations.mcap", "best.toml", "index.html"}) {
    before[f] = runner::read_file(a / "tune" / f);
  }
  const Result again = run("tune " + kSynthetic.string() + " --out " + a.string() + args);
  ASSERT_EQ(again.exit_code, 0) << again.output;
  const std::string reused = "(" + std::to_string(trace(a).at("evaluations").size()) + " from the earlier trace)";
  EXPECT_NE(again.output.find(reused), std::string::npos) << again.output;
  for (const auto& [f, text] : before) EXPECT_EQ(runner::read_file(a / "tune" / f), text) << f;

  // The MCAP topic holds every evaluation.
  size_t messages = 0;
  const logs::ReadResult log = logs::Reader(a / "tune" / "evaluations.mcap").read(logs::ReadMode::indexed);
  for (const auto& m : log.messages) {
    EXPECT_EQ(log.channels.at(m.channel_id).topic, "/tune/evaluations");
    const json e = json::parse(std::string(m.data.begin(), m.data.end()));
    EXPECT_EQ(e.at("evaluation").get<size_t>(), messages);
    ++messages;
  }
  EXPECT_EQ(messages, trace(a).at("evaluations").size());
  for (const fs::path& d : {a, b, c}) fs::remove_all(d);
}

// A wall-time stop ends the search early; the next run continues it to the
// trace an unbudgeted search gives. Where the stop falls is made independent
// of the machine: the stopped run continues an 8-evaluation trace (reused
// evaluations run no jobs and are never stopped) with a budget of 1 ns, which
// is spent before its first new evaluation on any machine (planning the
// reused candidates alone takes longer), so it stops at exactly 8.
TEST(TuneSearch, WallTimeStopIsContinuedByTheNextRun) {
  const fs::path out = fresh_dir("wall"), reference = fresh_dir("wall_reference");
  ASSERT_EQ(run("tune " + kSynthetic.string() + " --out " + reference.string()).exit_code, 0);
  const size_t total = trace(reference).at("evaluations").size();
  ASSERT_GT(total, 9u);
  ASSERT_EQ(run("tune " + kSynthetic.string() + " --out " + out.string() + " --set tune.max_evaluations=8").exit_code, 0);
  const Result r = run("tune " + kSynthetic.string() + " --out " + out.string() + " --set tune.max_wall_s=1e-9");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("(8 from the earlier trace)"), std::string::npos) << r.output;
  EXPECT_NE(trace(out).at("stop_reason").get<std::string>().find("wall-time budget"), std::string::npos);
  EXPECT_EQ(trace(out).at("evaluations").size(), 8u);
  const Result next = run("tune " + kSynthetic.string() + " --out " + out.string());
  ASSERT_EQ(next.exit_code, 0) << next.output;
  EXPECT_NE(next.output.find("(8 from the earlier trace)"), std::string::npos) << next.output;
  EXPECT_EQ(trace_without_wall(out), trace_without_wall(reference));
  fs::remove_all(out);
  fs::remove_all(reference);
}

// exp(log(0.5) + 1 * (log(10) - log(0.5))) is 10.000000000000002: the
// candidate must not leave its bounds (nor, at a key's limit, its range).
TEST(TuneSearch, LogScaleCandidatesStayInTheirBounds) {
  const fs::path out = fresh_dir("bounds");
  const Result r = run("tune " + kSynthetic.string() + " --out " + out.string() +
                       " --set tune.max_evaluations=1 --set train.lambda_rl=10 --set tune.parameters.lambda_rl.lower=0.5"
                       " --set tune.parameters.lambda_rl.upper=10");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(trace(out).at("evaluations")[0].at("parameters").at("lambda_rl").get<double>(), 10.0);
  fs::remove_all(out);
}

// The first evaluation is the manifest's own point, exactly (7.5 through a
// log scale and back is 7.4999999999999991: another job key, another training).
TEST(TuneSearch, StartIsTheManifestsExactValues) {
  const fs::path out = fresh_dir("start");
  const Result r = run("tune " + kSynthetic.string() + " --out " + out.string() +
                       " --set tune.max_evaluations=1 --set train.lambda_rl=7.5 --set tune.parameters.lambda_rl.lower=1"
                       " --set tune.parameters.lambda_rl.upper=30 --set tune.parameters.lambda_rl.log=true");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(trace(out).at("evaluations")[0].at("parameters").at("lambda_rl").get<double>(), 7.5);
  fs::remove_all(out);
}

TEST(TuneSearch, BestManifestIsAcceptedAsARunManifest) {
  const fs::path out = fresh_dir("best");
  ASSERT_EQ(run("tune " + kSynthetic.string() + " --out " + out.string() + " --set tune.max_evaluations=8").exit_code, 0);
  const json t = trace(out);
  const json& best = t.at("evaluations")[t.at("best").get<size_t>()].at("parameters");
  const runner::Manifest m = runner::load_manifest(out / "tune" / "best.toml");
  EXPECT_EQ(m.get<double>("train.lambda_rl"), best.at("lambda_rl").get<double>());
  EXPECT_EQ(m.get<double>("reward.goal"), best.at("goal").get<double>());
  EXPECT_EQ(m.get<int>("tune.max_evaluations"), 8);  // the search's own overrides carry over
  EXPECT_EQ(m.get<int>("train.seeds"), 2);           // and the tuned manifest's keys
  fs::remove_all(out);
}

// synthetic.toml starts lambda_rl at 2 in [1, 50] (log): ln 2 / ln 50 =
// 0.1772 of the range from the lower bound, inside BOBYQA's initial step
// (0.25). The warning says so before the search, and BOBYQA indeed
// evaluates another point first; at 7.5 (0.515) there is no warning.
TEST(TuneSearch, AStartCloserToABoundThanTheInitialStepIsWarnedOf) {
  const fs::path out = fresh_dir("near_bound");
  const Result near = run("tune " + kSynthetic.string() + " --out " + out.string() + " --set tune.max_evaluations=1");
  ASSERT_EQ(near.exit_code, 0) << near.output;
  EXPECT_NE(near.output.find("tune: warning: the start's lambda_rl lies 0.1772 of its range from a bound, closer than "
                             "BOBYQA's initial step (0.25)"),
            std::string::npos)
      << near.output;
  EXPECT_NE(trace(out).at("evaluations")[0].at("parameters").at("lambda_rl").get<double>(), 2.0);
  fs::remove_all(out);
  const Result inside = run("tune " + kSynthetic.string() + " --out " + out.string() +
                            " --set tune.max_evaluations=1 --set train.lambda_rl=7.5");
  ASSERT_EQ(inside.exit_code, 0) << inside.output;
  EXPECT_EQ(inside.output.find("warning"), std::string::npos) << inside.output;
  fs::remove_all(out);
}

// tune.objective_noise: the output and the page name every other feasible
// evaluation within that much of the best, as the trace's objectives say.
TEST(TuneSearch, EvaluationsWithinTheNoiseOfTheBestAreNamed) {
  const fs::path out = fresh_dir("noise");
  const Result r = run("tune " + kSynthetic.string() + " --out " + out.string() +
                       " --set tune.max_evaluations=10 --set tune.objective_noise=0.5");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json t = trace(out);
  const double best = t.at("evaluations")[t.at("best").get<size_t>()].at("objective").get<double>();
  std::string tied;
  for (const json& e : t.at("evaluations")) {
    if (e.at("evaluation") == t.at("best") || !e.at("feasible").get<bool>() || best - e.at("objective").get<double>() > 0.5) continue;
    tied += (tied.empty() ? "" : ", ") + std::to_string(e.at("evaluation").get<int>());
  }
  ASSERT_FALSE(tied.empty()) << "no evaluation within 0.5 of the best: choose another noise\n" << r.output;
  const std::string line = "within the objective's measured noise (tune.objective_noise = 0.5) of the best: evaluations " +
                           tied + ", which the search cannot tell apart from it";
  EXPECT_NE(r.output.find("tune: " + line + "\n"), std::string::npos) << r.output;
  EXPECT_NE(runner::read_file(out / "tune" / "index.html").find("<p>W" + line.substr(1) + ".</p>"), std::string::npos);
  const Result unmeasured = run("tune " + kSynthetic.string() + " --out " + out.string() + " --set tune.max_evaluations=10");
  EXPECT_NE(unmeasured.output.find("tune: the objective's noise is not measured"), std::string::npos) << unmeasured.output;
  fs::remove_all(out);
}

// Each training seed's objective, recomputed here from its tune_synthetic
// artifact with the default weights (success 1, f(t*) -0.25 per metre).
TEST(TuneSearch, EachSeedsObjectiveIsRecorded) {
  const fs::path out = fresh_dir("seeds");
  const Result r = run("tune " + kSynthetic.string() + " --out " + out.string() + " --set tune.max_evaluations=3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::map<std::string, std::pair<int, double>> by_key;  // key -> (seed, objective)
  for (const auto& d : fs::directory_iterator(out / "artifacts" / "tune_synthetic")) {
    const json meta = json::parse(runner::read_file(d.path() / "meta.json"));
    const int seed = std::stoi(meta.at("name").get<std::string>().substr(std::string("tune_synthetic/seed").size()));
    const json rates = json::parse(runner::read_file(d.path() / "rates.json"));
    const json frechet = json::parse(runner::read_file(d.path() / "frechet.json"));
    const double success = rates[0].at("scenario").is_null() ? rates[0].at("success").get<double>()
                                                              : rates[1].at("success").get<double>();
    by_key[meta.at("key").get<std::string>()] = {seed, success - 0.25 * frechet[0].at("f_t_star_m").get<double>()};
  }
  const json t = trace(out);
  ASSERT_EQ(t.at("evaluations").size(), 3u);
  for (const json& e : t.at("evaluations")) {
    std::vector<double> expected(2, 0.0);
    for (const json& k : e.at("job_keys")) {
      if (by_key.count(k.get<std::string>())) expected.at(size_t(by_key.at(k).first)) = by_key.at(k).second;
    }
    const std::vector<double> got = e.at("seed_objectives").get<std::vector<double>>();
    ASSERT_EQ(got.size(), 2u);
    for (size_t i = 0; i < 2; ++i) EXPECT_NEAR(got[i], expected[i], 1e-12) << "evaluation " << e.at("evaluation");
    EXPECT_NEAR((got[0] + got[1]) / 2, e.at("objective").get<double>(), 1e-12);
  }
  fs::remove_all(out);
}

// A tiny search on the ci manifest: two evaluations of VAE-HA (train,
// evaluate on random humans and on a validation scenario, analyse).
TEST(TuneEndToEnd, CiManifest) {
  const fs::path out = fresh_dir("ci");
  const fs::path ci = fs::path(PERNAV_SOURCE_DIR) / "experiments" / "ci.toml";
  const std::string sets =
      " --set tune.parameters.lambda_bc.lower=0.5 --set tune.parameters.lambda_bc.upper=10"
      " --set tune.parameters.lambda_bc.log=true --set tune.max_evaluations=2"
      " --set 'tune.validation=[\"office_front_approach\"]'";
  const Result r = run("tune " + ci.string() + " --out " + out.string() + " -j 2" + sets);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json t = trace(out);
  ASSERT_EQ(t.at("evaluations").size(), 2u) << r.output;
  for (const json& e : t.at("evaluations")) {
    for (const char* part : {"success", "collision", "timeout", "scenario_success", "f_t_star_m", "frechet_m"}) {
      EXPECT_TRUE(e.at("parts").contains(part)) << part;
    }
    EXPECT_GT(e.at("parts").at("f_t_star_m").get<double>(), 0.0);
    EXPECT_DOUBLE_EQ(e.at("objective").get<double>(),
                     e.at("parts").at("success").get<double>() - 0.25 * e.at("parts").at("f_t_star_m").get<double>());
  }
  // Only the tuned controller's jobs ran, one training per candidate, and its
  // scenario evaluation met the validation scenario.
  size_t trainings = 0, scenario_evals = 0;
  for (const auto& d : fs::directory_iterator(out / "artifacts" / "train")) {
    EXPECT_EQ(json::parse(runner::read_file(d.path() / "meta.json")).at("params").at("controller"), "VAE-HA");
    ++trainings;
  }
  EXPECT_EQ(trainings, 2u);
  for (const auto& d : fs::directory_iterator(out / "artifacts" / "eval")) {
    const json meta = json::parse(runner::read_file(d.path() / "meta.json"));
    EXPECT_EQ(meta.at("params").at("controller"), "VAE-HA");
    if (!meta.at("params").contains("scenario_demos")) continue;
    ++scenario_evals;
    for (const json& demo : meta.at("params").at("scenario_demos")) EXPECT_EQ(demo.at("scenario"), "office_front_approach");
  }
  EXPECT_EQ(scenario_evals, 2u);
  EXPECT_TRUE(fs::exists(out / "tune" / "index.html"));
  const runner::Manifest best = runner::load_manifest(out / "tune" / "best.toml");
  EXPECT_EQ(best.get<int>("train.steps"), 300);

  // best.toml's "set = [...]" line puts the best point beside VAE-HA as a
  // controller of its own, whose training takes the trace's best value.
  std::smatch set;
  const std::string best_text = runner::read_file(out / "tune" / "best.toml");
  ASSERT_TRUE(std::regex_search(best_text, set, std::regex("\n#   (set = \\[[^\n]*\\])\n"))) << best_text;
  // The folders that keys left at their default name beside the including manifest.
  for (const char* d : {"scenes", "heldout-scenes", "demonstrations", "claims"}) {
    fs::create_symlink(ci.parent_path() / d, out / d);
  }
  std::ofstream(out / "beside.toml") << "include = [\"" << ci.string() << "\"]\n[controllers.VAE-HA-tuned]\n"
                                     << set[1].str() << "\n";
  const runner::Graph beside = runner::plan(runner::load_manifest(out / "beside.toml"));
  const double best_bc = t.at("evaluations")[t.at("best").get<size_t>()].at("parameters").at("lambda_bc").get<double>();
  EXPECT_EQ(beside.at("train/VAE-HA-tuned/seed0").params.at("td3").at("lambda_bc").get<double>(), best_bc);
  fs::remove_all(out);
}
