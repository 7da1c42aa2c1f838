// Validation during training (issue 14's learning curves): every
// `every_steps` environment steps (at the end of the training episode that
// passes them) and once at the end, the current policy, without exploration
// noise, drives a fixed seeded set of episodes: `episodes` per scene and human
// mode 1-4, and `per_demo` starts randomized around every mode-5
// demonstration's start (its goal and human). The streams are named
// "validation/..." and drawn from the run's master seed, so every controller
// and training seed meets the same episodes, and none of the final
// evaluation's ("eval/...", "eval-scenario/..."). Validation episodes are
// neither learned from nor logged; they draw from no training stream, so a
// training's weights do not depend on whether it validates. Each validation
// also goes to the job's MCAP log (/training/validation, one message per
// split), and the report draws the curves from validation.csv.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learn/td3.h"
#include "logs/episode.h"
#include "raycast/raycast.h"
#include "rollout.h"

namespace runner {

struct TrainSpec;
class EpisodeLogger;

struct ValidationSpec {
  int every_steps = 0;  // 0: no validation
  int episodes = 2;     // per scene and human mode
  int per_demo = 2;     // per mode-5 demonstration
  // Keep the actor of the validation with the highest success over all its
  // episodes (the later one of a tie) as kBestActorFile beside the last
  // agent, with kBestValidationFile; the evaluation then drives that actor.
  bool keep_best = false;
  uint64_t seed = 0;    // the run's master seed
  std::vector<int> human_modes{1, 2, 3, 4};
};
// From a train job's "validation" parameter (absent: no validation).
ValidationSpec validation_from_params(const nlohmann::json& train_params);

inline constexpr const char* kBestActorFile = "best-actor.ckpt";
inline constexpr const char* kBestValidationFile = "best-validation.json";  // {step, episodes, success}
// Success over every episode of one validation (all its splits).
double overall_success(const std::vector<logs::episode::ValidationPoint>& points);

// The validation set of a training, in the order validate() drives it: every
// episode's scene (an index into the spec's scenes), split, index within its
// stream, stream key and spec (a scenario episode's start is set; a random
// one's start, goal and human are drawn from its key at reset).
struct ValidationEpisode {
  int scene = 0;
  std::string split;  // "random" or "scenario"
  int index = 0;
  uint64_t key = 0;
  world2d::EpisodeSpec spec;
};
std::vector<ValidationEpisode> validation_episodes(const TrainSpec& spec);

// A validation at environment step `step` after training episode `episode`
// (`last`: the latest losses): one point per split ("random", and "scenario"
// when there are demonstrations), each also written to `logger`.
using PolicyState = std::function<std::vector<float>(const Observation&, const world2d::Action&, bool)>;
std::vector<logs::episode::ValidationPoint> validate(const TrainSpec& spec,
                                                     const std::vector<std::unique_ptr<raycast::DepthCamera>>& cameras,
                                                     learn::Td3Agent& agent, const PolicyState& state_of, int step,
                                                     int episode, const learn::Td3UpdateStats& last,
                                                     EpisodeLogger& logger);

// validation.csv: its header, its rows, and the file read back (throws
// naming the file and line on a malformed one).
std::string validation_header();
std::string validation_rows(const std::vector<logs::episode::ValidationPoint>& points);
std::vector<logs::episode::ValidationPoint> read_validation_csv(const std::filesystem::path& path);

}  // namespace runner
