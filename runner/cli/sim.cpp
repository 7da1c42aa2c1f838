// runner sim: scripted-controller episodes in one scene, for a person to look
// at (one line an episode, a top-down picture, depth strips, an MCAP log).
#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "commands.h"
#include "pipeline/pipeline.h"
#include "world2d/world2d.h"

#ifndef PERNAV_SOURCE_DIR
#error "PERNAV_SOURCE_DIR must name the source tree (it holds experiments/scenes)"
#endif

namespace runner {
namespace fs = std::filesystem;

namespace {

// The scene folder when --scenes is not given: the repository's the runner
// was built from, wherever it runs, else the working directory's.
std::string default_scenes_dir() {
  const fs::path built_from = fs::path(PERNAV_SOURCE_DIR) / "experiments" / "scenes";
  if (fs::is_directory(built_from)) return built_from.string();
  return "experiments/scenes";
}

}  // namespace

void register_sim(CLI::App& app) {
  static std::string scene_name = "living_room", scenes_dir = default_scenes_dir(), out = "out/sim";
  static int episodes = 3, mode = 1, depth_every = 1;
  static uint64_t seed = 1;
  static double hfov = 87.0;
  CLI::App* cmd = app.add_subcommand("sim", "run episodes with the scripted controller and draw them");
  cmd->option_defaults()->always_capture_default();
  cmd->add_option("--scene", scene_name, "scene name (a file stem in --scenes)");
  cmd->add_option("--scenes", scenes_dir, "folder of scene files (default: the source tree's experiments/scenes, else ./experiments/scenes)");
  cmd->add_option("--episodes", episodes, "number of episodes")->check(CLI::Range(1, 100000));
  cmd->add_option("--seed", seed, "master seed");
  cmd->add_option("--human-mode", mode, "human behaviour (paper IV-C): 1 towards the robot, 2 random walk, 3 static, 4 absent")
      ->check(CLI::Range(1, 4));
  cmd->add_option("--hfov", hfov, "camera horizontal field of view, degrees")->check(CLI::Range(30.0, 170.0));
  cmd->add_option("--depth-every", depth_every, "log a depth frame every k-th step (0: none)")->check(CLI::Range(0, 1000));
  cmd->add_option("--out", out, "output folder");
  cmd->callback([] {
    const fs::path file = fs::path(scenes_dir) / (scene_name + ".toml");
    if (!fs::is_regular_file(file)) {
      std::string names;
      if (fs::is_directory(scenes_dir)) {
        for (const auto& n : world2d::list_scene_names(scenes_dir)) names += " " + n;
      }
      throw std::runtime_error("unknown scene '" + scene_name + "': no file " + file.string() +
                               (names.empty() ? "" : "; scenes in " + scenes_dir + ":" + names));
    }
    std::error_code ec;
    fs::create_directories(out, ec);
    const fs::path probe = fs::path(out) / ".write-test";
    if (ec || !std::ofstream(probe)) {
      throw std::runtime_error("cannot write to output folder " + out + (ec ? ": " + ec.message() : ""));
    }
    fs::remove(probe);

    std::printf("%s (%s), human mode %d, %d episodes, seed %llu\n", scene_name.c_str(), file.c_str(), mode,
                episodes, (unsigned long long)seed);
    run_scripted_episodes({file, scene_name, seed, mode, episodes, hfov, depth_every, out});
    std::printf("wrote %s/trajectories.svg, %s/depth_episode_*.png, %s/episodes.mcap, %s/episodes.csv\n",
                out.c_str(), out.c_str(), out.c_str(), out.c_str());
  });
}

}  // namespace runner
