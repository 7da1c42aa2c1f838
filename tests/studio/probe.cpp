// What the page test checks the studio against, with the pipeline's code:
//   studio_probe depth SCENE_FILE X Y YAW [HX HY]   xxh64 of the camera's clean frame at that pose
//   studio_probe index INDEX_FILE                   every scenario and file (demos::load_all), one a line
//   studio_probe driven SCENE_FILE DEMO_FILE T      the demonstration driven (demos::drive): the step
//       whose time is nearest T, as JSON {step, t_s, pose: [x, y, yaw], human: [x, y] | null, hash},
//       hash: the camera's clean frame there, with the human where the episode has it
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <span>
#include <stdexcept>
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

int driven(char** argv) {
  const world2d::Scene scene = world2d::load_scene(argv[2]);
  const demos::DrivenDemonstration dr = demos::drive(demos::load_demonstration(argv[3]), scene);
  if (dr.steps.empty()) throw std::runtime_error("the demonstration drove no step");
  const double t = std::strtod(argv[4], nullptr);
  size_t k = 0;
  for (size_t i = 1; i < dr.steps.size(); ++i) {
    if (std::abs(dr.steps[i].t_s - t) < std::abs(dr.steps[k].t_s - t)) k = i;
  }
  const demos::DrivenStep& st = dr.steps[k];
  raycast::DepthCamera camera(scene);
  raycast::HumanInView human;
  if (st.human_present) human = {true, st.human.x, st.human.y};
  const std::vector<float> frame = camera.render(st.robot, human);
  std::printf("{\"step\": %zu, \"t_s\": %.17g, \"pose\": [%.17g, %.17g, %.17g], ", k, st.t_s, st.robot.x, st.robot.y, st.robot.yaw);
  if (st.human_present) {
    std::printf("\"human\": [%.17g, %.17g], ", st.human.x, st.human.y);
  } else {
    std::printf("\"human\": null, ");
  }
  std::printf("\"hash\": \"%s\"}\n", common::to_hex(common::xxh64_span(std::span<const float>(frame))).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc >= 2 && std::string(argv[1]) == "depth" && (argc == 6 || argc == 8)) return depth(argc, argv);
    if (argc == 3 && std::string(argv[1]) == "index") return index(argv);
    if (argc == 5 && std::string(argv[1]) == "driven") return driven(argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "studio_probe: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "usage: studio_probe depth SCENE_FILE X Y YAW [HX HY] | index INDEX_FILE | driven SCENE_FILE DEMO_FILE T\n");
  return 2;
}
