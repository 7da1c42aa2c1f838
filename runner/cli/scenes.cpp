// runner scenes generate SPEC.toml --seed S --count N --out DIR: seeded scene
// files from a spec (world2d/scene_generator.h), each loaded back and checked
// before it is renamed into place.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "world2d/scene_generator.h"

namespace runner {

namespace {

struct GenerateArgs {
  std::string spec;
  uint64_t seed = 1;
  int count = 1;
  std::string out;
};

void run_generate(const GenerateArgs& a) {
  try {
    const world2d::SceneSpec spec = world2d::load_scene_spec(a.spec);
    const auto scenes = world2d::generate_scenes(spec, a.seed, a.count, a.out);
    double seconds = 0.0;
    int tries = 0;
    for (const auto& s : scenes) {
      std::printf("%s  (%d drawing%s, %.2f s)\n", s.path.c_str(), s.tries, s.tries == 1 ? "" : "s", s.seconds);
      seconds += s.seconds, tries += s.tries;
    }
    if (!scenes.empty()) {
      std::printf("%zu scenes in %.2f s: %.3f s and %.2f drawings per scene\n", scenes.size(), seconds,
                  seconds / double(scenes.size()), double(tries) / double(scenes.size()));
    }
  } catch (const world2d::SceneSpecError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    throw CLI::RuntimeError(2);
  }
}

}  // namespace

void register_scenes(CLI::App& app) {
  CLI::App* scenes = app.add_subcommand("scenes", "generated scenes");
  scenes->require_subcommand(1);
  auto args = std::make_shared<GenerateArgs>();
  CLI::App* gen = scenes->add_subcommand(
      "generate",
      "writes COUNT seeded scene files (one to three rooms, doors, furniture of real sizes) from a spec "
      "(world2d/README.md); each is loaded and checked before it is renamed into DIR; exits 2 on a bad "
      "or impossible spec (FILE:LINE)");
  gen->add_option("SPEC", args->spec, "the spec (TOML), e.g. experiments/scene-specs/home.toml")
      ->required()
      ->check(CLI::ExistingFile);
  gen->add_option("--seed", args->seed, "master seed; scene k of a seed is always the same bytes")->capture_default_str();
  gen->add_option("--count", args->count, "how many scenes")->capture_default_str()->check(CLI::Range(1, 10000));
  gen->add_option("--out", args->out, "folder for NAME_sSEED_KK.toml (created if missing)")->required();
  gen->callback([args] { run_generate(*args); });
}

}  // namespace runner
