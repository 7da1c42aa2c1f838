// Environment steps per second of runner::NavEnv stepped from C++ (physics,
// the human, the depth frame, detection and the observation hash: what one
// pernav.Env.step does), with the actions env_bench.py gives Python. Prints
// the median of the repeats.
//   navenv_bench [--steps N] [--repeats R] [--scene NAME]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "pipeline/env.h"

namespace {

// As env_bench.py's: a smooth, changing command that explores the scene.
world2d::Action action(int t) { return world2d::from_normalized(std::cos(0.1 * t), std::sin(0.37 * t)); }

double steps_per_second(runner::NavEnv& env, int steps) {
  uint64_t next = 0;
  env.reset(1, next++);
  const auto t0 = std::chrono::steady_clock::now();
  for (int t = 0; t < steps; ++t) {
    if (env.episode().done()) env.reset(1, next++);
    env.step(action(t));
  }
  return steps / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  int steps = 2000, repeats = 5;
  runner::EnvSettings settings;
  settings.scenes_dir = std::string(PERNAV_SOURCE_DIR) + "/experiments/scenes";
  settings.scene = "living_room";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--steps")) steps = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--scene")) settings.scene = argv[i + 1];
  }
  runner::NavEnv env(settings);
  std::vector<double> rates;
  for (int r = 0; r < repeats; ++r) rates.push_back(steps_per_second(env, steps));
  std::sort(rates.begin(), rates.end());
  std::printf("cpp_env_steps_per_s %.1f\n", rates[rates.size() / 2]);
}
