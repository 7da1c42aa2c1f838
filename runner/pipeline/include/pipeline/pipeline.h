// The navigation pipeline as the engine runs it: the manifest's key table,
// the stage kinds (datactl, sim, vae, predictor, demos, train, eval,
// analysis, tune_synthetic) and the planner that turns a manifest into their
// jobs. The pipeline uses the engine; the engine never includes this.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/graph.h"
#include "engine/manifest.h"
#include "engine/stage.h"

namespace runner {

// Every stage kind, in the order of the README's table.
const StageTable& stage_table();

// Every manifest key the pipeline understands (the README's key table).
const Schema& manifest_schema();

// Manifest::load against manifest_schema().
Manifest load_manifest(const std::filesystem::path& file, const std::vector<std::string>& overrides = {});

// The job graph of a manifest.
Graph plan(const Manifest& manifest);

// The run folder when no --out is given: runs/RUN_NAME (run.name).
std::filesystem::path default_run_folder(const Manifest& manifest);

// Parses every scene and demonstration file the graph's jobs name and drives
// each demonstration through its scene as the demos stage does, so that bad
// contents stop a run before anything is written: one ManifestError with
// every problem ("FILE:LINE: ..." for a scene, "FILE: t=T s (step K): ..."
// for a demonstration). `runner run` and `runner status` call it after plan().
void check_job_inputs(const Graph& graph, const std::filesystem::path& manifest_dir);

// `runner sim`: scripted-controller episodes of one scene file for a person
// to look at, written as a sim job writes them (episodes.mcap with job.json,
// so `runner replay` rebuilds them).
struct ScriptedEpisodes {
  std::filesystem::path scene_file;
  std::string scene_name;
  uint64_t seed = 1;
  int human_mode = 1;
  int episodes = 1;
  double camera_hfov_deg = 87.0;
  int depth_every = 1;
  std::filesystem::path out_dir;
};
void run_scripted_episodes(const ScriptedEpisodes& episodes);

}  // namespace runner
