// runner personas generate SPEC.toml --out DIR [--seed S] [--paper INDEX]:
// a persona's demonstration set from a preference spec (experiments/personas/).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.h"
#include "personas/personas.h"

namespace runner {

namespace {

struct GenerateArgs {
  std::string spec;
  std::string out;
  uint64_t seed = 1;
  std::string paper = "experiments/demonstrations/index.toml";
  std::string scenes;  // default: the paper index's ../scenes
};

void run_generate(const GenerateArgs& a) {
  namespace fs = std::filesystem;
  const std::string scenes =
      a.scenes.empty() ? (fs::path(a.paper).parent_path().parent_path() / "scenes").string() : a.scenes;
  try {
    const personas::PersonaSpec spec = personas::load_persona_spec(a.spec, a.paper, scenes);
    personas::PlanSettings settings;
    settings.seed = a.seed;
    for (const auto& g : personas::generate_persona(spec, a.paper, scenes, a.out, settings)) {
      std::printf("%-60s person %-5s (winding %+6.2f rad) closest %.2f m%s\n", g.path.c_str(),
                  metrics::to_string(g.planned.person.side), g.planned.person.winding_rad, g.planned.person.closest_m,
                  g.planned.obstacle ? (std::string(", obstacle ") + metrics::to_string(g.planned.obstacle->side)).c_str() : "");
    }
    std::printf("%s\n", (fs::path(a.out) / "index.toml").string().c_str());
  } catch (const personas::PersonaError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    throw CLI::RuntimeError(2);
  } catch (const demos::DemonstrationError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    throw CLI::RuntimeError(2);
  }
}

}  // namespace

void register_personas(CLI::App& app) {
  CLI::App* personas = app.add_subcommand("personas", "persona demonstration sets");
  personas->require_subcommand(1);
  auto args = std::make_shared<GenerateArgs>();
  CLI::App* gen = personas->add_subcommand(
      "generate",
      "re-plans the robot's path of every demonstration of the scenarios a preference spec lists (side of the "
      "person and of an obstacle, clearance), keeping each paper situation; writes the files and DIR/index.toml "
      "(experiments/personas/README.md); exits 2 on a bad spec or a request the scene cannot meet (FILE:LINE)");
  gen->add_option("SPEC", args->spec, "the preference spec, e.g. experiments/persona-specs/wide_berth.toml")
      ->required()
      ->check(CLI::ExistingFile);
  gen->add_option("--out", args->out, "the persona's folder (created if missing)")->required();
  gen->add_option("--seed", args->seed, "jitter and tie breaking; a seed always gives the same bytes")->capture_default_str();
  gen->add_option("--paper", args->paper, "the paper's index (the situations and the inherited files)")
      ->capture_default_str()
      ->check(CLI::ExistingFile);
  gen->add_option("--scenes", args->scenes, "the scene folder (default: scenes/ next to the paper index's folder)");
  gen->callback([args] { run_generate(*args); });
}

}  // namespace runner
