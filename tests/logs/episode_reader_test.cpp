// The episode reader is the inverse of EpisodeLog: episodes written through
// it (laid out in time as the runner's EpisodeLogger does) come back equal,
// in every read mode and compression; malformed logs are refused with the
// file, the topic and the log time.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <unistd.h>

#include "common/hash.h"
#include "logs/episode.h"
#include "logs/episode_reader.h"
#include "logs/mcap.h"
#include "logs/testing/synthetic.h"

namespace fs = std::filesystem;
using namespace logs;
using namespace logs::episode;

namespace {

constexpr uint64_t kDt_ns = 100'000'000;

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("pernav-episode-reader-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

RunInfo run_info() {
  RunInfo info;
  info.run_id = "eval/VAE-HA/seed0";
  info.code_version = "0.1.0";
  info.manifest_hash = "abc123";
  info.configuration = "VAE-HA";
  info.checkpoint_hash = "cafe";
  info.seed = 18446744073709551557ull;  // above 2^53: the seed travels as text
  info.manifest_toml = "[run]\nseed = 1\n";
  info.checkpoint_hashes = {"aa11", "bb22"};
  return info;
}

// Episode e: 20 + 7 e steps, the human present in the first 12 steps of all
// but episode 1, depth on even steps, yaws across the whole circle.
LoggedEpisode make_episode(uint64_t e, uint64_t offset_ns) {
  LoggedEpisode ep;
  ep.start_time_ns = offset_ns;
  ep.start = {10 + e, 1000003 * e + 7, "living_room", "VAE-HA", "eval", int(e % 5) + 1, {1, 1.5, 0.25 * double(e)},
              {4.5, 3.5 + 0.1 * double(e), 0}};
  ep.scene = logs_test::room();
  const uint32_t steps = uint32_t(20 + 7 * e);
  for (uint32_t k = 0; k < steps; ++k) {
    LoggedStep s;
    s.time_ns = offset_ns + k * kDt_ns + 1;
    s.step = k;
    s.robot = {1 + 0.05 * k, 1.5 - 0.04 * k, -3.0 + 0.19 * k};  // past pi: yaws in (-2 pi, 2 pi] come back
    if (e != 1 && k < 12) s.human = Pose2{5 - 0.06 * k, 3, 0.1 * k - 0.7};
    if (k % 2 == 0) s.depth = logs_test::depth_frame(int(k));
    s.action = {0.4 - 0.01 * k, -0.1, 0.35, -0.31 + 0.001 * k};
    s.reward = k + 1 == steps ? 5.0 : -0.01 * k;
    s.observation_hash = common::xxh64("obs", k * 31 + e);
    ep.steps.push_back(s);
  }
  ep.end = EpisodeEnd{ep.start.episode_index, steps, e == 2 ? "collision" : "success", 1.25 + double(e)};
  ep.end_time_ns = offset_ns + steps * kDt_ns + 2;
  return ep;
}

struct Written {
  std::vector<LoggedEpisode> episodes;
  std::vector<LoggedTrainingPoint> training;
  std::vector<LoggedValidationPoint> validation;
};

Written write_log(Writer& w, int episodes) {
  EpisodeLog log(w);
  log.run_info(run_info());
  const std::string job = R"({"stage":"eval"})";
  w.write(Attachment{0, 0, "job.json", "application/json", {job.begin(), job.end()}});
  Written out;
  uint64_t offset = 0;
  for (int e = 0; e < episodes; ++e) {
    LoggedEpisode ep = make_episode(uint64_t(e), offset);
    log.start(ep.start_time_ns, ep.start, ep.scene);
    for (const LoggedStep& s : ep.steps) {
      log.step(Step{s.time_ns, s.step, s.robot, s.human, s.depth ? &*s.depth : nullptr, s.action, s.reward,
                    s.observation_hash});
      if (s.step % 5 == 4) {
        const LoggedTrainingPoint p{s.time_ns, {"td3bc", "critic_loss", uint64_t(out.training.size()), 0.5 * s.step}};
        log.training(p.time_ns, p.point);
        out.training.push_back(p);
      }
    }
    log.end(ep.end_time_ns, *ep.end);
    const LoggedValidationPoint v{ep.end_time_ns + 5, {uint64_t(100 * (e + 1)), uint64_t(e), e % 2 ? "scenario" : "random",
                                                       16, 0.25 * e, 0.5, 0.5 - 0.25 * e, 0.3, -1.5 + e, 0.1, -2, 0.5, 3}};
    log.validation(v.time_ns, v.point);
    out.validation.push_back(v);
    offset = ep.end_time_ns + 1'000'000'000;
    out.episodes.push_back(std::move(ep));
  }
  return out;
}

// The yaws come back through a quaternion: equal when the quaternion names
// one double, otherwise one that gives the same quaternion.
void expect_same_yaw_then_copy(Pose2& read, const Pose2& written) {
  EXPECT_EQ(std::sin(read.yaw_rad / 2), std::sin(written.yaw_rad / 2));
  EXPECT_EQ(std::cos(read.yaw_rad / 2), std::cos(written.yaw_rad / 2));
  EXPECT_NEAR(read.yaw_rad, written.yaw_rad, 1e-15);
  read.yaw_rad = written.yaw_rad;
}

void expect_equal(EpisodeLogContents got, const Written& want) {
  ASSERT_EQ(got.episodes.size(), want.episodes.size());
  for (size_t e = 0; e < got.episodes.size(); ++e) {
    ASSERT_EQ(got.episodes[e].steps.size(), want.episodes[e].steps.size());
    for (size_t k = 0; k < got.episodes[e].steps.size(); ++k) {
      LoggedStep& s = got.episodes[e].steps[k];
      const LoggedStep& w = want.episodes[e].steps[k];
      expect_same_yaw_then_copy(s.robot, w.robot);
      ASSERT_EQ(s.human.has_value(), w.human.has_value());
      if (s.human) expect_same_yaw_then_copy(*s.human, *w.human);
    }
    EXPECT_TRUE(got.episodes[e] == want.episodes[e]) << "episode " << e;
  }
  EXPECT_TRUE(got.training == want.training);
  EXPECT_TRUE(got.validation == want.validation);
  ASSERT_TRUE(got.run);
  EXPECT_TRUE(*got.run == run_info());
  ASSERT_NE(got.attachment("job.json"), nullptr);
  EXPECT_EQ(got.attachments.size(), 3u);
  EXPECT_EQ(got.attachment("nope"), nullptr);
  EXPECT_EQ(got.episode(9 + got.episodes.size()), &got.episodes.back());
  EXPECT_EQ(got.episode(3), nullptr);
  EXPECT_TRUE(got.complete);
}

TEST(EpisodeReader, ReadsBackWhatEpisodeLogWrote) {
  const fs::path dir = temp_dir();
  for (const Compression c : {Compression::zstd, Compression::lz4, Compression::none}) {
    WriterOptions o;
    o.compression = c;
    o.chunk_size_bytes = 64 * 1024;
    const fs::path path = dir / "episodes.mcap";
    Writer w(path, o);
    const Written want = write_log(w, 3);
    w.close();
    for (const ReadMode mode : {ReadMode::indexed, ReadMode::streamed}) {
      EpisodeReadOptions ro;
      ro.mode = mode;
      expect_equal(read_episode_log(path, ro), want);
    }
  }
  fs::remove_all(dir);
}

TEST(EpisodeReader, SkipsDepthAndSceneWhenAsked) {
  const fs::path dir = temp_dir();
  Writer w(dir / "e.mcap");
  Written want = write_log(w, 2);
  w.close();
  EpisodeReadOptions ro;
  ro.depth = ro.scene = false;
  for (LoggedEpisode& e : want.episodes) {
    e.scene.clear();
    for (LoggedStep& s : e.steps) s.depth.reset();
  }
  expect_equal(read_episode_log(dir / "e.mcap", ro), want);
  fs::remove_all(dir);
}

TEST(EpisodeReader, RecoversTheCompleteStepsOfAnInterruptedLog) {
  const fs::path dir = temp_dir();
  WriterOptions o;
  o.chunk_size_bytes = 20'000;  // chunk boundaries fall inside steps
  Written want;
  fs::path temp;
  {
    Writer w(dir / "cut.mcap", o);
    want = write_log(w, 3);
    temp = w.temp_path();
  }  // no close(): the temp file holds the chunks written so far
  EpisodeReadOptions ro;
  ro.mode = ReadMode::recover;
  const EpisodeLogContents got = read_episode_log(temp, ro);
  EXPECT_FALSE(got.complete);
  ASSERT_FALSE(got.episodes.empty());
  ASSERT_LE(got.episodes.size(), want.episodes.size());
  size_t steps = 0;
  for (size_t e = 0; e < got.episodes.size(); ++e) {
    const auto& g = got.episodes[e].steps;
    ASSERT_LE(g.size(), want.episodes[e].steps.size());
    for (size_t k = 0; k < g.size(); ++k) {
      EXPECT_EQ(g[k].observation_hash, want.episodes[e].steps[k].observation_hash);
      EXPECT_EQ(g[k].depth, want.episodes[e].steps[k].depth);
    }
    steps += g.size();
  }
  EXPECT_GT(steps, 0u);
  fs::remove_all(dir);
}

TEST(EpisodeReader, YawsComeBackExactlyWhenTheQuaternionNamesThem) {
  int exact = 0;
  const int n = 20001;
  for (int i = 0; i < n; ++i) {
    const double yaw = -M_PI + 2 * M_PI * i / (n - 1) + 1e-9 * i;
    const double got = yaw_from_quaternion(std::sin(yaw / 2), std::cos(yaw / 2));
    ASSERT_EQ(std::sin(got / 2), std::sin(yaw / 2)) << yaw;
    ASSERT_EQ(std::cos(got / 2), std::cos(yaw / 2)) << yaw;
    exact += got == yaw;
  }
  // Two yaws share a quaternion only where sine and cosine both round alike.
  EXPECT_GT(exact, n * 9 / 10);
  std::printf("yaw exact for %d of %d\n", exact, n);
}

TEST(EpisodeReader, Base64IsTheInverseOfTheWritersAndStrict) {
  std::vector<uint8_t> bytes;
  for (int len = 0; len < 9; ++len) {
    EXPECT_EQ(unbase64(base64(bytes)), bytes) << len;
    bytes.push_back(uint8_t(37 * len + 200));
  }
  EXPECT_THROW(unbase64("TWE"), EpisodeReadError);
  EXPECT_THROW(unbase64("TW=E"), EpisodeReadError);
  EXPECT_THROW(unbase64("TW*="), EpisodeReadError);
  EXPECT_THROW(unbase64("TWF="), EpisodeReadError);  // padding bits set
}

// A log whose messages are written by hand on EpisodeLog's channels.
class Malformed : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = temp_dir();
    path_ = dir_ / "bad.mcap";
    w_ = std::make_unique<Writer>(path_);
    log_ = std::make_unique<EpisodeLog>(*w_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void put(const TopicDef& t, uint64_t time, const std::string& text) {
    const uint16_t schema = w_->add_schema(t.schema_name, "jsonschema", json_schema(t.schema_name));
    w_->write_message(w_->add_channel(schema, t.topic, "json"), time, text);
  }
  std::string read_error() {
    w_->close();
    try {
      read_episode_log(path_);
    } catch (const EpisodeReadError& e) {
      return e.what();
    }
    return "no error";
  }
  void start() {
    EpisodeStart s;
    s.episode_index = 4;
    log_->start(0, s, logs_test::room());
  }
  void good_step(uint64_t t, uint32_t k) {
    log_->step(Step{t, k, {1, 2, 0.5}, std::nullopt, nullptr, {}, 0.0, 42});
  }
  fs::path dir_, path_;
  std::unique_ptr<Writer> w_;
  std::unique_ptr<EpisodeLog> log_;
};

TEST_F(Malformed, AWrongTypeNamesFileTopicTimeAndField) {
  start();
  good_step(1, 0);
  put(kAction, 2, R"({"timestamp":{"sec":0,"nsec":2},"step":1,"linear":0,"angular":0,"v_mps":"fast","omega_radps":0})");
  const std::string e = read_error();
  EXPECT_NE(e.find(path_.string() + ": /action at log_time 2: field 'v_mps': expected a number, got a string"),
            std::string::npos)
      << e;
}

TEST_F(Malformed, AStepWithoutItsRewardIsRefused) {
  start();
  put(kRobotTf, 1, frame_transform_json(1, "world", "base_link", {1, 2, 0}));
  put(kRobotPose, 1, pose_in_frame_json(1, "world", {1, 2, 0}));
  put(kAction, 1, action_json(1, 0, {}));
  put(kObservationHash, 1, observation_hash_json(1, 0, 9));
  good_step(2, 1);
  const std::string e = read_error();
  EXPECT_NE(e.find("the step at log_time 1: the step lacks its /action, /reward or /observation_hash"),
            std::string::npos)
      << e;
}

TEST_F(Malformed, DisagreeingPoseTopicsAreRefused) {
  start();
  put(kRobotTf, 1, frame_transform_json(1, "world", "base_link", {1, 2, 0}));
  put(kRobotPose, 1, pose_in_frame_json(1, "world", {1, 2.5, 0}));
  put(kAction, 1, action_json(1, 0, {}));
  put(kReward, 1, reward_json(1, 0, 0));
  put(kObservationHash, 1, observation_hash_json(1, 0, 9));
  EXPECT_NE(read_error().find("/robot/pose and /tf/robot disagree"), std::string::npos);
}

TEST_F(Malformed, StepNumbersMustAgreeAndIncrease) {
  start();
  good_step(1, 3);
  good_step(2, 3);
  EXPECT_NE(read_error().find("step 3 after step 3"), std::string::npos);
}

TEST_F(Malformed, AnEndMustNameItsStart) {
  start();
  good_step(1, 0);
  log_->end(5, EpisodeEnd{5, 1, "success", 0});
  EXPECT_NE(read_error().find("ends episode 5 inside episode 4's time window"), std::string::npos);
}

TEST_F(Malformed, StepsBeforeAnyEpisodeAreRefused) {
  good_step(1, 0);
  EXPECT_NE(read_error().find("/tf/robot at log_time 1: before the first /episode/start"), std::string::npos);
}

TEST_F(Malformed, ABadDepthImageIsRefused) {
  start();
  put(kDepth, 1, R"({"timestamp":{"sec":0,"nsec":1},"frame_id":"camera","width":2,"height":2,"encoding":"16UC1","step":4,"data":"AAAA"})");
  good_step(1, 0);
  EXPECT_NE(read_error().find("/camera/depth at log_time 1: data holds 3 bytes, not 2 x 2 x 2"), std::string::npos);
}

}  // namespace
