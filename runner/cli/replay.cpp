// runner replay LOG --episode K | --last | --all: re-simulate logged episodes,
// compare every message of each.
#include <cstdio>
#include <cstdlib>

#include "commands.h"
#include "pipeline/replay.h"

namespace runner {
namespace {

// "; not re-created: /training/validation (2 messages: why)", or nothing.
std::string left_out_text(const std::vector<LeftOutTopic>& left_out) {
  std::string out;
  for (const LeftOutTopic& l : left_out) {
    out += (out.empty() ? "; not re-created: " : ", ") + l.topic + " (" + std::to_string(l.messages) +
           (l.messages == 1 ? " message: " : " messages: ") + l.why + ")";
  }
  return out;
}

void print_result(const ReplayResult& r) {
  if (r.bit_exact) {
    std::printf("episode %d: bit-exact (%d steps, every one of its %d messages)%s\n", r.episode, r.steps_compared,
                r.messages_compared, left_out_text(r.left_out).c_str());
  } else {
    std::printf("episode %d: differs at step %d in %s (%s): %s\n", r.episode, r.first_differing_step, r.topic.c_str(),
                r.field.c_str(), r.detail.c_str());
  }
}

// Each episode that differs, then one line for the whole log; false if any differs.
bool print_every_result(const std::vector<ReplayResult>& results) {
  int exact = 0;
  long steps = 0, messages = 0;
  std::vector<LeftOutTopic> left_out;
  for (const ReplayResult& r : results) {
    if (!r.bit_exact) print_result(r);
    exact += r.bit_exact;
    steps += r.steps_compared;
    messages += r.messages_compared;
    for (const LeftOutTopic& l : r.left_out) add_left_out(left_out, l);
  }
  std::printf("%d of %zu episodes bit-exact (%ld steps, %ld messages compared)%s\n", exact, results.size(), steps,
              messages, left_out_text(left_out).c_str());
  return exact == int(results.size());
}

}  // namespace

void register_replay(CLI::App& app) {
  static std::string log, manifest_dir, detail;
  static int episode = 0;
  static bool last = false, all = false;
  CLI::App* cmd = app.add_subcommand("replay", "re-simulate an episode of a job's MCAP log and compare every message of it byte for byte");
  cmd->add_option("log", log, "MCAP log of a job")->required()->check(CLI::ExistingFile);
  auto* one = cmd->add_option("--episode", episode, "episode index in the log")->check(CLI::NonNegativeNumber);
  auto* at_end = cmd->add_flag("--last", last, "the last episode in the log (instead of --episode)");
  auto* every = cmd->add_flag("--all", all, "every episode of the log, in its order; prints those that differ and a summary");
  cmd->add_option("--manifest-dir", manifest_dir, "folder that relative scene paths start from (default: from the run folder)");
  auto* detail_option = cmd->add_option("--detail", detail, "also write this episode with every depth frame to this MCAP file");
  every->excludes(one)->excludes(at_end)->excludes(detail_option);
  one->excludes(at_end);
  cmd->callback([] {
    if (all) {
      if (!print_every_result(replay_every_episode(log, manifest_dir))) std::exit(3);
      return;
    }
    const ReplayResult r = replay_episode(log, last ? -1 : episode, manifest_dir, detail);
    print_result(r);
    if (!detail.empty()) std::printf("wrote %s\n", detail.c_str());
    if (!r.bit_exact) std::exit(3);
  });
}

}  // namespace runner
