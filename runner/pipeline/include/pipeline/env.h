// One navigation episode at a time, built as the eval stage builds its
// episodes (eval_episode_spec: the same keys, starts, goals and humans) and
// observed as rollout() observes (the same frames and hashes), stepped by a
// caller instead of a controller: what the Python module binds.
#pragma once

#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "pipeline/observation.h"
#include "raycast/raycast.h"
#include "world2d/world2d.h"

namespace runner {

struct EnvSettings {
  std::string scenes_dir;  // where `scene` is looked up by name
  // Empty with a demonstration: the demonstration's scene.
  std::string scene;
  // Random episodes (paper Sec. IV-C, 1-4); a scenario's human is its own.
  int human_mode = 1;
  // A demonstration file: scenario episodes with its start (randomized around
  // it after an episode index 0), goal and human; empty: random episodes.
  std::string demonstration;
  // The file as a manifest plans it (e.g. "demonstrations/couch_static_1.toml"),
  // which keys the scenario's episodes; empty: `demonstration` as given.
  std::string demonstration_key;
  double camera_hfov_deg = 87.0;
  int max_steps = world2d::kMaxEpisodeSteps;
  world2d::RewardParams reward = world2d::RewardParams::training();
};

// Thrown for settings that name what does not exist (a scene, a file) or a
// value out of its range; the message names it.
class EnvError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};
// A file (scene, demonstration, scenes folder) that is not there.
class EnvFileMissing : public EnvError {
 public:
  using EnvError::EnvError;
};

class NavEnv {
 public:
  explicit NavEnv(const EnvSettings& settings);
  ~NavEnv();
  NavEnv(NavEnv&&) noexcept;
  NavEnv& operator=(NavEnv&&) noexcept;

  // Episode `index` of an eval job seeded `seed`: the runner's eval episode
  // of that index for this scene and human mode (or this scenario).
  void reset(uint64_t seed, uint64_t index);
  // One control step; the observation after it is observed even at the end.
  // Throws std::logic_error when the episode has ended or was never reset.
  world2d::StepResult step(const world2d::Action& command);

  bool started() const;
  // As the logs name it: "none" while running, "success", "collision" or "timeout".
  const char* outcome() const;
  const world2d::Episode& episode() const;
  const world2d::Scene& scene() const;
  const raycast::CameraSpec& camera() const;
  uint64_t rng_key() const;
  // Of the present state; the caller may take the depth frame (observe()
  // refills it).
  Observation& observation();
  uint64_t observation_hash() const;  // the hash rollout() logs, of the observation as observed

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace runner
