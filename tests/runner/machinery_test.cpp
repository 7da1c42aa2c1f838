// The runner's machinery on real stages (scripted episodes, a beta-VAE):
// graph expansion, cache reuse, --jobs independence, damaged artifacts,
// kill -9 and resume, failing jobs, replay. Runs the real `runner` binary.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include <nlohmann/json.hpp>

#include "engine/graph.h"
#include "logs/episode_reader.h"
#include "logs/mcap.h"
#include "learn/checkpoint.h"
#include "nav.h"
#include "dataset.h"
#include "raycast/raycast.h"
#include "engine/manifest.h"
#include "pipeline/pipeline.h"
#include "plan.h"
#include "runner_process.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kRunner = PERNAV_RUNNER_EXE;
const fs::path kManifest = PERNAV_TEST_MANIFEST;
const fs::path kControllers = fs::path(PERNAV_TEST_MANIFEST).parent_path() / "controllers.toml";

using runner_test::content_hashes;
using runner_test::Result;
using runner_test::run;

fs::path fresh_dir(const std::string& name) { return runner_test::fresh_dir("pernav_machinery", name); }

// An uninterrupted reference run of a manifest (with overrides), made once.
const std::map<std::string, std::string>& reference(const fs::path& manifest = kManifest,
                                                    const std::string& overrides = "") {
  static std::map<std::string, std::map<std::string, std::string>> cache;
  const std::string id = manifest.string() + overrides;
  if (!cache.count(id)) {
    const fs::path dir = fresh_dir("reference" + std::to_string(cache.size()));
    const Result r = run("run " + manifest.string() + " " + overrides + " --out " + dir.string() + " --quiet -j 2");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    cache[id] = content_hashes(dir);
    fs::remove_all(dir);
  }
  return cache[id];
}

using runner_test::artifact_of;

}  // namespace

TEST(Machinery, GraphExpansionAndKeys) {
  const runner::Manifest m = runner::load_manifest(kManifest);
  const runner::Graph g = runner::plan(m);
  ASSERT_EQ(g.jobs().size(), 3u);
  EXPECT_EQ(g.jobs()[0].name, "sim/office/mode1");
  EXPECT_EQ(g.jobs()[1].name, "sim/office/mode3");
  const runner::Job& vae = g.jobs()[2];
  EXPECT_EQ(vae.stage, "vae");
  EXPECT_EQ(vae.inputs, (std::vector<std::string>{"sim/office/mode1", "sim/office/mode3"}));

  // A parameter of the sim stage changes its keys and, through them, the VAE's.
  const runner::Graph more = runner::plan(runner::load_manifest(kManifest, {"sim.episodes=3"}));
  EXPECT_NE(more.jobs()[0].key, g.jobs()[0].key);
  EXPECT_NE(more.jobs()[2].key, vae.key);
  // A VAE parameter leaves the sim keys alone.
  const runner::Graph lr = runner::plan(runner::load_manifest(kManifest, {"vae.lr=0.002"}));
  EXPECT_EQ(lr.jobs()[0].key, g.jobs()[0].key);
  EXPECT_NE(lr.jobs()[2].key, vae.key);
  // The run's name is not a result.
  const runner::Graph renamed = runner::plan(runner::load_manifest(kManifest, {"run.name=other"}));
  EXPECT_EQ(renamed.jobs()[2].key, vae.key);
}

TEST(Machinery, NeededByKeepsTheTargetsTheirInputsTheOrderAndTheKeys) {
  runner::Graph g({{"a", 1}, {"b", 2}});
  g.add({"a", "x", json{{"p", 1}}, {}, "", 0});
  g.add({"b", "z", json{{"p", 2}}, {}, "", 0});
  g.add({"b", "y", json{{"p", 3}}, {"x"}, "", 0});
  g.add({"a", "w", json{{"p", 4}}, {"y"}, "", 0});
  const runner::Graph w = g.needed_by({"w"});
  ASSERT_EQ(w.jobs().size(), 3u);
  EXPECT_EQ(w.jobs()[0].name, "x");
  EXPECT_EQ(w.jobs()[1].name, "y");
  EXPECT_EQ(w.jobs()[2].name, "w");
  for (const runner::Job& j : w.jobs()) EXPECT_EQ(j.key, g.at(j.name).key) << j.name;
  const runner::Graph z = g.needed_by({"z"});
  ASSERT_EQ(z.jobs().size(), 1u);
  EXPECT_EQ(z.jobs()[0].name, "z");
  EXPECT_THROW(g.needed_by({"v"}), std::out_of_range);
}

TEST(Machinery, OnlyRunsTheNamedJobsAndTheRestLater) {
  const fs::path dir = fresh_dir("only");
  Result none = run("run " + kManifest.string() + " --out " + dir.string() + " --plain --only sim/office/mode2");
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.output.find("--only sim/office/mode2: the manifest plans no job named"), std::string::npos) << none.output;
  EXPECT_FALSE(fs::exists(dir / "artifacts"));
  Result one = run("run " + kManifest.string() + " --out " + dir.string() + " --plain --only sim/office/mode1");
  ASSERT_EQ(one.exit_code, 0) << one.output;
  EXPECT_NE(one.output.find("1 jobs ran, 0 reused"), std::string::npos) << one.output;
  // A prefix takes every job under it.
  Result sims = run("run " + kManifest.string() + " --out " + dir.string() + " --plain --only sim");
  ASSERT_EQ(sims.exit_code, 0) << sims.output;
  EXPECT_NE(sims.output.find("1 jobs ran, 1 reused"), std::string::npos) << sims.output;
  Result all = run("run " + kManifest.string() + " --out " + dir.string() + " --plain");
  ASSERT_EQ(all.exit_code, 0) << all.output;
  EXPECT_NE(all.output.find("1 jobs ran, 2 reused"), std::string::npos) << all.output;
  EXPECT_EQ(content_hashes(dir), reference());
  fs::remove_all(dir);
}

TEST(Machinery, RerunReusesEverything) {
  const fs::path dir = fresh_dir("rerun");
  Result first = run("run " + kManifest.string() + " --out " + dir.string() + " --plain");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("3 jobs ran, 0 reused"), std::string::npos) << first.output;
  Result second = run("run " + kManifest.string() + " --out " + dir.string() + " --plain");
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_NE(second.output.find("0 jobs ran, 3 reused"), std::string::npos) << second.output;
  EXPECT_EQ(content_hashes(dir), reference());
  Result status = run("status " + kManifest.string() + " --out " + dir.string());
  EXPECT_NE(status.output.find("sim                 2        0        0        0"), std::string::npos) << status.output;
  fs::remove_all(dir);
}

