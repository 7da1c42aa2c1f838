// runner replay LOG --episode K: re-simulate one logged episode, compare every message.
#include <cstdio>
#include <cstdlib>

#include "commands.h"
#include "pipeline/replay.h"

namespace runner {

void register_replay(CLI::App& app) {
  static std::string log, manifest_dir, detail;
  static int episode = 0;
  static bool last = false;
  CLI::App* cmd = app.add_subcommand("replay", "re-simulate an episode of a job's MCAP log and compare every message of it byte for byte");
  cmd->add_option("log", log, "MCAP log of a job")->required()->check(CLI::ExistingFile);
  cmd->add_option("--episode", episode, "episode index in the log")->check(CLI::NonNegativeNumber);
  cmd->add_flag("--last", last, "the last episode in the log (instead of --episode)");
  cmd->add_option("--manifest-dir", manifest_dir, "folder that relative scene paths start from (default: from the run folder)");
  cmd->add_option("--detail", detail, "also write this episode with every depth frame to this MCAP file");
  cmd->callback([] {
    const ReplayResult r = replay_episode(log, last ? -1 : episode, manifest_dir, detail);
    if (r.bit_exact) {
      std::printf("episode %d: bit-exact (%d steps, every one of its %d messages)\n", r.episode, r.steps_compared,
                  r.messages_compared);
    } else {
      std::printf("episode %d: differs at step %d in %s (%s): %s\n", r.episode, r.first_differing_step,
                  r.topic.c_str(), r.field.c_str(), r.detail.c_str());
    }
    if (!detail.empty()) std::printf("wrote %s\n", detail.c_str());
    if (!r.bit_exact) std::exit(3);
  });
}

}  // namespace runner
