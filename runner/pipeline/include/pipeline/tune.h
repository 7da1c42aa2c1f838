// Hyperparameter search (`runner tune`, runner/README.md, "runner tune"): NLopt's
// derivative-free algorithms over lambda_RL, lambda_BC and the reward terms.
// Each objective evaluation is an ordinary job graph of the runner (train and
// evaluate the controller for K seeds, analyse), run into the run folder, so
// candidates share artifacts and a rerun reuses them. The trace of
// evaluations is rewritten after each one; a search that is run again
// replays its optimizer from the start on the recorded values, so a killed
// search resumes to the trace an uninterrupted one gives.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "engine/backend.h"
#include "engine/graph.h"
#include "engine/manifest.h"

namespace runner {

// The metrics an objective or a constraint can name (tune.objective.*).
const std::vector<std::string>& tune_metrics();

struct TuneParameter {
  std::string name;  // lambda_rl, lambda_ratio, collision, ...
  double lower = 0, upper = 0;
  bool log_scale = false;
};

struct TuneConstraint {
  std::string name, metric;
  double at_most = 0;
};

// The defaults of the tune.* keys are these members' (tune.cpp's key table).
struct TuneSpec {
  std::vector<TuneParameter> parameters;  // in name order
  std::string algorithm = "LN_BOBYQA", local_algorithm;
  double global_share = 0.5;
  int max_evaluations = 20;
  double max_wall_s = 0;  // 0: none
  double xtol = 1e-3;
  double objective_noise = 0;  // measured by the user; 0: not measured
  uint32_t seed = 1;
  std::string controller = "VAE-HA";
  std::vector<std::string> validation;
  bool synthetic = false;
  std::map<std::string, double> weights;  // metric -> weight, the non-zero ones
  std::vector<TuneConstraint> constraints;
  // The manifest's lambda_rl / lambda_bc and lambda_rl + lambda_bc: the
  // combination that is not tuned keeps its value.
  double manifest_ratio = 0, manifest_scale = 0;
};

// Reads and checks the [tune] section: every problem (unknown parameter,
// reversed bounds, an algorithm NLopt lacks or one that does not take the
// constraints, ...) is reported with its file and line. Throws ManifestError.
TuneSpec read_tune_spec(const Manifest& manifest);

// The manifest keys a point of the search sets ("train.lambda_rl" -> 7.5),
// from the parameter values in spec order.
std::map<std::string, double> candidate_keys(const TuneSpec& spec, const std::vector<double>& values);

// The jobs one candidate needs: the tuned controller's training and
// evaluation per seed (its scenario evaluation on the validation scenarios)
// and one analysis per seed, or the tune_synthetic jobs. `objective_jobs`
// receives the job per seed whose rates.json and frechet.json hold the parts.
Graph candidate_graph(const Manifest& candidate, const TuneSpec& spec, std::vector<std::string>& objective_jobs);

struct TuneEvaluation {
  int index = 0;
  std::string phase;                    // "global" or "local"
  std::vector<double> unit;             // the optimizer's point in [0, 1]^n
  std::vector<double> values;           // the parameters, in spec order
  double objective = 0;                 // maximized
  std::map<std::string, double> parts;  // each metric with data: its mean over the seeds
  // The objective of each training seed's metrics alone, in seed order (the
  // spread the objective's noise comes from); empty in a trace written
  // before it was recorded.
  std::vector<double> seed_objectives;
  // Wall time of the jobs this evaluation added to the search (as their
  // artifacts recorded it, so a resumed search shows the same figure).
  double jobs_wall_s = 0;
  std::vector<std::string> job_keys;
  bool feasible = true;  // every constraint holds
};

struct TuneOptions {
  std::filesystem::path run_dir;
  std::vector<std::string> overrides;  // --set, applied to the manifest and every candidate
  // Backend, jobs at once and output of the job runs (each evaluation prints
  // one line); manifest_dir is set per candidate.
  RunOptions run = [] {
    RunOptions o;
    o.output = OutputMode::kQuiet;
    return o;
  }();
  // Called once the manifest, the tune section and the start point's plan have
  // passed every check, before anything is written to run_dir: where the CLI
  // takes the run folder's lock, so that a refused search leaves no folder.
  std::function<void()> on_checked;
};

struct TuneResult {
  std::vector<TuneEvaluation> trace;
  int best = -1;  // index into trace; -1 if no evaluation is feasible
  int reused = 0;  // evaluations taken from an earlier run's trace
  std::string stop_reason;
  // The other feasible evaluations whose objective lies within
  // tune.objective_noise of the best's: the search cannot tell them apart.
  std::vector<int> within_noise;
  double objective_noise = 0;
};

// "within the objective's measured noise (...) of the best: evaluations 1, 5, ...",
// or that the noise is not measured (noise 0), for the output and the page.
std::string within_noise_text(const std::vector<int>& tied, double noise);

// Runs the search of the manifest's [tune] section. Writes RUN/tune/:
// trace.json (what a rerun resumes from), trace.csv, evaluations.mcap,
// best.toml (a manifest: the original one with the best values) and
// index.html (objective per evaluation and per parameter).
TuneResult run_tune(const std::filesystem::path& manifest_file, const TuneOptions& options);

}  // namespace runner
