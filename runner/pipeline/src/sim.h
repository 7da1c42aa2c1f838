// Simulation episodes with the scripted controller (or, in `sim` jobs with
// sim.controller = "td3", the datactl policy): the `sim` stage and the
// `runner sim` command. Outputs in the given folder: episodes.mcap (every
// episode, replayable), episodes.csv (one line an episode), trajectories.svg
// (the floor plan with every trajectory), depth_episode_K.png (a strip of
// depth frames of the first episodes) and, if asked, dataset.bin (dataset.h).
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "rollout.h"
#include "engine/stage.h"

namespace runner {

struct SimSpec {
  world2d::Scene scene;
  uint64_t seed = 1;
  int human_mode = 1;
  int episodes = 1;
  int max_steps = world2d::kMaxEpisodeSteps;
  double camera_hfov_deg = 87.0;
  int depth_every = 1;    // depth frames in the log: every k-th step (0: none)
  int dataset_every = 0;  // frames in dataset.bin: every k-th step (0: no dataset)
  std::string controller = "scripted";  // or "td3": the datactl job's policy (datactl.h)
};

// Reads a SimSpec from a sim job's parameters (scene file relative to manifest_dir).
SimSpec sim_spec_from_params(const nlohmann::json& params, const std::filesystem::path& manifest_dir);

// Episode k's random stream: the same for the stage, the command and replay.
uint64_t sim_episode_key(const SimSpec& spec, int k);

// Runs the spec's episodes into out_dir. `lines` (may be null) gets one line
// an episode for a person. An empty controller is the scripted one (a fresh
// one each episode).
std::vector<EpisodeRecord> simulate(const SimSpec& spec, const std::filesystem::path& out_dir,
                                    const nlohmann::json& job, Progress* progress, std::FILE* lines,
                                    const Controller& controller = {});

// Re-runs episode k exactly as simulate() did with the same controller (for replay).
EpisodeRecord simulate_one(const SimSpec& spec, int k, const StepHook& hook = {}, const Controller& controller = {});

std::string describe(const EpisodeRecord& rec);

}  // namespace runner
