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
// training's weights do not depend on whether it validates.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "learn/td3.h"
#include "raycast/raycast.h"
#include "rollout.h"

namespace runner {

struct TrainSpec;

struct ValidationSpec {
  int every_steps = 0;  // 0: no validation
  int episodes = 2;     // per scene and human mode
  int per_demo = 2;     // per mode-5 demonstration
  uint64_t seed = 0;    // the run's master seed
  std::vector<int> human_modes{1, 2, 3, 4};
};
// From a train job's "validation" parameter (absent: no validation).
ValidationSpec validation_from_params(const nlohmann::json& train_params);

// validation.csv's header and one row per split ("random", "scenario") of a
// validation at environment step `step` after training episode `episode`;
// `last` holds the latest losses.
std::string validation_header();
using PolicyState = std::function<std::vector<float>(const Observation&, const world2d::Action&, bool)>;
std::string validate(const TrainSpec& spec, const std::vector<std::unique_ptr<raycast::DepthCamera>>& cameras,
                     learn::Td3Agent& agent, const PolicyState& state_of, int step, int episode,
                     const learn::Td3UpdateStats& last);

}  // namespace runner
