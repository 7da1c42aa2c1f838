// A trained controller as the eval stage runs it (nav.h's load_agent,
// load_vae, load_predictor and the StateBuilder of policy_controller), fed
// observations by a caller: what pernav.Policy binds.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include "pipeline/observation.h"

namespace runner {

struct PolicySettings {
  std::filesystem::path train_dir;  // a train artifact: meta.json, agent.ckpt
  // Where the train job's scenes and demonstrations are planned from (its
  // manifest's folder).
  std::filesystem::path manifest_dir;
  // Human detection in the state; absent: the training's (VAE-HU is
  // evaluated without it).
  std::optional<bool> human_detection;
};

class NavPolicy {
 public:
  // The VAE (and predictor) are the train job's inputs, found beside it in
  // its run folder. Throws std::invalid_argument naming a missing file.
  explicit NavPolicy(const PolicySettings& settings);
  ~NavPolicy();

  // The normalized action for one observation; episode_start at an
  // episode's first, which restarts the state's episode memory.
  std::vector<float> act(const Observation& obs, bool episode_start);
  int state_dim() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace runner