TEST(Machinery, ResultsDoNotDependOnJobCount) {
  const fs::path dir = fresh_dir("jobs1");
  Result r = run("run " + kManifest.string() + " --out " + dir.string() + " --quiet -j 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(content_hashes(dir), reference());  // the reference ran with -j 2
  EXPECT_EQ(content_hashes(dir).size(), 3u);
  fs::remove_all(dir);
}

TEST(Machinery, DamagedArtifactIsReportedAndRebuilt) {
  const fs::path dir = fresh_dir("damaged");
  ASSERT_EQ(run("run " + kManifest.string() + " --out " + dir.string() + " --quiet").exit_code, 0);
  const fs::path data = artifact_of(dir, "sim", "dataset.bin");
  ASSERT_FALSE(data.empty());
  {
    std::fstream f(data, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x5a');
  }
  Result status = run("status " + kManifest.string() + " --out " + dir.string());
  EXPECT_NE(status.output.find("sim                 1        0        0        1"), std::string::npos) << status.output;
  Result r = run("run " + kManifest.string() + " --out " + dir.string() + " --plain");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("dataset.bin does not match its hash; rebuilding"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 jobs ran, 2 reused"), std::string::npos) << r.output;
  EXPECT_EQ(content_hashes(dir), reference());
  fs::remove_all(dir);
}

// Starts a run, kills it with SIGKILL once a job of `stage` is being written,
// resumes it, and compares with the uninterrupted run.
void kill_and_resume(const std::string& stage, const fs::path& manifest = kManifest,
                     const std::string& override_text = "", const std::vector<std::string>& overrides = {}) {
  const fs::path dir = fresh_dir("kill_" + stage);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::freopen("/dev/null", "w", stderr);
    std::vector<std::string> args = {kRunner.string(), "run", manifest.string(), "--out", dir.string(), "--quiet",
                                     "-j", "1"};
    for (const auto& o : overrides) args.insert(args.end(), {"--set", o});
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(kRunner.c_str(), argv.data());
    ::_exit(127);
  }
  // Watched, not timed: the runner is killed once a temporary folder of the
  // stage holds output (the job is mid-way); a run that ends first fails the
  // test at once. Between looks 5 ms pass, far less than any job here lasts.
  pid_t job = 0;
  int status = 0;
  bool ended = false;
  while (job == 0 && !ended) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ended = ::waitpid(pid, &status, WNOHANG) == pid;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir / "artifacts" / stage, ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind(".tmp-", 0) == 0 && !fs::is_empty(e.path(), ec)) {
        job = std::atoi(name.c_str() + name.rfind('-') + 1);  // the job process writing it
        break;
      }
    }
  }
  ASSERT_FALSE(ended) << "the run ended before a " << stage << " job was seen running";
  ASSERT_GT(job, 0);
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  // The job dies with its runner (PR_SET_PDEATHSIG); the resume must not find it alive.
  ASSERT_TRUE(runner_test::wait_until_gone(job)) << "the " << stage << " job " << job << " outlived its runner";
  const auto& expected = reference(manifest, override_text);
  EXPECT_LT(content_hashes(dir).size(), expected.size());
  Result r = run("run " + manifest.string() + " " + override_text + " --out " + dir.string() + " --plain");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(content_hashes(dir), expected);
  // No temporary folder is left behind.
  for (const auto& e : fs::recursive_directory_iterator(dir / "artifacts")) {
    EXPECT_EQ(e.path().filename().string().rfind(".tmp-", 0), std::string::npos) << e.path();
  }
  fs::remove_all(dir);
}

TEST(Machinery, KillNineDuringEpisodesResumesToTheSameResults) { kill_and_resume("sim"); }
TEST(Machinery, KillNineDuringVaeTrainingResumesToTheSameResults) { kill_and_resume("vae"); }
// Longer training and evaluation than the default, so that the kill lands mid-job.
TEST(Machinery, KillNineDuringControllerTrainingResumesToTheSameResults) {
  kill_and_resume("train", kControllers, "--set train.steps=2500", {"train.steps=2500"});
}
TEST(Machinery, KillNineDuringEvaluationResumesToTheSameResults) {
  kill_and_resume("eval", kControllers, "--set eval.episodes=12", {"eval.episodes=12"});
}

namespace {
// The artifact folder of the job named `name` in a run folder.
fs::path artifact_named(const fs::path& run_dir, const std::string& stage, const std::string& name) {
  for (const auto& e : fs::directory_iterator(run_dir / "artifacts" / stage)) {
    if (!fs::exists(e.path() / "meta.json")) continue;
    if (json::parse(runner::read_file(e.path() / "meta.json")).at("name") == name) return e.path();
  }
  ADD_FAILURE() << "no job " << name << " in " << run_dir;
  return {};
}

// The state's k_H is not logged, but its effect is: VAE-HU runs VAE-HA's
// policy on the same episodes, so the two choose the same actions up to the
// first step where the human is in view (where VAE-HA's k_H becomes 1 and
// VAE-HU's stays 0), and different ones from that step on.
void expect_detection_off_from_the_first_step_in_view(const fs::path& run_dir) {
  const fs::path ha = artifact_named(run_dir, "eval", "eval/VAE-HA/seed0");
  const fs::path hu = artifact_named(run_dir, "eval", "eval/VAE-HU/seed0");
  const logs::episode::EpisodeReadOptions no_frames{.depth = false, .scene = false};
  const auto ha_log = logs::episode::read_episode_log(ha / "episodes.mcap", no_frames);
  const auto hu_log = logs::episode::read_episode_log(hu / "episodes.mcap", no_frames);
  const json in_view = json::parse(runner::read_file(hu / "episodes.json"));
  ASSERT_EQ(ha_log.episodes.size(), hu_log.episodes.size());
  ASSERT_EQ(in_view.size(), hu_log.episodes.size());
  int episodes_in_view = 0;
  for (size_t k = 0; k < hu_log.episodes.size(); ++k) {
    const auto& a = ha_log.episodes[k].steps;
    const auto& b = hu_log.episodes[k].steps;
    const json& seen = in_view[k].at("human_in_view");  // the camera's detection, before the state
    size_t first_seen = 0;
    while (first_seen < b.size() && !seen.at(first_seen).get<bool>()) ++first_seen;
    size_t first_different = 0;
    while (first_different < std::min(a.size(), b.size()) && a[first_different].action == b[first_different].action) {
      ++first_different;
    }
    if (first_seen == b.size()) {
      EXPECT_EQ(first_different, a.size()) << "episode " << k << ": the human is never in view, yet VAE-HU acts "
                                           << "unlike VAE-HA from step " << first_different;
      EXPECT_EQ(a.size(), b.size()) << "episode " << k;
      continue;
    }
    ++episodes_in_view;
    EXPECT_EQ(first_different, first_seen) << "episode " << k << ": VAE-HU's actions leave VAE-HA's at step "
                                           << first_different << ", the human comes into view at step " << first_seen;
  }
  EXPECT_GT(episodes_in_view, 0) << "no evaluation episode has the human in view: the check above saw nothing";
}

// The state's size is in the trained policy's checkpoint: VAE-NG's is one
// input (d_G) smaller than VAE-HA's, which is the VAE's latent plus d_G,
// delta-alpha_G, k_H, d_H, delta-alpha_H.
void expect_no_goal_distance_in_the_state(const fs::path& run_dir) {
  const auto state_size = [&](const std::string& controller) {
    const fs::path train = artifact_named(run_dir, "train", "train/" + controller + "/seed0");
    return learn::CheckpointReader(train / "agent.ckpt", "td3").get_u64("config.shape").at(0);
  };
  const fs::path vae = artifact_named(run_dir, "vae", "vae/fov87.0");
  const uint64_t latent = uint64_t(runner::load_vae(vae)->config().latent);
  EXPECT_EQ(state_size("VAE-HA"), latent + 5);
  EXPECT_EQ(state_size("VAE-NG"), latent + 4);
}
}  // namespace

