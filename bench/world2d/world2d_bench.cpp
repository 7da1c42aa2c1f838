// Prints world2d speed figures (median of repeats): environment steps per
// second (Box2D physics + human) for each human mode, the same with the
// scripted controller choosing the actions, and resets per second.
// With --success N it instead prints how often the scripted controller
// reaches the goal: N episodes per scene and human mode 1-4.
// Usage: world2d_bench [repeats=5] [steps=20000] | world2d_bench --success N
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

int success_table(int per_cell) {
  const std::string dir = std::string(PERNAV_SOURCE_DIR) + "/experiments/scenes";
  int all = 0, all_goals = 0, all_collisions = 0;
  std::printf("scripted controller, %d episodes per scene and mode (goal / collision / timeout)\n", per_cell);
  for (const std::string& name : list_scene_names(dir)) {
    const Scene scene = load_scene_by_name(dir, name);
    Episode ep;
    std::printf("  %-12s", name.c_str());
    for (int m = 1; m <= 4; ++m) {
      int goals = 0, collisions = 0, timeouts = 0;
      for (int k = 0; k < per_cell; ++k) {
        EpisodeSpec spec;
        spec.human_mode = static_cast<HumanMode>(m);
        ep.reset(scene, common::Rng(77, "success", static_cast<uint64_t>(k * 10 + m)), spec);
        ScriptedController ctl;
        StepResult r;
        while (!r.done()) r = ep.step(ctl.act(ep));
        goals += r.termination == Termination::goal;
        collisions += r.termination == Termination::collision;
        timeouts += r.termination == Termination::timeout;
      }
      std::printf("  mode %d: %2d/%2d/%2d", m, goals, collisions, timeouts);
      all += per_cell;
      all_goals += goals;
      all_collisions += collisions;
    }
    std::printf("\n");
  }
  std::printf("  total: %d of %d reach the goal (%.1f %%), %d collisions\n", all_goals, all,
              100.0 * all_goals / all, all_collisions);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 2 && std::string(argv[1]) == "--success") return success_table(std::atoi(argv[2]));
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
