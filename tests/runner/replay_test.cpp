// `runner replay` on a real sim job's log and on copies of it rewritten with
// logs' writer (a valid MCAP file, CRCs recomputed) with one value changed:
// each change is named by step, topic and field; the untouched copy replays
// bit-exact.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>

#include <nlohmann/json.hpp>

#include "logs/episode_reader.h"
#include "logs/mcap.h"
#include "runner_process.h"

namespace fs = std::filesystem;
using nlohmann::json;
using runner_test::Result;
using runner_test::run;

namespace {

const fs::path kManifest = PERNAV_TEST_MANIFEST;
const fs::path kRunDir = runner_test::fresh_dir("pernav_replay", "run");

struct RemoveRunDir : testing::Environment {
  void TearDown() override { fs::remove_all(kRunDir); }
};
const auto* const kCleanup = testing::AddGlobalTestEnvironment(new RemoveRunDir);

// One sim job's log (2 episodes, depth every 3rd step), made once.
const fs::path& sim_log() {
  static fs::path log;
  if (log.empty()) {
    const Result r = run("run " + kManifest.string() + " --out " + kRunDir.string() + " --quiet");
    EXPECT_EQ(r.exit_code, 0) << r.output;
    log = runner_test::artifact_of(kRunDir, "sim", "episodes.mcap");
  }
  return log;
}

// A copy of `log` whose message on `topic` at `time_ns` goes through `change`
// (none: an unchanged copy), written by logs' writer.
fs::path rewrite(const fs::path& log, const std::string& name, const std::string& topic, uint64_t time_ns,
                 const std::function<void(json&)>& change) {
  const logs::ReadResult all = logs::Reader(log).read(logs::ReadMode::indexed);
  const fs::path out = log.parent_path().parent_path().parent_path().parent_path() / (name + ".mcap");
  logs::Writer w(out);
  for (const auto& [id, s] : all.schemas) w.write(s);
  for (const auto& [id, c] : all.channels) w.write(c);
  for (const auto& a : all.attachments) w.write(a);
  for (const auto& m : all.metadata) w.write(m);
  int changed = 0;
  for (logs::Message m : all.messages) {
    if (change && all.channels.at(m.channel_id).topic == topic && m.log_time_ns == time_ns) {
      json j = json::parse(m.data.begin(), m.data.end());
      change(j);
      const std::string text = j.dump();
      m.data.assign(text.begin(), text.end());
      ++changed;
    }
    w.write(m);
  }
  w.close();
  EXPECT_EQ(changed, change ? 1 : 0) << topic << " at " << time_ns;
  return out;
}

const logs::episode::LoggedEpisode& episode(int k) {
  static const logs::episode::EpisodeLogContents contents = logs::episode::read_episode_log(sim_log());
  return contents.episodes.at(size_t(k));
}

// An episode's messages by the layout of logs/README.md: four at its start
// (/episode/start, /scene, /tf/camera, /goal/pose), five each step (/tf/robot,
// /robot/pose, /action, /reward, /observation_hash), three more where the
// human is (/tf/human, /human/pose, /human/marker), a depth frame every 3rd
// step (the manifest's sim.depth_every) and one at its end.
size_t expected_messages(const logs::episode::LoggedEpisode& e) {
  size_t n = 4 + 1;
  for (const auto& s : e.steps) n += 5 + (s.human ? 3 : 0) + (s.step % 3 == 0 ? 1 : 0);
  return n;
}

Result replay(const fs::path& log, int k) {
  return run("replay " + log.string() + " --episode " + std::to_string(k) + " --manifest-dir " +
             kManifest.parent_path().string());
}

}  // namespace

TEST(Replay, EveryMessageOfAnUntouchedLogIsReproduced) {
  const fs::path copy = rewrite(sim_log(), "untouched", "", 0, {});
  for (int k : {0, 1}) {
    for (const fs::path& log : {sim_log(), copy}) {
      const Result r = log == copy ? replay(log, k) : run("replay " + log.string() + " --episode " + std::to_string(k));
      EXPECT_EQ(r.exit_code, 0) << r.output;
      EXPECT_NE(r.output.find("bit-exact (" + std::to_string(episode(k).steps.size()) + " steps, every one of its " +
                              std::to_string(expected_messages(episode(k))) + " messages)\n"),
                std::string::npos)
          << r.output;
    }
  }
}

TEST(Replay, ARobotPoseMovedByOneCentimetreIsFound) {
  const fs::path log = rewrite(sim_log(), "pose", "/robot/pose", episode(1).steps.at(5).time_ns,
                               [](json& j) { j["pose"]["position"]["x"] = j["pose"]["position"]["x"].get<double>() + 0.01; });
  const Result r = replay(log, 1);
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("episode 1: differs at step 5 in /robot/pose (pose.position.x): logged "), std::string::npos)
      << r.output;
  EXPECT_EQ(replay(log, 0).exit_code, 0);  // the other episode is untouched
}

TEST(Replay, AChangedNormalisedActionIsFound) {
  const fs::path log = rewrite(sim_log(), "action", "/action", episode(0).steps.at(7).time_ns,
                               [](json& j) { j["linear"] = j["linear"].get<double>() * 0.5 + 0.25; });
  const Result r = replay(log, 0);
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("episode 0: differs at step 7 in /action (linear): logged "), std::string::npos) << r.output;
}

TEST(Replay, OneChangedDepthByteIsFound) {
  // Depth frames are logged every 3rd step: step 6 has one.
  const fs::path log = rewrite(sim_log(), "depth", "/camera/depth", episode(1).steps.at(6).time_ns, [](json& j) {
    std::vector<uint8_t> bytes = logs::episode::unbase64(j["data"].get<std::string>());
    bytes.at(2 * 517 + 1) ^= 0x01;  // pixel 517 changes by 256 mm
    j["data"] = logs::episode::base64(bytes);
  });
  const Result r = replay(log, 1);
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("episode 1: differs at step 6 in /camera/depth (data, pixel 517): logged "), std::string::npos)
      << r.output;
}

TEST(Replay, AChangedSceneUpdateFieldIsFound) {
  // The scene is logged at the episode's start: its messages count as step 0.
  const fs::path log = rewrite(sim_log(), "scene", "/scene", episode(0).start_time_ns, [](json& j) {
    json& p = j["entities"][1]["triangles"][0]["points"][2];
    p["x"] = p["x"].get<double>() + 0.05;
  });
  const Result r = replay(log, 0);
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("episode 0: differs at step 0 in /scene (entities[1].triangles[0].points[2].x): logged "),
            std::string::npos)
      << r.output;
}

TEST(Replay, ACopiedLogWithoutItsSceneFilesSuggestsManifestDir) {
  const fs::path elsewhere = runner_test::fresh_dir("pernav_replay", "copied");
  fs::create_directories(elsewhere);
  fs::copy_file(sim_log(), elsewhere / "episodes.mcap");
  const std::string cmd = "cd " + elsewhere.string() + " && " + std::string(PERNAV_RUNNER_EXE) + " replay episodes.mcap 2>&1";
  std::FILE* p = ::popen(cmd.c_str(), "r");
  std::string out(4096, '\0');
  out.resize(std::fread(out.data(), 1, out.size(), p));
  const int status = ::pclose(p);
  EXPECT_EQ(WEXITSTATUS(status), 1) << out;
  EXPECT_NE(out.find("is not found from"), std::string::npos) << out;
  EXPECT_NE(out.find("pass --manifest-dir"), std::string::npos) << out;
  fs::remove_all(elsewhere);
}
