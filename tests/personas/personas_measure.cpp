// Authoring aid: the side and closest approach of every demonstration of an
// index (the paper's, or a persona's), and the furniture each one passes.
// build/tests/personas/personas_measure [INDEX.toml]
#include <cstdio>
#include <filesystem>

#include "personas/personas.h"

// --try SPEC: plans every request of a spec and reports each, writing nothing.
int try_spec(const std::string& root, const std::string& spec_path) {
  const std::string index = root + "/experiments/demonstrations/index.toml", scenes = root + "/experiments/scenes";
  const auto spec = personas::load_persona_spec(spec_path, index, scenes);
  const auto paper = demos::load_all(index);
  for (const auto& q : spec.scenarios) {
    for (const auto& sd : paper) {
      if (sd.scenario.name != q.scenario) continue;
      const world2d::Scene scene = world2d::load_scene_by_name(scenes, sd.scenario.scene);
      for (size_t k = 0; k < sd.demonstrations.size(); ++k) {
        try {
          const auto p = personas::plan_demonstration(sd.demonstrations[k], scene, q, "trial", {}, {}, k);
          std::printf("%-24s %zu ok: person %s closest %.2f%s\n", q.scenario.c_str(), k + 1, metrics::to_string(p.person.side),
                      p.person.closest_m, p.obstacle ? (std::string(" obstacle ") + metrics::to_string(p.obstacle->side)).c_str() : "");
        } catch (const std::exception& e) {
          std::printf("%-24s %zu REFUSED: %s\n", q.scenario.c_str(), k + 1, e.what());
        }
      }
    }
  }
  return 0;
}

int main(int argc, char** argv) {
  const std::string root = PERNAV_SOURCE_DIR;
  if (argc > 2 && std::string(argv[1]) == "--try") return try_spec(root, argv[2]);
  // --generate SPEC OUT: what `runner personas generate SPEC --out OUT` does (seed 1),
  // run from the source tree, for a build without the runner.
  if (argc > 3 && std::string(argv[1]) == "--generate") {
    const std::string index = "experiments/demonstrations/index.toml", scenes = "experiments/scenes";
    const auto spec = personas::load_persona_spec(argv[2], index, scenes);
    for (const auto& g : personas::generate_persona(spec, index, scenes, argv[3], {})) std::printf("%s\n", g.path.c_str());
    return 0;
  }
  const std::string index = argc > 1 ? argv[1] : root + "/experiments/demonstrations/index.toml";
  for (const auto& sd : demos::load_all(index)) {
    const world2d::Scene scene = world2d::load_scene_by_name(root + "/experiments/scenes", sd.scenario.scene);
    for (const auto& d : sd.demonstrations) {
      const auto driven = demos::drive(d, scene);
      const auto rec = personas::record_of(driven);
      const auto p = metrics::passing_of_person(rec);
      std::printf("%-28s person %-10s winding %+6.2f closest %.2f m at %.1f s  steps %zu%s\n",
                  std::filesystem::path(d.source_path).filename().c_str(), metrics::to_string(p.side), p.winding_rad,
                  p.closest_m, p.closest_t_s, driven.steps.size(), demos::rejection(d, driven, scene).empty() ? "" : " REJECTED");
      for (const auto& b : scene.furniture) {
        const auto c = personas::furniture_centre(scene, b.name);
        const auto q = metrics::passing_of_point(rec, c.x, c.y);
        if (q.side != metrics::PassingSide::not_passed) std::printf("    %-14s %-6s winding %+6.2f\n", b.name.c_str(), metrics::to_string(q.side), q.winding_rad);
      }
    }
  }
}
