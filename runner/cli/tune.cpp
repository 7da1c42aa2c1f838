// runner tune MANIFEST: the hyperparameter search of the manifest's [tune]
// section (tune.h). Every evaluation's jobs go into the run folder, so a
// killed search started again resumes where it stopped.
#include <cstdio>
#include <string>
#include <vector>

#include "commands.h"
#include "status.h"
#include "pipeline/pipeline.h"
#include "pipeline/tune.h"

namespace runner {
namespace fs = std::filesystem;

void register_tune(CLI::App& app) {
  static std::string manifest, out;
  static std::vector<std::string> overrides;
  static RunOptions run_options;
  static bool verbose = false;
  CLI::App* cmd = app.add_subcommand("tune", "search lambda_RL, lambda_BC and the reward terms with NLopt ([tune])");
  cmd->add_option("manifest", manifest, "manifest file (TOML) with a [tune] section")->required()->check(CLI::ExistingFile);
  cmd->add_option("--set", overrides, "override a manifest key for the search and every candidate: key=value");
  cmd->add_option("--out", out, "run folder (default: runs/<run.name>); the search writes RUN/tune/");
  cmd->add_option("-j,--jobs", run_options.jobs,
                  "jobs at once (default: number of cores; slurm: tasks of an array at once); results do not depend on it");
  add_backend_options(cmd, run_options);
  cmd->add_flag("-v,--verbose", verbose, "print every job's progress, not only one line per evaluation");
  cmd->callback([] {
    TuneOptions options;
    options.overrides = overrides;
    options.run = run_options;
    options.run.output = verbose ? OutputMode::kPlain : OutputMode::kQuiet;
    if (out.empty()) {
      // The run name is the manifest's; reading it here keeps run_tune's one load the checked one.
      options.run_dir = default_run_folder(load_manifest(manifest, overrides));
    } else {
      options.run_dir = out;
    }
    // Every evaluation's jobs go into the folder, so tune holds it as run does.
    options.on_checked = [&options] { lock_run_folder(options.run_dir, "tune"); };
    const TuneResult r = run_tune(manifest, options);
    std::fprintf(stderr, "tune: %zu evaluations (%d from the earlier trace), %s\n", r.trace.size(), r.reused,
                 r.stop_reason.c_str());
    if (r.trace.empty()) {
      std::fprintf(stderr, "tune: no evaluation ran\n");
    } else if (r.best < 0) {
      std::fprintf(stderr, "tune: no evaluation satisfies the constraints\n");
    } else {
      std::fprintf(stderr, "tune: best: evaluation %d, objective %.6g; manifest: %s\n", r.best,
                   r.trace[size_t(r.best)].objective, (options.run_dir / "tune" / "best.toml").c_str());
      std::fprintf(stderr, "tune: %s\n", within_noise_text(r.within_noise, r.objective_noise).c_str());
    }
    std::fprintf(stderr, "tune: report: %s\n", (options.run_dir / "tune" / "index.html").c_str());
  });
}

}  // namespace runner
