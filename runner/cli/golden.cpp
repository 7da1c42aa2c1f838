// runner golden: compares the content hash of every artifact of a finished run
// with the golden file beside its manifest (MANIFEST without .toml +
// ".golden.json", or --golden FILE), or rewrites that file on purpose with
// --write. This is the proof that a manifest's results are the same on every
// machine and backend.
#include <cstdio>
#include <cstdlib>

#include "commands.h"
#include "engine/golden.h"
#include "engine/graph.h"
#include "engine/manifest.h"
#include "pipeline/pipeline.h"

namespace runner {
namespace fs = std::filesystem;

void register_golden(CLI::App& app) {
  static std::string manifest_file, out, golden;
  static std::vector<std::string> overrides;
  static bool write = false;
  CLI::App* cmd = app.add_subcommand(
      "golden", "check every artifact of a run against MANIFEST.golden.json (or rewrite it with --write)");
  cmd->add_option("manifest", manifest_file, "manifest file (TOML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--set", overrides, "override a manifest key, as for run");
  cmd->add_option("--out", out, "run folder (default: runs/<run.name>)");
  cmd->add_option("--golden", golden, "golden file (default: MANIFEST.golden.json beside the manifest)");
  cmd->add_flag("--write", write, "write the run's hashes as the new golden file");
  cmd->callback([] {
    const Manifest m = load_manifest(manifest_file, overrides);
    const Graph g = plan(m);
    const ArtifactStore store(out.empty() ? default_run_folder(m) : fs::path(out));
    const fs::path file = golden.empty() ? golden_path(manifest_file) : fs::path(golden);
    if (!check_golden(g, store, file, manifest_file, write)) std::exit(1);
  });
}

}  // namespace runner
