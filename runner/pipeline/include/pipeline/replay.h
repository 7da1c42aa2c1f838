// Replay: re-create one episode of a job's log from what the log says (the
// job description attached as job.json, the episode's index), re-simulate it,
// write it as the job did and compare every message of the episode's time
// window byte for byte, topic by topic. Two topics are not re-created, and
// each result says how many of their messages it left out: /training and
// /training/validation come from the learner at that step, not the episode.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace runner {

// A topic logged in an episode's window that replay does not re-create.
struct LeftOutTopic {
  std::string topic;
  int messages = 0;  // in the episode's window
  std::string why;
};

// Adds `topic`'s messages to the list: to its entry if it has one, else as a
// new one at the end.
void add_left_out(std::vector<LeftOutTopic>& left_out, const LeftOutTopic& topic);

struct ReplayResult {
  int episode = 0;  // the episode replayed
  bool bit_exact = false;
  int steps_compared = 0;     // steps re-created
  int messages_compared = 0;  // messages found equal
  int first_differing_step = -1;  // the episode-start messages count as step 0, its end as the step after the last
  std::string topic;   // where the first difference is: "/robot/pose", "/camera/depth", ...
  std::string field;   // the JSON field in it ("pose.position.x", "data, pixel 517") or "message" (one side lacks it)
  std::string detail;  // logged vs replayed values
  std::vector<LeftOutTopic> left_out;  // in the order first met
};

// episode < 0: the last episode of the log. manifest_dir resolves relative
// scene paths; empty: found from the run folder.
ReplayResult replay_episode(const std::filesystem::path& log, int episode,
                            const std::filesystem::path& manifest_dir = {},
                            const std::filesystem::path& detail_log = {});

// Every episode of the log, in the log's order; the log is read, and the
// models it needs are loaded, once.
std::vector<ReplayResult> replay_every_episode(const std::filesystem::path& log,
                                               const std::filesystem::path& manifest_dir = {});

}  // namespace runner
