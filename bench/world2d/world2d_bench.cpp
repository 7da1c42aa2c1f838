// Prints world2d speed figures (median of repeats): environment steps per
// second (Box2D physics + human) for each human mode, the same with the
// scripted controller choosing the actions, and resets per second.
// Usage: world2d_bench [repeats=5] [steps=20000]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "common/rng.h"
#include "world2d/scripted.h"
#include "world2d/world2d.h"

using namespace world2d;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// Steps per second of Episode::step alone (resets excluded from the clock).
double step_rate(const Scene& scene, HumanMode mode, int steps, uint64_t seed, bool scripted) {
  Episode ep;
  EpisodeSpec spec;
  spec.human_mode = mode;
  common::Rng actions(seed, "bench-actions");
  double busy_s = 0.0;
  uint64_t episode = 0;
  int done_steps = 0;
  while (done_steps < steps) {
    ep.reset(scene, common::Rng(seed, "bench", episode++), spec);
    ScriptedController ctl;
    const auto t0 = std::chrono::steady_clock::now();
    while (!ep.done() && done_steps < steps) {
      const Action a = scripted ? ctl.act(ep)
                                : from_normalized(actions.uniform(-0.5, 1.0), actions.uniform(-1.0, 1.0));
      ep.step(a);
      ++done_steps;
    }
    busy_s += seconds_since(t0);
  }
  return done_steps / busy_s;
}

double reset_rate(const Scene& scene, HumanMode mode, int resets, uint64_t seed) {
  Episode ep;
  EpisodeSpec spec;
  spec.human_mode = mode;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < resets; ++i) ep.reset(scene, common::Rng(seed, "bench-reset", i), spec);
  return resets / seconds_since(t0);
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 5;
  const int steps = argc > 2 ? std::atoi(argv[2]) : 20000;
  const std::string dir = std::string(PERNAV_SOURCE_DIR) + "/experiments/scenes";
  const Scene scene = load_scene_by_name(dir, "living_room");
  std::printf("world2d_bench: scene living_room, %d repeats, %d steps each, median shown\n", repeats, steps);
  const HumanMode modes[] = {HumanMode::towards_robot, HumanMode::random_walk, HumanMode::static_human,
                             HumanMode::absent};
  for (HumanMode m : modes) {
    std::vector<double> r;
    for (int i = 0; i < repeats; ++i) r.push_back(step_rate(scene, m, steps, 100 + i, false));
    std::printf("  step, random actions, human %-13s %9.0f steps/s (min %.0f, max %.0f)\n", to_string(m),
                median(r), *std::min_element(r.begin(), r.end()), *std::max_element(r.begin(), r.end()));
  }
  for (HumanMode m : {HumanMode::towards_robot, HumanMode::absent}) {
    std::vector<double> r;
    for (int i = 0; i < repeats; ++i) r.push_back(step_rate(scene, m, steps / 4, 200 + i, true));
    std::printf("  step + scripted controller, human %-13s %9.0f steps/s\n", to_string(m), median(r));
  }
  {
    std::vector<double> r;
    for (int i = 0; i < repeats; ++i) r.push_back(reset_rate(scene, HumanMode::towards_robot, 200, 300 + i));
    std::printf("  reset (sampling, A*, Box2D world), human towards_robot %9.0f resets/s\n", median(r));
  }
  return 0;
}