TEST(Machinery, ControllersTrainEvaluateAndReplayBitExact) {
  const fs::path dir = fresh_dir("controllers");
  Result r = run("run " + kControllers.string() + " --out " + dir.string() + " --plain");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("9 jobs ran"), std::string::npos) << r.output;  // 2 sim, vae, 2 train, 3 eval, analysis
  // VAE-HU evaluates VAE-HA's training with detection off.
  const runner::Graph g = runner::plan(runner::load_manifest(kControllers));
  EXPECT_EQ(g.at("eval/VAE-HU/seed0").inputs[1], "train/VAE-HA/seed0");
  EXPECT_EQ(g.find("train/VAE-HU/seed0"), nullptr);
  for (const char* stage : {"train", "eval"}) {
    for (const auto& e : fs::directory_iterator(dir / "artifacts" / stage)) {
      for (int k : {0, 1}) {
        Result rr = run("replay " + (e.path() / "episodes.mcap").string() + " --episode " + std::to_string(k));
        EXPECT_EQ(rr.exit_code, 0) << e.path() << ": " << rr.output;
        EXPECT_NE(rr.output.find("bit-exact"), std::string::npos) << rr.output;
      }
    }
  }
  // Every controller meets the same evaluation episodes: start, goal, human
  // mode, stream and the human where the episode starts.
  std::map<std::string, std::vector<std::string>> episodes_of;
  for (const auto& e : fs::directory_iterator(dir / "artifacts" / "eval")) {
    const auto log = logs::episode::read_episode_log(e.path() / "episodes.mcap", {.depth = false, .scene = false});
    const std::string name = json::parse(runner::read_file(e.path() / "meta.json")).at("name").get<std::string>();
    for (const auto& ep : log.episodes) {
      logs::episode::EpisodeStart start = ep.start;
      start.configuration.clear();  // the controller's name
      json human = ep.steps.empty() || !ep.steps[0].human ? json()
                                                          : json{ep.steps[0].human->x_m, ep.steps[0].human->y_m};
      episodes_of[name].push_back(logs::episode::episode_start_json(0, start) + human.dump());
    }
  }
  ASSERT_EQ(episodes_of.size(), 3u);
  EXPECT_FALSE(episodes_of.begin()->second.empty());
  for (const auto& [name, episodes] : episodes_of) EXPECT_EQ(episodes, episodes_of.begin()->second) << name;
  expect_detection_off_from_the_first_step_in_view(dir);
  expect_no_goal_distance_in_the_state(dir);
  fs::remove_all(dir);
}

TEST(Machinery, FailingJobIsNamedWithItsLogAndOthersFinish) {
  const fs::path dir = fresh_dir("failing");
  // One dataset frame per episode is too few for the VAE.
  Result r = run("run " + kManifest.string() + " --out " + dir.string() + " --plain --set sim.dataset_every=1000");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("2 jobs ran, 0 reused, 1 failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("FAILED vae/fov87.0: exit code 1; log: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("too few frames for the VAE"), std::string::npos) << r.output;
  Result status = run("status " + kManifest.string() + " --out " + dir.string() + " --set sim.dataset_every=1000");
  EXPECT_NE(status.output.find("vae                 0        0        1        0"), std::string::npos) << status.output;
  fs::remove_all(dir);
}

TEST(Machinery, BadManifestWritesNothing) {
  const fs::path dir = fresh_dir("bad");
  Result r = run("run " + kManifest.string() + " --out " + dir.string() + " --set sim.episodes=-1 --set vae.lr=x");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("sim.episodes: out of range"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("vae.lr: expected a number"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir));
}

TEST(Machinery, ReplayIsBitExactAndFindsTheFirstDifference) {
  const fs::path dir = fresh_dir("replay");
  ASSERT_EQ(run("run " + kManifest.string() + " --out " + dir.string() + " --quiet").exit_code, 0);
  const fs::path log = artifact_of(dir, "sim", "episodes.mcap");
  ASSERT_FALSE(log.empty());
  for (int k : {0, 1}) {
    Result r = run("replay " + log.string() + " --episode " + std::to_string(k));
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("bit-exact"), std::string::npos) << r.output;
  }

  // A copy of the log whose observation hash at step 5 of episode 1 is altered.
  const logs::Reader reader(log);
  const logs::ReadResult all = reader.read(logs::ReadMode::indexed);
  const fs::path modified = dir / "modified.mcap";
  {
    logs::Writer w(modified);
    for (const auto& [id, s] : all.schemas) w.write(s);
    for (const auto& [id, c] : all.channels) w.write(c);
    for (const auto& a : all.attachments) w.write(a);
    uint16_t obs_channel = 0, start_channel = 0;
    for (const auto& [id, c] : all.channels) {
      if (c.topic == "/observation_hash") obs_channel = id;
      if (c.topic == "/episode/start") start_channel = id;
    }
    int episode = -1;
    for (logs::Message m : all.messages) {
      if (m.channel_id == start_channel) ++episode;
      if (m.channel_id == obs_channel && episode == 1) {
        json j = json::parse(m.data.begin(), m.data.end());
        if (j.at("step").get<int>() == 5) {
          j["xxh64"] = "0123456789abcdef";
          const std::string text = j.dump();
          m.data.assign(text.begin(), text.end());
        }
      }
      w.write(m);
    }
    w.close();
  }
  Result r = run("replay " + modified.string() + " --episode 1 --manifest-dir " + kManifest.parent_path().string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("differs at step 5 in /observation_hash (xxh64): logged 0123456789abcdef"), std::string::npos) << r.output;
  Result other = run("replay " + modified.string() + " --episode 0 --manifest-dir " + kManifest.parent_path().string());
  EXPECT_EQ(other.exit_code, 0) << other.output;
  fs::remove_all(dir);
}

TEST(Machinery, ReadmeDocumentsEveryKey) {
  const Result keys = run("keys");
  ASSERT_EQ(keys.exit_code, 0);
  const std::string readme = runner::read_file(fs::path(PERNAV_SOURCE_DIR) / "runner" / "README.md");
  EXPECT_NE(readme.find(keys.output), std::string::npos)
      << "runner/README.md's key table is out of date: run scripts/update-docs.sh";
  for (const runner::KeySpec& k : runner::manifest_schema()) {
    EXPECT_NE(readme.find("`" + k.path + "`"), std::string::npos) << k.path;
  }
}

