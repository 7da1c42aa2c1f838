// What the page test checks the studio against, with the pipeline's code:
//   studio_probe depth SCENE_FILE X Y YAW [HX HY]   xxh64 of the camera's clean frame at that pose
//   studio_probe index INDEX_FILE                   every scenario and file (demos::load_all), one a line
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <span>
#include <string>

#include "common/hash.h"
#include "demos/demos.h"
#include "raycast/raycast.h"
#include "world2d/world2d.h"

namespace {

int depth(int argc, char** argv) {
  const world2d::Scene scene = world2d::load_scene(argv[2]);
  raycast::DepthCamera camera(scene);
  raycast::HumanInView human;
  if (argc == 8) human = {true, std::strtod(argv[6], nullptr), std::strtod(argv[7], nullptr)};
  const world2d::Pose2 pose{std::strtod(argv[3], nullptr), std::strtod(argv[4], nullptr), std::strtod(argv[5], nullptr)};
  const std::vector<float> frame = camera.render(pose, human);
  std::printf("%s\n", common::to_hex(common::xxh64_span(std::span<const float>(frame))).c_str());
  return 0;
}

int index(char** argv) {
  for (const auto& s : demos::load_all(argv[2])) {
    for (const auto& d : s.demonstrations) std::printf("%s %s %s\n", s.scenario.name.c_str(), d.scene.c_str(), d.source_path.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc >= 2 && std::string(argv[1]) == "depth" && (argc == 6 || argc == 8)) return depth(argc, argv);
    if (argc == 3 && std::string(argv[1]) == "index") return index(argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "studio_probe: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "usage: studio_probe depth SCENE_FILE X Y YAW [HX HY] | index INDEX_FILE\n");
  return 2;
}
