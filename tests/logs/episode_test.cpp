// A synthetic episode (a room, a moving robot and human, depth frames)
// written through the episode helpers, read back by our reader, and left in
// PERNAV_LOGS_CHECK_DIR with a sidecar of expected counts for the Node check
// (tests/logs/mcap-check), which validates it with the official readers and
// @foxglove/schemas.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "common/hash.h"
#include "logs/episode.h"
#include "logs/episode_reader.h"
#include "logs/mcap.h"
#include "logs/testing/synthetic.h"

namespace fs = std::filesystem;
using namespace logs;
using namespace logs::episode;
using nlohmann::json;

namespace {

constexpr uint64_t kDt_ns = 100'000'000;  // control step 0.1 s

// The episode the test writes: kSteps steps, each with a depth frame; the human
// is present in the first kHumanSteps steps; kTrainingPoints training points
// (and one out of order, rejected) and kValidations validations.
constexpr uint64_t kSteps = 60;
constexpr uint64_t kHumanSteps = 40;
constexpr uint64_t kTrainingPoints = 5;
constexpr uint64_t kValidations = 2;

// The messages per topic that episode must hold, counted from the table
// above and the topic list of logs/README.md, not from the writer.
std::map<std::string, uint64_t> expected_counts() {
  return {
      // once per episode, at its start / end
      {"/episode/start", 1}, {"/scene", 1}, {"/tf/camera", 1}, {"/goal/pose", 1}, {"/episode/end", 1},
      // once per step
      {"/tf/robot", kSteps}, {"/robot/pose", kSteps}, {"/camera/depth", kSteps}, {"/action", kSteps},
      {"/reward", kSteps}, {"/observation_hash", kSteps},
      // once per step with the human present
      {"/tf/human", kHumanSteps}, {"/human/pose", kHumanSteps}, {"/human/marker", kHumanSteps},
      {"/training", kTrainingPoints}, {"/training/validation", kValidations},
  };
}

std::map<std::string, uint64_t> write_episode(const fs::path& path, WriterOptions o) {
  Writer w(path, o);
  EpisodeLog log(w);
  RunInfo info;
  info.run_id = "test-run";
  info.code_version = "0.1.0";
  info.seed = 12345678901234567ull;
  info.manifest_toml = "[run]\nseed = 12345678901234567\n";
  info.manifest_hash = common::sha256_hex(info.manifest_toml);
  info.configuration = "VAE-HA";
  info.checkpoint_hashes = {"aa11", "bb22"};
  log.run_info(info);
  EpisodeStart start;
  start.episode_index = 3;
  start.seed = info.seed;
  start.scene = "living_room";
  start.configuration = "VAE-HA";
  start.stage = "evaluation";
  start.human_mode = 1;
  start.robot_start = {1, 1, 0.5};
  start.goal = {4.5, 3.5, 0};
  const auto scene = logs_test::room();
  log.start(1, start, scene);
  const int steps = int(kSteps);
  for (int k = 0; k < steps; ++k) {
    const auto frame = logs_test::depth_frame(k);
    Step s;
    s.time_ns = uint64_t(k + 1) * kDt_ns;
    s.step = static_cast<uint32_t>(k);
    s.robot = {1 + 0.05 * k, 1 + 0.04 * k, 0.5 + 0.005 * k};
    if (k < int(kHumanSteps)) s.human = Pose2{5 - 0.06 * k, 3, M_PI};  // leaves the room after step 40
    s.depth = &frame;
    s.action = {0.4, -0.1, 0.35, -0.31};
    s.reward = k == steps - 1 ? 5.0 : 0.0;
    s.observation_hash = common::xxh64(frame.depth_mm.data(), frame.depth_mm.size() * 2, k);
    log.step(s);
  }
  log.end(uint64_t(steps + 1) * kDt_ns, EpisodeEnd{3, steps, "success", 5.0});
  for (int i = 0; i < int(kTrainingPoints); ++i) log.training(uint64_t(i + 1) * kDt_ns, TrainingPoint{"td3bc", "critic_loss", uint64_t(i), 1.0 / (i + 1)});
  EXPECT_THROW(log.training(kDt_ns, TrainingPoint{"td3bc", "critic_loss", 9, 0}), std::logic_error);
  // Validations, the second before any loss (null in the message).
  log.validation(2 * kDt_ns, ValidationPoint{1000, 7, "random", 16, 0.25, 0.5, 0.25, 0.31, -1.5, 0.2, -3.1, 0.04, 2.5});
  log.validation(3 * kDt_ns, ValidationPoint{1000, 7, "scenario", 24, 0.5, 0.5, 0, 0.4, 2.0, NAN, NAN, NAN, NAN});
  w.close();
  return log.message_counts();
}

void write_sidecar(const fs::path& mcap, const std::map<std::string, uint64_t>& counts) {
  json j;
  j["message_counts"] = counts;
  j["validated_schemas"] = {"foxglove.RawImage", "foxglove.FrameTransform", "foxglove.PoseInFrame",
                            "foxglove.SceneUpdate", "pernav.Action", "pernav.Reward", "pernav.EpisodeStart",
                            "pernav.EpisodeEnd", "pernav.ObservationHash", "pernav.TrainingPoint",
                            "pernav.ValidationPoint"};
  fs::path side = mcap;
  side.replace_extension(".expect.json");
  // Temp name + rename: the Node check may be reading the previous one.
  const fs::path temp = side.string() + ".tmp";
  std::ofstream(temp) << j.dump(2) << "\n";
  fs::rename(temp, side);
}

std::vector<uint8_t> unbase64(const std::string& s) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    return c == '+' ? 62 : 63;
  };
  std::vector<uint8_t> out;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : s) {
    if (c == '=') break;
    acc = acc << 6 | uint32_t(val(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(uint8_t(acc >> bits));
    }
  }
  return out;
}

