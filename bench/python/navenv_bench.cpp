// Environment steps per second of runner::NavEnv stepped from C++ (physics,
// the human, the depth frame, detection and the observation hash: what one
// pernav.Env.step does), with the actions env_bench.py gives Python. Prints
// the median of the repeats. With --threads N, N environments stepped in N
// threads at once (the steps of all counted), and the CPU seconds each
// thread spent per step: the C++ side of VecEnv(N) without Python, to tell
// work the threads contend for (more CPU per step than one thread alone)
// from cores the machine did not give (the same CPU per step, less wall).
//   navenv_bench [--steps N] [--repeats R] [--scene NAME] [--threads N]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <thread>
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

double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

}  // namespace

int main(int argc, char** argv) {
  int steps = 2000, repeats = 5, threads = 1;
  runner::EnvSettings settings;
  settings.scenes_dir = std::string(PERNAV_SOURCE_DIR) + "/experiments/scenes";
  settings.scene = "living_room";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--steps")) steps = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--repeats")) repeats = std::atoi(argv[i + 1]);
    if (!std::strcmp(argv[i], "--scene")) settings.scene = argv[i + 1];
    if (!std::strcmp(argv[i], "--threads")) threads = std::max(1, std::atoi(argv[i + 1]));
  }
  if (threads > 1) {
    std::vector<runner::NavEnv> envs;
    for (int i = 0; i < threads; ++i) envs.emplace_back(settings);
    std::vector<double> rates, cpu_per_step;
    for (int r = 0; r < repeats; ++r) {
      std::vector<double> cpu(size_t(threads), 0.0);
      const auto t0 = std::chrono::steady_clock::now();
      std::vector<std::thread> pool;
      for (int i = 0; i < threads; ++i) {
        pool.emplace_back([&, i] {
          const double c0 = thread_cpu_s();
          steps_per_second(envs[size_t(i)], steps);
          cpu[size_t(i)] = thread_cpu_s() - c0;
        });
      }
      for (auto& t : pool) t.join();
      rates.push_back(double(steps) * threads / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      for (double c : cpu) cpu_per_step.push_back(c / steps);
    }
    std::sort(rates.begin(), rates.end());
    std::sort(cpu_per_step.begin(), cpu_per_step.end());
    std::printf("cpp_threads %d cpu_us_per_step %.1f cpp_env_steps_per_s %.1f\n", threads,
                1e6 * cpu_per_step[cpu_per_step.size() / 2], rates[rates.size() / 2]);
    return 0;
  }
  runner::NavEnv env(settings);
  std::vector<double> rates, cpu_per_step;
  for (int r = 0; r < repeats; ++r) {
    const double c0 = thread_cpu_s();
    rates.push_back(steps_per_second(env, steps));
    cpu_per_step.push_back((thread_cpu_s() - c0) / steps);
  }
  std::sort(rates.begin(), rates.end());
  std::sort(cpu_per_step.begin(), cpu_per_step.end());
  std::printf("cpp_threads 1 cpu_us_per_step %.1f cpp_env_steps_per_s %.1f\n", 1e6 * cpu_per_step[cpu_per_step.size() / 2],
              rates[rates.size() / 2]);
}
