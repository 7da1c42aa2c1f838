// Replay: re-create one episode of a job's log from what the log says (the
// job description attached as job.json, the episode's index), re-simulate it
// and compare every logged step.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace runner {

struct ReplayResult {
  int episode = 0;  // the episode replayed
  bool bit_exact = false;
  int steps_compared = 0;
  int first_differing_step = -1;
  std::string field;   // what differed first: "observation", "robot position", "action", ...
  std::string detail;  // logged vs replayed values
};

// episode < 0: the last episode of the log. manifest_dir resolves relative
// scene paths; empty: found from the run folder.
ReplayResult replay_episode(const std::filesystem::path& log, int episode,
                            const std::filesystem::path& manifest_dir = {},
                            const std::filesystem::path& detail_log = {});

}  // namespace runner
