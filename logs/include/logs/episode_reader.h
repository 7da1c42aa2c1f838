// The inverse of EpisodeLog: an episode log read back into typed episodes and
// steps, so that no caller decodes the topics' JSON by hand.
//
// An episode is the time window from its /episode/start message to the next
// one (EpisodeLog's callers give each episode its own window, as the runner's
// EpisodeLogger does). Within it, the step topics written by one
// EpisodeLog::step() share one log_time, which is how they are grouped into a
// step: poses carry no step number. Every value comes back exactly as written,
// except a step's yaw, which the log holds only as a quaternion: the reader
// returns the yaw nearest 2 atan2(z, w) whose half-angle sine and cosine give
// that quaternion again, which is the written yaw unless two yaws share one
// quaternion (a few percent of yaws, one ulp apart) or the yaw was outside
// (-2 pi, 2 pi] (it comes back shifted by 4 pi).
//
// The reader also checks what the writer guarantees: the duplicated topics
// (/robot/pose and /tf/robot, the human's three topics, /goal/pose and the
// start's goal) agree, a step has its action, reward and observation hash
// with one step number, and an episode's end names its start's index.
// Anything else is an EpisodeReadError naming the file, the topic and the
// log time.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "logs/episode.h"
#include "logs/mcap.h"

namespace logs::episode {

class EpisodeReadError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One EpisodeLog::step() as written (Step with the depth frame owned).
struct LoggedStep {
  uint64_t time_ns = 0;  // the messages' log_time
  uint32_t step = 0;
  Pose2 robot;
  std::optional<Pose2> human;  // absent: the human was not logged this step
  std::optional<DepthFrame> depth;  // absent: not logged, or not read (EpisodeReadOptions::depth)
  Action action;
  double reward = 0;
  uint64_t observation_hash = 0;
  bool operator==(const LoggedStep&) const = default;
};

struct LoggedEpisode {
  uint64_t start_time_ns = 0;
  EpisodeStart start;
  std::vector<Block> scene;  // empty when not read (EpisodeReadOptions::scene)
  std::vector<LoggedStep> steps;  // in time order
  std::optional<EpisodeEnd> end;  // absent: the log stops inside this episode
  uint64_t end_time_ns = 0;
  bool operator==(const LoggedEpisode&) const = default;
};

struct LoggedTrainingPoint {
  uint64_t time_ns = 0;
  TrainingPoint point;
  bool operator==(const LoggedTrainingPoint&) const = default;
};

struct LoggedValidationPoint {
  uint64_t time_ns = 0;
  ValidationPoint point;  // a null loss comes back as NaN
  bool operator==(const LoggedValidationPoint&) const = default;
};

struct EpisodeLogContents {
  // Metadata "pernav.run" with the "manifest.toml" and "checkpoints.txt"
  // attachments folded in; absent when the log has no such metadata.
  std::optional<RunInfo> run;
  std::vector<Attachment> attachments;  // all of them, in file order (job.json included)
  std::vector<LoggedEpisode> episodes;  // in time order
  std::vector<LoggedTrainingPoint> training;
  std::vector<LoggedValidationPoint> validation;  // /training/validation, in time order
  bool complete = true;  // false: ReadMode::recover stopped before the footer
  std::vector<std::string> problems;  // what recover mode skipped

  const Attachment* attachment(std::string_view name) const;  // nullptr when absent
  const LoggedEpisode* episode(uint64_t episode_index) const;  // nullptr when absent
};

struct EpisodeReadOptions {
  ReadMode mode = ReadMode::indexed;
  bool depth = true;  // the depth frames are most of a log's bytes
  bool scene = true;
  bool check_crcs = true;
  // false: the duplicated topics may disagree (a step's pose is /tf/robot's,
  // the human's /tf/human's). Replay turns it off: it compares every message
  // with its re-creation and names the one that differs.
  bool agreement = true;
};

EpisodeLogContents read_episode_log(const Reader& reader, const EpisodeReadOptions& options = {});
EpisodeLogContents read_episode_log(const std::filesystem::path& path, const EpisodeReadOptions& options = {});

// The yaw whose quaternion (0, 0, sin(yaw/2), cos(yaw/2)) is (z, w), nearest
// 2 atan2(z, w); 2 atan2(z, w) itself when no double gives (z, w) exactly.
double yaw_from_quaternion(double z, double w);
// The inverse of base64(); throws EpisodeReadError on a bad length, letter or padding.
std::vector<uint8_t> unbase64(std::string_view text);

}  // namespace logs::episode