TEST(Machinery, CleanRemovesWhatTheManifestNoLongerReferences) {
  const fs::path dir = fresh_dir("clean");
  ASSERT_EQ(run("run " + kManifest.string() + " --out " + dir.string() + " --quiet").exit_code, 0);
  // With one human mode fewer, the mode-3 episodes and the old VAE are unreferenced.
  const std::string fewer = " --set sim.human_modes=[1]";
  Result dry = run("clean " + kManifest.string() + fewer + " --out " + dir.string() + " -n");
  ASSERT_EQ(dry.exit_code, 0) << dry.output;
  EXPECT_NE(dry.output.find("6 entries would be removed"), std::string::npos) << dry.output;  // 2 artifacts, 2 jobs, 2 logs
  EXPECT_EQ(content_hashes(dir).size(), 3u);  // a dry run removes nothing
  Result clean = run("clean " + kManifest.string() + fewer + " --out " + dir.string());
  EXPECT_NE(clean.output.find("6 entries removed"), std::string::npos) << clean.output;
  const auto left = content_hashes(dir);
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(left.begin()->first, "sim/office/mode1");
  // What is left is still reused.
  Result again = run("run " + kManifest.string() + fewer + " --out " + dir.string() + " --plain");
  EXPECT_NE(again.output.find("1 jobs ran, 1 reused"), std::string::npos) << again.output;
  fs::remove_all(dir);
}

