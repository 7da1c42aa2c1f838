// runner golden: compares the content hash of every artifact of a finished run
// with the golden file beside its manifest (MANIFEST without .toml +
// ".golden.json"), or rewrites that file on purpose with --write. This is the
// proof that a manifest's results are the same on every machine and backend.
#include <cstdio>
#include <cstdlib>

#include "commands.h"
#include "graph.h"
#include "manifest.h"
#include "plan.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

fs::path golden_path(const fs::path& manifest) {
  return manifest.parent_path() / (manifest.stem().string() + ".golden.json");
}

}  // namespace

void register_golden(CLI::App& app) {
  static std::string manifest_file, out;
  static std::vector<std::string> overrides;
  static bool write = false;
  CLI::App* cmd = app.add_subcommand(
      "golden", "check every artifact of a run against MANIFEST.golden.json (or rewrite it with --write)");
  cmd->add_option("manifest", manifest_file, "manifest file (TOML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--set", overrides, "override a manifest key, as for run");
  cmd->add_option("--out", out, "run folder (default: runs/<run.name>)");
  cmd->add_flag("--write", write, "write the run's hashes as the new golden file");
  cmd->callback([] {
    const Manifest m = Manifest::load(manifest_file, overrides);
    const Graph g = plan(m);
    const ArtifactStore store(out.empty() ? fs::path("runs") / m.get<std::string>("run.name") : fs::path(out));
    json actual = json::object();
    int incomplete = 0;
    for (const Job& job : g.jobs()) {
      std::string problem;
      if (store.check(job, &problem) != ArtifactStore::State::kComplete) {
        std::fprintf(stderr, "%s: not complete in %s%s%s\n", job.name.c_str(), store.run_dir().c_str(),
                     problem.empty() ? "" : ": ", problem.c_str());
        ++incomplete;
        continue;
      }
      actual[job.name] = store.content_hash(job);
    }
    if (incomplete) {
      std::fprintf(stderr, "%d jobs not complete: run the manifest first\n", incomplete);
      std::exit(1);
    }
    const fs::path golden = golden_path(manifest_file);
    if (write) {
      write_file_atomic(golden, json{{"manifest", fs::path(manifest_file).filename().string()}, {"artifacts", actual}}
                                        .dump(1) + "\n");
      std::printf("wrote %zu artifact hashes to %s\n", actual.size(), golden.c_str());
      return;
    }
    if (!fs::exists(golden)) {
      std::fprintf(stderr, "%s: no golden file (write one with --write)\n", golden.c_str());
      std::exit(1);
    }
    json expected;
    try {
      expected = json::parse(read_file(golden)).at("artifacts");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: not a golden file: %s\n", golden.c_str(), e.what());
      std::exit(1);
    }
    int differ = 0;
    for (const auto& [name, hash] : actual.items()) {
      if (!expected.contains(name)) {
        std::printf("%s: not in %s\n", name.c_str(), golden.c_str());
        ++differ;
      } else if (expected.at(name) != hash) {
        std::printf("%s: content %s, golden %s\n", name.c_str(), hash.get<std::string>().c_str(),
                    expected.at(name).get<std::string>().c_str());
        ++differ;
      }
    }
    for (const auto& [name, hash] : expected.items()) {
      if (!actual.contains(name)) {
        std::printf("%s: in %s but not planned by the manifest\n", name.c_str(), golden.c_str());
        ++differ;
      }
    }
    if (differ) {
      std::printf("%d of %zu artifacts differ from %s; if the change is deliberate: runner golden %s --out %s --write\n",
                  differ, actual.size(), golden.c_str(), manifest_file.c_str(), store.run_dir().c_str());
      std::exit(1);
    }
    std::printf("all %zu artifacts match %s\n", actual.size(), golden.c_str());
  });
}

}  // namespace runner
