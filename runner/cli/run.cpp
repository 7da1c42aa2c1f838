// runner run / status / clean / job / keys: the job-graph machinery's commands.
#include <sys/prctl.h>
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <set>

#include "engine/backend.h"
#include "commands.h"
#include "status.h"
#include "engine/manifest.h"
#include "pipeline/pipeline.h"
#include "pipeline/report.h"
#include "engine/stage.h"

namespace runner {
namespace fs = std::filesystem;

namespace {

struct ManifestArgs {
  std::string manifest;
  std::vector<std::string> overrides;
  std::string out;  // run folder; default runs/<run.name>
  std::vector<std::string> only;  // job names or name prefixes; empty: every job
};

void add_manifest_args(CLI::App* cmd, ManifestArgs& a) {
  cmd->add_option("manifest", a.manifest, "manifest file (TOML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--set", a.overrides, "override a manifest key: key=value (TOML value syntax)");
  cmd->add_option("--out", a.out, "run folder (default: runs/<run.name>)");
}

void add_only_arg(CLI::App* cmd, ManifestArgs& a) {
  cmd->add_option("--only", a.only,
                  "only these jobs and the jobs they read: a job name (e.g. personas) or a prefix of names "
                  "(train/VAE-HA takes every seed); repeatable");
}

// The jobs --only names: a name, or every job under NAME/. An unknown one is
// an error before anything runs.
std::vector<std::string> only_targets(const Graph& g, const std::vector<std::string>& only) {
  std::vector<std::string> targets;
  for (const std::string& o : only) {
    const size_t before = targets.size();
    for (const Job& job : g.jobs()) {
      if (job.name == o || job.name.rfind(o + "/", 0) == 0) targets.push_back(job.name);
    }
    if (targets.size() == before) {
      throw std::runtime_error("--only " + o + ": the manifest plans no job named " + o + " or " + o +
                               "/... (runner status --jobs lists them)");
    }
  }
  return targets;
}

struct Loaded {
  Manifest manifest;
  Graph graph;
  fs::path run_dir;
};

// check_inputs: parse the scenes and demonstrations the jobs read first (run, status).
Loaded load(const ManifestArgs& a, bool check_inputs = false) {
  Manifest m = load_manifest(a.manifest, a.overrides);
  Graph g = plan(m);
  if (!a.only.empty()) g = g.needed_by(only_targets(g, a.only));
  if (check_inputs) check_job_inputs(g, m.dir());
  fs::path run_dir = a.out.empty() ? default_run_folder(m) : fs::path(a.out);
  return {std::move(m), std::move(g), run_dir};
}

OutputMode output_mode(bool quiet, bool json, bool plain) {
  if (json) return OutputMode::kJson;
  if (quiet) return OutputMode::kQuiet;
  if (plain) return OutputMode::kPlain;
  return OutputMode::kAuto;
}

}  // namespace

void register_run(CLI::App& app) {
  static ManifestArgs args;
  static RunOptions options;
  static bool quiet = false, json = false, plain = false;
  CLI::App* cmd = app.add_subcommand("run", "run every stage of a manifest, reusing finished artifacts");
  add_manifest_args(cmd, args);
  add_only_arg(cmd, args);
  cmd->add_option("-j,--jobs", options.jobs,
                  "jobs at once (default: number of cores; slurm: tasks of an array at once, default no limit); "
                  "results do not depend on it");
  add_backend_options(cmd, options);
  cmd->add_flag("-q,--quiet", quiet, "print only failures and the summary");
  cmd->add_flag("--json", json, "machine-readable JSON lines on stdout");
  cmd->add_flag("--plain", plain, "progress as plain lines every 10 s (no terminal redraws)");
  cmd->callback([] {
    Loaded l = load(args, true);
    ArtifactStore store(l.run_dir);
    lock_run_folder(l.run_dir, "run");
    write_file_atomic(l.run_dir / "manifest.resolved.txt", l.manifest.canonical());
    options.output = output_mode(quiet, json, plain);
    options.manifest_dir = fs::absolute(l.manifest.dir());
    RunSummary summary = run_graph(l.graph, store, options);
    print_summary(summary, store, options.output == OutputMode::kAuto ? OutputMode::kPlain : options.output);
    if (!summary.ok()) std::exit(1);
    if (l.graph.find("analysis")) {
      const fs::path index = write_report(l.manifest, l.graph, store, summary);
      if (options.output == OutputMode::kJson) {
        std::printf("%s\n", nlohmann::json({{"event", "report"}, {"path", index.string()}}).dump().c_str());
      } else {
        std::fprintf(stderr, "report: %s\n", index.c_str());
      }
    }
  });
}

void register_status(CLI::App& app) {
  static ManifestArgs args;
  static bool jobs = false;
  CLI::App* cmd = app.add_subcommand(
      "status", "show done / pending / failed / damaged / interrupted jobs per stage; exit 1 if any failed, is damaged or was interrupted");
  add_manifest_args(cmd, args);
  add_only_arg(cmd, args);
  cmd->add_flag("--jobs", jobs, "a line per job: name, stage, state, wall time, key, artifact folder");
  cmd->callback([] {
    Loaded l = load(args, true);
    ArtifactStore store(l.run_dir);
    if (const int code = print_status(l.graph, store, jobs)) std::exit(code);
  });
}

void register_clean(CLI::App& app) {
  static ManifestArgs args;
  static bool dry_run = false;
  CLI::App* cmd = app.add_subcommand("clean", "remove artifacts, job files and logs the manifest no longer references");
  add_manifest_args(cmd, args);
  cmd->add_flag("-n,--dry-run", dry_run, "only list what would be removed");
  cmd->callback([] {
    Loaded l = load(args);
    ArtifactStore store(l.run_dir);
    if (!dry_run) lock_run_folder(l.run_dir, "clean");
    std::set<fs::path> keep;
    for (const Job& job : l.graph.jobs()) {
      keep.insert(store.dir(job));
      keep.insert(store.job_file(job));
      keep.insert(store.log_file(job));
    }
    int removed = 0;
    auto consider = [&](const fs::path& p) {
      if (keep.count(p)) return;
      std::printf("%s %s\n", dry_run ? "would remove" : "removing", p.c_str());
      if (!dry_run) fs::remove_all(p);
      ++removed;
    };
    if (fs::exists(l.run_dir / "artifacts")) {
      for (const auto& stage_dir : fs::directory_iterator(l.run_dir / "artifacts")) {
        for (const auto& e : fs::directory_iterator(stage_dir)) consider(e.path());
      }
    }
    for (const char* sub : {"jobs", "logs"}) {
      if (!fs::exists(l.run_dir / sub)) continue;
      for (const auto& e : fs::directory_iterator(l.run_dir / sub)) consider(e.path());
    }
    std::printf("%d entries %s\n", removed, dry_run ? "would be removed" : "removed");
  });
}

void register_job(CLI::App& app) {
  static std::string file;
  CLI::App* cmd = app.add_subcommand("job", "run one job file (what every backend starts)");
  cmd->add_option("file", file, "job file (JSON)")->required()->check(CLI::ExistingFile);
  cmd->callback([] {
    if (std::getenv("PERNAV_PROGRESS_FD")) {
      // Started by a local backend: die with it, so a killed run leaves no
      // orphan writing artifacts behind it.
      const pid_t parent = ::getppid();
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) std::exit(1);
    }
    execute_job_file(file, stage_table());
  });
}

void register_keys(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand("keys", "print every manifest key as a Markdown table");
  cmd->callback([] {
    std::printf("| key | type | default | meaning |\n| --- | --- | --- | --- |\n");
    for (const KeySpec& k : manifest_schema()) {
      auto number = [](double v) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%.10g", v);
        return std::string(buf);
      };
      std::string range;
      if (k.min || k.max) {
        range = " Range [" + (k.min ? number(*k.min) : "") + ", " + (k.max ? number(*k.max) : "") + "].";
      }
      if (!k.choices.empty()) {
        range = " One of:";
        for (const auto& c : k.choices) range += " `" + c + "`";
        range += ".";
      }
      std::printf("| `%s` | %s | %s | %s.%s |\n", k.path.c_str(), key_type_name(k.type).c_str(),
                  k.default_value.is_null() ? "required" : ("`" + k.default_value.dump() + "`").c_str(),
                  k.doc.c_str(), range.c_str());
    }
  });
}

}  // namespace runner