TEST(Machinery, ReplayWritesAFullDetailLogOfOneEpisode) {
  const fs::path dir = fresh_dir("detail");
  ASSERT_EQ(run("run " + kManifest.string() + " --out " + dir.string() + " --quiet").exit_code, 0);
  const fs::path log = artifact_of(dir, "sim", "episodes.mcap");
  const fs::path detail = dir / "detail.mcap";
  Result r = run("replay " + log.string() + " --episode 1 --detail " + detail.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const logs::ReadResult d = logs::Reader(detail).read(logs::ReadMode::indexed);
  std::map<std::string, int> per_topic;
  for (const auto& m : d.messages) ++per_topic[d.channels.at(m.channel_id).topic];
  EXPECT_EQ(per_topic["/episode/start"], 1);
  EXPECT_GT(per_topic["/tf/robot"], 0);
  // Every step has its depth frame, although the job logged every third only.
  EXPECT_EQ(per_topic["/camera/depth"], per_topic["/tf/robot"]);
  EXPECT_EQ(per_topic["/scene"], 1);
  fs::remove_all(dir);
}

namespace {
// A manifest with demonstrations: the controllers test manifest plus an index
// of the given demonstration files (all in the desk_static scenario, office).
fs::path demos_manifest(const fs::path& dir, const std::vector<std::string>& files) {
  fs::create_directories(dir);
  std::string list;
  for (const auto& f : files) list += (list.empty() ? "\"" : ", \"") + f + "\"";
  std::ofstream(dir / "index.toml") << "[[scenario]]\nname = \"desk_static\"\nscene = \"office\"\n"
                                       "title = \"t\"\ndescription = \"d\"\nhuman = \"static\"\nshowcased = false\nfiles = [" +
                                           list + "]\n";
  std::ofstream(dir / "m.toml") << "include = [\"" + kControllers.string() + "\"]\n[demos]\nindex = \"index.toml\"\n"
                                   "[train]\nbatch_demo = 16\n[controllers.VAE-ND]\ndemonstrations = false\n";
  return dir / "m.toml";
}
}  // namespace

TEST(Machinery, DemonstrationBufferFeedsBehaviourCloning) {
  const fs::path dir = fresh_dir("demos");
  fs::create_directories(dir);
  fs::copy_file(fs::path(PERNAV_SOURCE_DIR) / "experiments/demonstrations/desk_static_1.toml", dir / "good.toml");
  const fs::path manifest = demos_manifest(dir, {"good.toml"});
  const runner::Graph g = runner::plan(runner::load_manifest(manifest));
  // VAE-HA and VAE-HU share one training that reads the buffer; VAE-ND is plain TD3.
  EXPECT_EQ(g.at("train/VAE-HA/seed0").inputs.back(), "demos/with_goal_distance");
  EXPECT_EQ(g.at("train/VAE-NG/seed0").inputs.back(), "demos/without_goal_distance");
  EXPECT_EQ(g.at("train/VAE-ND/seed0").inputs.size(), 1u);
  EXPECT_EQ(g.at("train/VAE-ND/seed0").params.at("td3").at("lambda_bc"), 0.0);
  Result r = run("run " + manifest.string() + " --out " + (dir / "run").string() + " --plain");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string log = runner::read_file(dir / "run" / "logs" / (g.at("train/VAE-HA/seed0").key.substr(0, 16) + ".log"));
  // "train VAE-HA: N demonstration transitions", N the buffer's size: not 0.
  const std::string prefix = "train VAE-HA: ";
  const size_t at = log.find(prefix);
  ASSERT_NE(at, std::string::npos) << log;
  size_t digits = 0;
  const long transitions = std::stol(log.substr(at + prefix.size()), &digits);
  EXPECT_EQ(log.compare(at + prefix.size() + digits, 26, " demonstration transitions"), 0) << log;
  EXPECT_GT(transitions, 0) << log;
  const std::string table = runner::read_file(artifact_of(dir / "run", "demos", "demos.csv"));
  EXPECT_NE(table.find("good.toml,desk_static,office,"), std::string::npos) << table;
  EXPECT_NE(table.find(",success,"), std::string::npos) << table;
  // The buffer's episodes replay bit for bit from the demonstration's commands.
  Result replay = run("replay " + artifact_of(dir / "run", "demos", "episodes.mcap").string() + " --episode 0");
  EXPECT_EQ(replay.exit_code, 0) << replay.output;
  EXPECT_NE(replay.output.find("bit-exact"), std::string::npos) << replay.output;
  fs::remove_all(dir);
}

// The memory state (controllers.NAME.memory_lag_steps, not the paper's) has
// its own demonstration buffer and reaches the train and eval jobs of the
// controller that has it, and of the one evaluated as it (VAE-HU); the other
// controllers' jobs keep their keys.
TEST(Machinery, MemoryStateHasItsOwnBufferAndLeavesOtherKeys) {
  const fs::path dir = fresh_dir("memory");
  fs::create_directories(dir);
  fs::copy_file(fs::path(PERNAV_SOURCE_DIR) / "experiments/demonstrations/desk_static_1.toml", dir / "good.toml");
  const fs::path manifest = demos_manifest(dir, {"good.toml"});
  const runner::Graph paper = runner::plan(runner::load_manifest(manifest));
  const runner::Graph memory = runner::plan(runner::load_manifest(manifest, {"controllers.VAE-HA.memory_lag_steps=4"}));
  EXPECT_EQ(memory.at("train/VAE-HA/seed0").inputs.back(), "demos/with_goal_distance/memory_lag_4");
  EXPECT_EQ(memory.at("demos/with_goal_distance/memory_lag_4").params.at("memory_lag_steps"), 4);
  EXPECT_EQ(memory.at("train/VAE-HA/seed0").params.at("memory_lag_steps"), 4);
  EXPECT_EQ(memory.at("eval/VAE-HU/seed0").params.at("memory_lag_steps"), 4);
  // The stages read it back: the buffer's state is the training's.
  const runner::StateSpec buffer = runner::state_spec_from_params(memory.at("demos/with_goal_distance/memory_lag_4").params);
  const runner::StateSpec trained = runner::state_spec_from_params(memory.at("train/VAE-HA/seed0").params);
  EXPECT_EQ(buffer.memory_lag_steps, 4);
  EXPECT_EQ(trained.memory_lag_steps, 4);
  EXPECT_EQ(buffer.dim(), trained.dim());
  EXPECT_NE(memory.at("train/VAE-HA/seed0").key, paper.at("train/VAE-HA/seed0").key);
  EXPECT_EQ(memory.at("train/VAE-NG/seed0").key, paper.at("train/VAE-NG/seed0").key);
  EXPECT_EQ(memory.at("eval/VAE-ND/seed0").key, paper.at("eval/VAE-ND/seed0").key);
  EXPECT_FALSE(paper.at("train/VAE-HA/seed0").params.contains("memory_lag_steps"));

  // The time left in the state likewise, with the training's step budget.
  const runner::Graph timed = runner::plan(runner::load_manifest(manifest, {"controllers.VAE-HA.time_left=true"}));
  EXPECT_EQ(timed.at("train/VAE-HA/seed0").inputs.back(), "demos/with_goal_distance/time_left");
  const int budget = timed.at("train/VAE-HA/seed0").params.at("max_steps");
  for (const char* job : {"demos/with_goal_distance/time_left", "train/VAE-HA/seed0", "eval/VAE-HU/seed0"})
    EXPECT_EQ(runner::state_spec_from_params(timed.at(job).params).time_budget_steps, budget) << job;
  EXPECT_EQ(timed.at("train/VAE-NG/seed0").key, paper.at("train/VAE-NG/seed0").key);
  EXPECT_FALSE(paper.at("train/VAE-HA/seed0").params.contains("time_budget_steps"));

  // The obstacle memory likewise, with the controller's own camera.
  const runner::Graph remembering =
      runner::plan(runner::load_manifest(manifest, {"controllers.VAE-HA.obstacle_memory_steps=10"}));
  EXPECT_EQ(remembering.at("train/VAE-HA/seed0").inputs.back(), "demos/with_goal_distance/obstacle_memory_10");
  for (const char* job : {"demos/with_goal_distance/obstacle_memory_10", "train/VAE-HA/seed0", "eval/VAE-HU/seed0"}) {
    const runner::StateSpec spec = runner::state_spec_from_params(remembering.at(job).params);
    EXPECT_EQ(spec.obstacle_memory_steps, 10) << job;
    EXPECT_EQ(spec.camera.hfov_deg, remembering.at(job).params.at("camera_hfov_deg").get<double>()) << job;
  }
  EXPECT_EQ(remembering.at("train/VAE-NG/seed0").key, paper.at("train/VAE-NG/seed0").key);
  EXPECT_FALSE(paper.at("train/VAE-HA/seed0").params.contains("obstacle_memory_steps"));
  fs::remove_all(dir);
}

// VAE-HU evaluates VAE-HA's training, so it takes that training's state: a
// state key it sets otherwise is refused before any job, naming the key; the
// same value, or none, plans.
TEST(Machinery, AControllerTrainedAsAnotherCannotSetAnotherState) {
  std::string error = "no error";
  try {
    runner::plan(runner::load_manifest(kControllers, {"controllers.VAE-HU.time_left=true"}));
  } catch (const runner::ManifestError& e) {
    error = e.problems().front();
  }
  EXPECT_NE(error.find("controllers.VAE-HU.time_left: differs from controllers.VAE-HA's"), std::string::npos) << error;
  const runner::Graph same = runner::plan(
      runner::load_manifest(kControllers, {"controllers.VAE-HU.time_left=true", "controllers.VAE-HA.time_left=true"}));
  EXPECT_GT(runner::state_spec_from_params(same.at("eval/VAE-HU/seed0").params).time_budget_steps, 0);
}

namespace {
// A run of the demonstrations manifest with VAE-FOV-120 and every ablation of
// VAE-HA's scenario evaluation, made once for the tests below.
const fs::path& fov_and_ablations_run() {
  static const fs::path dir = [] {
    const fs::path d = fresh_dir("fov_ablations");
    fs::create_directories(d);
    fs::copy_file(fs::path(PERNAV_SOURCE_DIR) / "experiments/demonstrations/desk_static_1.toml", d / "good.toml");
    const fs::path base = demos_manifest(d, {"good.toml"});
    std::ofstream(d / "fov.toml") << "include = [\"" + base.string() + "\"]\n[controllers.VAE-FOV-120]\n"
                                     "camera_hfov_deg = 120.0\n[eval]\nepisodes = 0\nepisodes_per_demo = 1\n"
                                     "ablations = [\"no_human\", \"no_furniture\", \"opposite_human\", "
                                     "\"no_human_no_furniture\"]\nablation_controllers = [\"VAE-HA\"]\n";
    const Result r = run("run " + (d / "fov.toml").string() + " --out " + (d / "run").string() + " --quiet");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return d;
  }();
  return dir;
}

// The run above goes when the tests end (fresh_dir empties the folder it names).
class RemoveFovAndAblationsRun : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(fresh_dir("fov_ablations")); }
};
const auto* const kRemoveFovAndAblationsRun = ::testing::AddGlobalTestEnvironment(new RemoveFovAndAblationsRun);

logs::episode::LoggedEpisode scenario_episode(const std::string& ablation) {
  const fs::path eval = artifact_named(fov_and_ablations_run() / "run", "eval",
                                       "eval/VAE-HA/seed0/scenarios" + (ablation.empty() ? "" : "/" + ablation));
  const auto log = logs::episode::read_episode_log(eval / "episodes.mcap", {.depth = false});
  EXPECT_EQ(log.episodes.size(), 1u) << ablation;
  return log.episodes.empty() ? logs::episode::LoggedEpisode{} : log.episodes[0];
}

int furniture_in(const logs::episode::LoggedEpisode& e) {
  return int(std::count_if(e.scene.begin(), e.scene.end(), [](const auto& b) { return b.kind == "furniture"; }));
}
int steps_with_human(const logs::episode::LoggedEpisode& e) {
  return int(std::count_if(e.steps.begin(), e.steps.end(), [](const auto& s) { return s.human.has_value(); }));
}
std::vector<std::string> block_ids(const logs::episode::LoggedEpisode& e) {
  std::vector<std::string> ids;
  for (const auto& b : e.scene) ids.push_back(b.id);
  return ids;
}
double distance(const logs::episode::Pose2& a, double x, double y) { return std::hypot(a.x_m - x, a.y_m - y); }
}  // namespace

