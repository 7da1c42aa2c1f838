// The obstacle-avoidance data controller (paper Sec. III-B "Training Data":
// the depth dataset was recorded with "a simple obstacle avoidance controller
// trained with TD3 RL"): the `datactl` stage trains plain TD3 (no
// demonstrations) to reach random goals in the run's scenes and human modes,
// and `sim` jobs with sim.controller = "td3" drive with its policy.
//
// Its state cannot be the VAE's latent (the VAE is trained on this
// controller's data), so it is a cheap summary of the same depth frame: the
// nearest obstacle over each of `bins` column bins (a 1D laser scan, which is
// what obstacle avoidance needs), divided by the 6 m range, then d_G / 6 m
// and delta-alpha_G / pi (the floor and the ceiling are left out of the
// minimum: obstacle_scan in rollout.h).
// The human is in the depth frame, so no detection triple is needed.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "learn/td3.h"
#include "nav.h"
#include "rollout.h"
#include "engine/stage.h"

namespace runner {

struct DatactlState {
  int bins = 16;
  float range_m = 6.0f;  // the bins' scale; which pixels count: runner::obstacle_scan
  int dim() const { return bins + 2; }
};

// The state of one observation (dim() values, each in [-1, 1]).
std::vector<float> datactl_state(const Observation& obs, const raycast::CameraSpec& camera, const DatactlState& state);

struct DatactlSpec {
  // Its nav.controller is "datactl"; nav.state is unused. Its
  // progress_reward (datactl.progress_reward, always in the job's
  // parameters) is the reward per metre the robot came closer to the goal in
  // a step, on top of the training reward: the random warm-up almost never
  // reaches a goal, so with the terminal rewards alone there is little to
  // learn the goal from at a data controller's budget (runner/README.md has
  // the figures).
  TrainSpec train;
  DatactlState state;
};
DatactlSpec datactl_spec_from_params(const nlohmann::json& params, const std::filesystem::path& manifest_dir);

// The deterministic policy (no exploration noise) of an agent on this state.
Controller datactl_controller(learn::Td3Agent& agent, const DatactlSpec& spec);

// The spec and agent of a datactl artifact.
struct TrainedDatactl {
  DatactlSpec spec;
  std::unique_ptr<learn::Td3Agent> agent;
};
TrainedDatactl load_datactl(const std::filesystem::path& datactl_dir, const std::filesystem::path& manifest_dir);

// A fixed evaluation of any controller (empty: the scripted one): `episodes`
// sim episodes per scene and human mode of the spec, their streams from `seed`.
struct DatactlRates {
  int episodes = 0, success = 0, collision = 0, timeout = 0;
};
DatactlRates evaluate_datactl(const DatactlSpec& spec, uint64_t seed, int episodes, const Controller& controller);

void run_datactl_stage(StageContext& ctx);

}  // namespace runner