TEST(EpisodeLog, WritesCheckFilesThatReadBack) {
  const fs::path dir = PERNAV_LOGS_CHECK_DIR;
  const fs::path corrupt_dir = PERNAV_LOGS_CHECK_DIR "-corrupt";
  fs::create_directories(dir);
  fs::create_directories(corrupt_dir);
  for (auto c : {Compression::zstd, Compression::lz4, Compression::none}) {
    WriterOptions o;
    o.compression = c;
    o.chunk_size_bytes = 256 * 1024;
    const fs::path p = dir / ("episode_" + std::string(c == Compression::none ? "none" : compression_name(c)) + ".mcap");
    const auto expected = expected_counts();
    const auto counts = write_episode(p, o);
    // The Node check compares what the official readers find with these
    // hand-counted numbers, not with the writer's own counter.
    write_sidecar(p, expected);
    EXPECT_EQ(counts, expected) << "the writer's counter";

    const Reader r(p);
    for (auto mode : {ReadMode::streamed, ReadMode::indexed}) {
      const auto res = r.read(mode);
      std::map<std::string, uint64_t> got;
      for (const auto& m : res.messages) ++got[res.channels.at(m.channel_id).topic];
      EXPECT_EQ(got, expected) << "read back, mode " << int(mode);
      ASSERT_EQ(res.metadata.size(), 1u);
      EXPECT_EQ(res.metadata[0].metadata.at("seed"), "12345678901234567");
      ASSERT_EQ(res.attachments.size(), 2u);
      EXPECT_EQ(res.attachments[0].name, "manifest.toml");
    }
    // The episode reader groups the messages into steps: every step and every
    // human-present step comes back once.
    try {
      const auto contents = read_episode_log(r);
      ASSERT_EQ(contents.episodes.size(), 1u);
      const auto& steps = contents.episodes[0].steps;
      EXPECT_EQ(steps.size(), kSteps);
      uint64_t with_human = 0;
      for (size_t k = 0; k < steps.size(); ++k) {
        EXPECT_EQ(steps[k].step, k);
        EXPECT_TRUE(steps[k].depth.has_value()) << "step " << k;
        with_human += steps[k].human.has_value();
      }
      EXPECT_EQ(with_human, kHumanSteps);
      EXPECT_EQ(contents.training.size(), kTrainingPoints);
      EXPECT_EQ(contents.validation.size(), kValidations);
    } catch (const EpisodeReadError& e) {
      ADD_FAILURE() << "read_episode_log: " << e.what();
    }
    // The depth frame survives JSON + base64 bit for bit.
    ReadOptions depth_only;
    depth_only.topics = {"/camera/depth"};
    depth_only.start_time_ns = depth_only.end_time_ns = 8 * kDt_ns;
    const auto one = r.read(ReadMode::indexed, depth_only);
    ASSERT_EQ(one.messages.size(), 1u);
    const json img = json::parse(one.messages[0].data);
    EXPECT_EQ(img["encoding"], "16UC1");
    EXPECT_EQ(img["step"], 256);
    EXPECT_EQ(img["timestamp"]["nsec"], 800000000);
    const auto data = unbase64(img["data"].get<std::string>());
    const auto frame = logs_test::depth_frame(7);
    ASSERT_EQ(data.size(), frame.depth_mm.size() * 2);
    EXPECT_EQ(0, std::memcmp(data.data(), frame.depth_mm.data(), data.size()));
    EXPECT_EQ(one.schemas.at(one.channels.at(one.messages[0].channel_id).schema_id).name, "foxglove.RawImage");

    if (c == Compression::zstd) {
      // The same file with one flipped byte in a chunk, for the Node check's failure test.
      auto bytes = std::vector<uint8_t>(r.bytes().begin(), r.bytes().end());
      bytes[bytes.size() / 3] ^= 0x01;
      const fs::path flipped = corrupt_dir / "episode_flipped.mcap";
      const fs::path temp = flipped.string() + ".tmp";
      std::ofstream(temp, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
      fs::rename(temp, flipped);
      write_sidecar(flipped, expected);
      EXPECT_THROW(Reader(flipped).read(ReadMode::streamed), McapError);
    }
  }
}

TEST(EpisodeMessages, FieldsFollowTheSchemas) {
  const json tf = json::parse(frame_transform_json(1'500'000'000, "world", "base_link", {1, 2, M_PI / 2}));
  EXPECT_EQ(tf["timestamp"]["sec"], 1);
  EXPECT_EQ(tf["timestamp"]["nsec"], 500000000);
  EXPECT_NEAR(tf["rotation"]["z"].get<double>(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(tf["rotation"]["w"].get<double>(), std::sqrt(0.5), 1e-12);
  const json scene = json::parse(scene_update_json(0, logs_test::room()));
  ASSERT_EQ(scene["entities"].size(), 7u);
  // A convex n-gon extrudes to 2(n-2) cap triangles + 2n side triangles.
  EXPECT_EQ(scene["entities"][6]["triangles"][0]["points"].size(), 3u * (2 * 3 + 2 * 5));
  const json human = json::parse(human_marker_json(0, {1, 1, 0}));
  EXPECT_EQ(human["entities"][0]["cylinders"][0]["size"]["z"], kHumanHeight_m);
  EXPECT_EQ(base64(std::vector<uint8_t>{'M', 'a'}), "TWE=");
  EXPECT_EQ(base64(std::vector<uint8_t>{'M', 'a', 'n'}), "TWFu");
  EXPECT_EQ(base64(std::vector<uint8_t>{'M'}), "TQ==");
  EXPECT_THROW(raw_image_json(0, DepthFrame{4, 4, {1, 2}}), std::invalid_argument);
  for (const TopicDef* t : {&kDepth, &kRobotTf, &kRobotPose, &kScene, &kAction, &kReward, &kEpisodeStart, &kEpisodeEnd,
                            &kObservationHash, &kTraining, &kValidation})
    EXPECT_TRUE(json::parse(json_schema(t->schema_name)).is_object()) << t->schema_name;
  EXPECT_THROW(json_schema("pernav.Nope"), std::out_of_range);
  const json v = json::parse(validation_point_json(5, ValidationPoint{8000, 80, "scenario", 24, 0.75, 0.25, 0, 0.4, 3, NAN, 1, 2, 3}));
  EXPECT_EQ(v["step"], 8000);
  EXPECT_EQ(v["split"], "scenario");
  EXPECT_TRUE(v["critic_loss"].is_null());
  EXPECT_EQ(v["q_mean"], 3.0);
}

// A log without validations has no validation channel: the logs of jobs that
// do not validate keep their bytes.
TEST(EpisodeLog, ValidationChannelOnlyWhenUsed) {
  const fs::path dir = fs::path(PERNAV_LOGS_CHECK_DIR "-validation");
  fs::create_directories(dir);
  auto topics = [&](bool validate) {
    const fs::path p = dir / (validate ? "with.mcap" : "without.mcap");
    {
      Writer w(p);
      EpisodeLog log(w);
      log.training(1, TrainingPoint{"td3", "critic_loss", 1, 0.5});
      if (validate) log.validation(2, ValidationPoint{100, 1, "random", 4, 0.25, 0.25, 0.5, 0.3, -1, 1, 2, 3, 4});
      w.close();
    }
    std::set<std::string> out;
    for (const auto& [id, ch] : Reader(p).read(ReadMode::indexed).channels) out.insert(ch.topic);
    return out;
  };
  EXPECT_FALSE(topics(false).count("/training/validation"));
  EXPECT_TRUE(topics(true).count("/training/validation"));
  EXPECT_EQ(topics(true).size(), topics(false).size() + 1);
  fs::remove_all(dir);
}

}  // namespace