// What the evaluation logs show of each ablation (paper Fig. 8 D-H): the
// human, the furniture or both gone from /scene and the steps, or the human
// walking from the robot's goal towards its start.
TEST(Machinery, EachAblationLacksWhatItRemoves) {
  const auto scenario = scenario_episode("");
  ASSERT_FALSE(scenario.steps.empty());
  ASSERT_GT(furniture_in(scenario), 0);
  ASSERT_EQ(steps_with_human(scenario), int(scenario.steps.size()));
  const auto no_human = scenario_episode("no_human");
  EXPECT_EQ(steps_with_human(no_human), 0);
  EXPECT_EQ(block_ids(no_human), block_ids(scenario));
  EXPECT_EQ(no_human.scene, scenario.scene);
  const auto no_furniture = scenario_episode("no_furniture");
  EXPECT_EQ(furniture_in(no_furniture), 0);
  EXPECT_EQ(no_furniture.scene.size(), scenario.scene.size() - size_t(furniture_in(scenario)));
  EXPECT_EQ(no_furniture.steps.at(0).human, scenario.steps.at(0).human);
  const auto neither = scenario_episode("no_human_no_furniture");
  EXPECT_EQ(steps_with_human(neither), 0);
  EXPECT_EQ(block_ids(neither), block_ids(no_furniture));
  EXPECT_EQ(neither.scene, no_furniture.scene);

  // The demonstration's person stood still; here the human starts at the
  // robot's goal and walks towards the robot's start.
  const auto opposite = scenario_episode("opposite_human");
  EXPECT_EQ(opposite.start.human_mode, 1);
  ASSERT_GT(opposite.steps.size(), 10u);
  ASSERT_EQ(steps_with_human(opposite), int(opposite.steps.size()));
  const auto& start = opposite.start.robot_start;
  const auto& goal = opposite.start.goal;
  const auto& first = *opposite.steps.front().human;
  const auto& last = *opposite.steps.back().human;
  EXPECT_LT(distance(first, goal.x_m, goal.y_m), 0.3);
  EXPECT_LT(distance(last, start.x_m, start.y_m), distance(first, start.x_m, start.y_m) - 0.5);
  EXPECT_NE(first, *scenario.steps.front().human);
}

