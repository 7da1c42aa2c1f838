// A tiny authoring tool: drives demonstration files in their scenes, prints
// what happened and writes one SVG of all of them.
//   demos_preview OUT.svg FILE.toml...
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "demos/demos.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s OUT.svg FILE.toml...\n", argv[0]);
    return 2;
  }
  const std::string scenes_dir = std::string(PERNAV_SOURCE_DIR) + "/experiments/scenes";
  std::vector<demos::Demonstration> ds;
  std::vector<demos::DrivenDemonstration> dr;
  world2d::Scene scene;
  int bad = 0;
  for (int i = 2; i < argc; ++i) {
    try {
      demos::Demonstration d = demos::load_demonstration(argv[i]);
      scene = world2d::load_scene_by_name(scenes_dir, d.scene);
      demos::DrivenDemonstration r = demos::drive(d, scene);
      const std::string why = demos::rejection(d, r, scene);
      std::printf("%s: %s after %zu steps (%.1f s, profile %.1f s), max deviation %.3f m at t=%.1f s, "
                  "min human distance %.2f m%s%s\n",
                  argv[i], world2d::to_string(r.termination), r.steps.size(), r.steps.size() * 0.1,
                  r.profile_duration_s, r.max_path_deviation_m, r.max_path_deviation_t_s, r.min_human_distance_m,
                  why.empty() ? "" : "\n  REJECTED: ", why.c_str());
      bad += why.empty() ? 0 : 1;
      ds.push_back(std::move(d));
      dr.push_back(std::move(r));
    } catch (const std::exception& e) {
      std::printf("%s\n", e.what());
      ++bad;
    }
  }
  if (!ds.empty()) demos::write_file_atomically(argv[1], demos::scenario_svg(scene, ds.front().scenario, ds, dr));
  return bad == 0 ? 0 : 1;
}
