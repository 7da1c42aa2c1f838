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

// The controller's state of Env's observations as a demos or train job
// builds it (its state space from the job's parameters, its VAE and predictor
// found beside it in the run folder): a demonstration buffer's states are
// this encoder's, so a policy learned on them outside the runner can act.
class StateEncoder {
 public:
  // human_detection absent: the job's (a demos job's state always has it).
  // Throws EnvFileMissing naming a missing file, EnvError for an artifact of
  // another stage.
  explicit StateEncoder(const std::filesystem::path& artifact_dir, std::optional<bool> human_detection = {});
  ~StateEncoder();
  // last_action: the command that led to `obs` (ignored at an episode's
  // start, which restarts the state's episode memory).
  std::vector<float> encode(const Observation& obs, const world2d::Action& last_action, bool episode_start);
  int state_dim() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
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

// A demos job's demonstration buffer, demos.bin (stages/demos.cpp), row by
// row: states and next states state_dim floats each, actions the normalized
// two, rewards, dones 0 or 1.
struct DemoBuffer {
  int state_dim = 0;
  std::vector<float> states, actions, rewards, next_states;
  std::vector<uint8_t> dones;
};
DemoBuffer read_demo_buffer(const std::filesystem::path& path);  // throws naming the file and byte

}  // namespace runner