// The depth frames VAE-FOV-120 evaluates on are the 120-degree camera's: the
// full-detail replay of its episode holds each step's frame, which the test
// renders again from the logged poses with a 120- and an 87-degree camera.
// (The log holds no field of view: RawImage has none, and the frame's size
// is 128 x 80 for both.)
TEST(Machinery, VaeFov120SeesThroughTheWideCamera) {
  const fs::path run_dir = fov_and_ablations_run() / "run";
  const fs::path eval = artifact_named(run_dir, "eval", "eval/VAE-FOV-120/seed0/scenarios");
  const fs::path detail = fov_and_ablations_run() / "fov120-detail.mcap";
  const Result r = run("replay " + (eval / "episodes.mcap").string() + " --episode 0 --detail " + detail.string() +
                       " --manifest-dir " + fov_and_ablations_run().string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto log = logs::episode::read_episode_log(detail);
  ASSERT_EQ(log.episodes.size(), 1u);
  const json params = json::parse(runner::read_file(eval / "meta.json")).at("params");
  const runner::EvalSpec spec = runner::eval_spec_from_params(params, fov_and_ablations_run());
  raycast::CameraSpec wide = runner::camera_spec(spec.nav), narrow = wide;
  wide.hfov_deg = 120.0;
  narrow.hfov_deg = 87.0;
  raycast::DepthCamera wide_camera(spec.nav.scenes.at(0), wide), narrow_camera(spec.nav.scenes.at(0), narrow);
  int frames = 0;
  for (const auto& step : log.episodes[0].steps) {
    if (!step.depth || step.step % 10 != 0) continue;
    ++frames;
    const world2d::Pose2 pose{step.robot.x_m, step.robot.y_m, step.robot.yaw_rad};
    const raycast::HumanInView human{step.human.has_value(), step.human ? step.human->x_m : 0.0,
                                     step.human ? step.human->y_m : 0.0};
    const auto differing = [&](raycast::DepthCamera& camera) {
      const std::vector<uint16_t> mm = runner::depth_to_mm(camera.render(pose, human));
      int n = 0;
      for (size_t i = 0; i < mm.size(); ++i) n += std::abs(int(mm[i]) - int(step.depth->depth_mm.at(i))) > 1;
      return n;
    };
    EXPECT_EQ(step.depth->width, uint32_t(wide.width));
    EXPECT_LE(differing(wide_camera), int(step.depth->depth_mm.size()) / 100) << "step " << step.step;
    EXPECT_GT(differing(narrow_camera), int(step.depth->depth_mm.size()) / 10) << "step " << step.step;
  }
  EXPECT_GT(frames, 0);
}

namespace {
// `run` and `status` of a manifest whose inputs are bad: both exit 2 with
// `message` before anything is written.
void expect_refused_up_front(const std::string& manifest_and_sets, const fs::path& out, const std::string& message) {
  for (const std::string command : {"run --plain ", "status "}) {
    Result r = run(command + manifest_and_sets + " --out " + out.string());
    EXPECT_EQ(r.exit_code, 2) << command << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << command << r.output;
    EXPECT_EQ(r.output.find("started"), std::string::npos) << command << r.output;
    EXPECT_FALSE(fs::exists(out)) << command << r.output;
  }
}

std::string demonstration_text() {
  return runner::read_file(fs::path(PERNAV_SOURCE_DIR) / "experiments/demonstrations/desk_static_1.toml");
}
}  // namespace

TEST(Machinery, ACollidingDemonstrationStopsTheRunBeforeAnyJobWithFileAndTime) {
  const fs::path dir = fresh_dir("bad_demo");
  fs::create_directories(dir);
  std::string text = demonstration_text();
  // The person now stands on the drawn path.
  text.replace(text.find("position = [1.1, 3.7]"), 21, "position = [2.95, 3.0]");
  std::ofstream(dir / "bad.toml") << text;
  const fs::path manifest = demos_manifest(dir, {"bad.toml"});
  expect_refused_up_front(manifest.string(), dir / "run", (dir / "bad.toml").string() + ": t=");
  fs::remove_all(dir);
}

TEST(Machinery, ADemonstrationThroughAWallStopsTheRunBeforeAnyJob) {
  const fs::path dir = fresh_dir("wall_demo");
  fs::create_directories(dir);
  std::string text = demonstration_text();
  // Eastwards out of the office, between the bookshelf and the cabinet.
  const size_t at = text.find("path = [");
  text.replace(at, text.find('\n', at) - at, "path = [[1.9, 4.45], [3.0, 4.0], [4.5, 4.0], [5.5, 4.0], [6.6, 4.0]]");
  std::ofstream(dir / "wall.toml") << text;
  const fs::path manifest = demos_manifest(dir, {"wall.toml"});
  expect_refused_up_front(manifest.string(), dir / "run",
                          (dir / "wall.toml").string() + ": t=10.50 s (step 104): collision with wall");
  fs::remove_all(dir);
}

TEST(Machinery, FurnitureOutsideTheWallsStopsTheRunBeforeAnyJob) {
  const fs::path dir = fresh_dir("bad_scene");
  fs::create_directories(dir / "scenes");
  std::string text = runner::read_file(fs::path(PERNAV_SOURCE_DIR) / "experiments/scenes/office.toml");
  text.replace(text.find("center = [5.75, 2.8]"), 20, "center = [6.5, 2.8]");  // the bookshelf, through the east wall
  std::ofstream(dir / "scenes" / "office.toml") << text;
  expect_refused_up_front(kManifest.string() + " --set scenes.dir=" + (dir / "scenes").string(), dir / "run",
                          (dir / "scenes" / "office.toml").string() +
                              ":29: furniture[2].box: 'bookshelf' has vertex (6.25, 2) outside the walls");
  fs::remove_all(dir);
}

TEST(Machinery, AMissingSceneIsReportedWithTheOtherManifestErrorsAndItsLine) {
  const fs::path dir = fresh_dir("missing_scene");
  fs::create_directories(dir);
  std::ofstream(dir / "m.toml") << "include = [\"" + kManifest.string() +
                                       "\"]\n[scenes]\nuse = [\"office\", \"nowhere\"]\n[vae]\nlr = \"x\"\n";
  expect_refused_up_front((dir / "m.toml").string(), dir / "run", (dir / "m.toml").string() + ":5: vae.lr: expected a number");
  const Result r = run("run " + (dir / "m.toml").string() + " --out " + (dir / "run").string());
  EXPECT_NE(r.output.find((dir / "m.toml").string() + ":3: scenes.use: no scene file " +
                          (fs::path(PERNAV_SOURCE_DIR) / "experiments/scenes/nowhere.toml").lexically_normal().string()),
            std::string::npos)
      << r.output;
  fs::remove_all(dir);
}

TEST(Machinery, RunEndsWithAReportFromTheAnalysis) {
  const fs::path dir = fresh_dir("report");
  fs::create_directories(dir);
  fs::copy_file(fs::path(PERNAV_SOURCE_DIR) / "experiments/demonstrations/desk_static_1.toml", dir / "good.toml");
  const fs::path manifest = demos_manifest(dir, {"good.toml"});
  Result r = run("run " + manifest.string() + " --out " + (dir / "run").string() +
                 " --plain --set eval.episodes_per_demo=2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("report: " + (dir / "run" / "report" / "index.html").string()), std::string::npos)
      << r.output;
  const std::string html = runner::read_file(dir / "run" / "report" / "index.html");
  EXPECT_NE(html.find("Paper vs us"), std::string::npos);
  // Scenario episodes are the paper's demonstration behaviour (mode 5), per controller.
  const json rates = json::parse(runner::read_file(dir / "run" / "report" / "tables" / "rates.json"));
  int scenario_rows = 0;
  for (const json& row : rates) {
    if (row.at("scenario").is_string()) {
      ++scenario_rows;
      EXPECT_EQ(row.at("human_mode"), 5) << row.dump();
      EXPECT_EQ(row.at("episodes"), 2) << row.dump();
    }
  }
  EXPECT_EQ(scenario_rows, 4);  // VAE-HA, VAE-HU, VAE-ND, VAE-NG in desk_static
  const json frechet = json::parse(runner::read_file(dir / "run" / "report-input" / "frechet.json"));
  EXPECT_EQ(frechet.size(), 8u);
  for (const json& f : frechet) {
    EXPECT_GE(f.at("t_star").get<double>(), 0.0);
    EXPECT_LE(f.at("t_star").get<double>(), 1.0);
    // f(t*) <= F is not checked here: the analysis clamps it with min() (the
    // last bits of separate bisections), so it would hold by construction. The
    // raw metrics are held to it by DeviationProperty.DeviationAwareDistanceNeverExceedsTheFullDistance.
    EXPECT_GE(f.at("f_t_star_m").get<double>(), 0.0);
  }
  // A rerun reuses every job and renders the same tables.
  const std::string before = runner::read_file(dir / "run" / "report" / "tables" / "frechet.json");
  Result again = run("run " + manifest.string() + " --out " + (dir / "run").string() +
                     " --plain --set eval.episodes_per_demo=2");
  EXPECT_NE(again.output.find("0 jobs ran"), std::string::npos) << again.output;
  EXPECT_EQ(runner::read_file(dir / "run" / "report" / "tables" / "frechet.json"), before);
  fs::remove_all(dir);
}

namespace {
// The SHA-256 that VAE-HA's train artifact records for one of its files.
std::string output_sha(const fs::path& run_dir, const std::string& file) {
  for (const auto& e : fs::directory_iterator(run_dir / "artifacts" / "train")) {
    if (!fs::exists(e.path() / "meta.json")) continue;
    const json meta = json::parse(runner::read_file(e.path() / "meta.json"));
    if (meta.at("name") == "train/VAE-HA/seed0") return meta.at("outputs").at(file).get<std::string>();
  }
  return "no VAE-HA training in " + run_dir.string();
}
}  // namespace

// Issue 14's validation: a train job with train.eval_every records its
// policy's validation episodes, and validating leaves the training as it was.
TEST(Machinery, ValidationIsRecordedAndLeavesTrainingUnchanged) {
  const fs::path plain = fresh_dir("validation_off"), validated = fresh_dir("validation_on");
  const runner::Graph off = runner::plan(runner::load_manifest(kControllers));
  const runner::Graph on =
      runner::plan(runner::load_manifest(kControllers, {"train.eval_every=100", "train.validation_episodes=1"}));
  // Absent at its default: the keys of jobs planned before the option stay as they were.
  EXPECT_FALSE(off.at("train/VAE-HA/seed0").params.contains("validation"));
  EXPECT_FALSE(off.at("train/VAE-HA/seed0").params.at("td3").contains("eval_every"));
  ASSERT_TRUE(on.at("train/VAE-HA/seed0").params.contains("validation"));
  // Training only (no evaluation, no analysis, no report).
  const std::string train_only = " --set eval.episodes=0 --quiet --out ";
  ASSERT_EQ(run("run " + kControllers.string() + train_only + plain.string()).exit_code, 0);
  const Result r = run("run " + kControllers.string() + " --set train.eval_every=100 --set train.validation_episodes=1" +
                       train_only + validated.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(output_sha(plain, "agent.ckpt"), output_sha(validated, "agent.ckpt"));
  // (episodes.mcap differs: it attaches the job's parameters.)
  EXPECT_EQ(output_sha(plain, "episodes.csv"), output_sha(validated, "episodes.csv"));
  EXPECT_EQ(output_sha(plain, "training.csv"), output_sha(validated, "training.csv"));
  const std::string csv = runner::read_file(artifact_of(validated, "train", "validation.csv"));
  EXPECT_TRUE(artifact_of(plain, "train", "validation.csv").empty());
  // A validation follows the first episode to end at or past each multiple
  // of 100 steps, and the one that ends the training (260 steps): counted
  // from the episode table's total_steps, one random-mode row each.
  const std::string episodes = runner::read_file(artifact_of(validated, "train", "episodes.csv"));
  int expected = 0, next = 100;
  for (size_t p = episodes.find('\n'); p != std::string::npos && p + 1 < episodes.size(); p = episodes.find('\n', p + 1)) {
    const size_t eol = episodes.find('\n', p + 1);
    const int total = std::stoi(episodes.substr(episodes.rfind(',', eol) + 1));
    if (total < next && total < 260) continue;
    ++expected;
    while (next <= total) next += 100;
  }
  int rows = 0;
  for (size_t p = csv.find("\n"); p != std::string::npos && p + 1 < csv.size(); p = csv.find("\n", p + 1)) ++rows;
  EXPECT_GE(expected, 2) << episodes;
  EXPECT_EQ(rows, expected) << csv << episodes;
  EXPECT_NE(csv.find(",random,4,"), std::string::npos) << csv;
  fs::remove_all(plain);
  fs::remove_all(validated);
}

TEST(Machinery, KeepBestKeepsTheBestValidationsActorAndTheEvaluationDrivesIt) {
  std::string error = "no error";
  try {
    runner::plan(runner::load_manifest(kControllers, {"train.keep_best=true"}));
  } catch (const runner::ManifestError& e) {
    error = e.problems().front();
  }
  EXPECT_NE(error.find("train.keep_best: the best validation's actor needs validations"), std::string::npos) << error;

  const fs::path plain = fresh_dir("keep_best_off"), kept = fresh_dir("keep_best_on");
  const std::string validated = " --set train.eval_every=100 --set train.validation_episodes=2 --set eval.episodes=0 "
                                "--quiet --out ";
  ASSERT_EQ(run("run " + kControllers.string() + validated + plain.string()).exit_code, 0);
  const Result r = run("run " + kControllers.string() + " --set train.keep_best=true" + validated + kept.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Keeping the best changes nothing of the training.
  EXPECT_EQ(output_sha(plain, "agent.ckpt"), output_sha(kept, "agent.ckpt"));
  EXPECT_EQ(output_sha(plain, "validation.csv"), output_sha(kept, "validation.csv"));

  // The kept validation is the one of highest success over all its rows, the later of a tie.
  const fs::path train_dir = artifact_of(kept, "train", "agent.ckpt").parent_path();
  std::map<uint64_t, std::vector<logs::episode::ValidationPoint>> by_step;
  for (const auto& p : runner::read_validation_csv(train_dir / "validation.csv")) by_step[p.step].push_back(p);
  ASSERT_GE(by_step.size(), 2u);
  uint64_t want_step = 0;
  double want_success = -1;
  for (const auto& [step, points] : by_step) {
    if (runner::overall_success(points) >= want_success) {
      want_success = runner::overall_success(points);
      want_step = step;
    }
  }
  const json best = json::parse(runner::read_file(train_dir / runner::kBestValidationFile));
  EXPECT_EQ(best.at("step").get<uint64_t>(), want_step);
  EXPECT_DOUBLE_EQ(best.at("success").get<double>(), want_success);

  // load_agent (the evaluation's and the replay's) drives the kept actor:
  // replaced by a differently seeded one, its actions are that one's.
  const fs::path copy = fresh_dir("keep_best_copy");
  fs::copy(train_dir, copy);
  const runner::TrainSpec spec = runner::train_spec_from_params(
      json::parse(runner::read_file(copy / "meta.json")).at("params"), kControllers.parent_path());
  learn::Td3Config other_config = spec.td3;
  other_config.seed += 1;
  learn::Td3Agent other(other_config), last(spec.td3);
  other.save_actor(copy / runner::kBestActorFile);
  last.load(copy / "agent.ckpt");
  const std::vector<float> state(size_t(spec.td3.state_dim), 0.25f);
  const auto loaded = runner::load_agent(copy, kControllers.parent_path());
  EXPECT_EQ(loaded->act(state), other.act(state));
  EXPECT_NE(loaded->act(state), last.act(state));
  for (const fs::path& d : {plain, kept, copy}) fs::remove_all(d);
}

TEST(Machinery, GoldenRecomputesEveryContentHashFromTheFiles) {
  const fs::path dir = fresh_dir("golden");
  fs::create_directories(dir);
  // A manifest of its own, so that its golden file (m.golden.json) is the test's.
  std::ofstream(dir / "m.toml") << "include = [\"" + kManifest.string() + "\"]\n";
  const std::string args = (dir / "m.toml").string() + " --out " + (dir / "run").string();
  ASSERT_EQ(run("run " + args + " --quiet").exit_code, 0);
  ASSERT_EQ(run("golden " + args + " --write").exit_code, 0);
  Result same = run("golden " + args);
  EXPECT_EQ(same.exit_code, 0) << same.output;
  EXPECT_NE(same.output.find("all 3 artifacts match"), std::string::npos) << same.output;

  // One byte of the VAE's checkpoint changed, meta.json untouched.
  const fs::path vae_dir = artifact_of(dir / "run", "vae", "meta.json").parent_path();
  fs::path file;
  for (const auto& e : fs::directory_iterator(vae_dir)) {
    if (e.path().filename() != "meta.json" && e.is_regular_file()) file = e.path();
  }
  ASSERT_FALSE(file.empty());
  const std::string original = runner::read_file(file);
  std::string changed = original;
  changed[changed.size() / 2] ^= 0x20;
  std::ofstream(file, std::ios::binary | std::ios::trunc) << changed;
  Result tampered = run("golden " + args);
  EXPECT_EQ(tampered.exit_code, 1) << tampered.output;
  EXPECT_NE(tampered.output.find("vae/fov87.0: not complete"), std::string::npos) << tampered.output;
  EXPECT_NE(tampered.output.find(file.filename().string() + " does not match its hash"), std::string::npos)
      << tampered.output;
  std::ofstream(file, std::ios::binary | std::ios::trunc) << original;
  ASSERT_EQ(run("golden " + args).exit_code, 0);

  // A file meta.json does not list: only the recomputed hash sees it.
  std::ofstream(vae_dir / "extra.txt") << "not the job's\n";
  Result extra = run("golden " + args);
  EXPECT_EQ(extra.exit_code, 1) << extra.output;
  EXPECT_NE(extra.output.find("vae/fov87.0: the files of " + vae_dir.string() +
                              " do not give meta.json's content hash (not listed: extra.txt)"),
            std::string::npos)
      << extra.output;
  EXPECT_NE(extra.output.find("1 artifacts changed after their job wrote them"), std::string::npos) << extra.output;
  fs::remove_all(dir);
}
