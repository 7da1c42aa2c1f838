// runner tune: the [tune] section, each candidate's job graph, the objective
// from its artifacts, NLopt's search over them and the search's outputs.
// The optimizer works on the unit cube (each parameter, or its logarithm,
// scaled to [0, 1]), so one step size and one tolerance fit every parameter.
#include "pipeline/tune.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <optional>
#include <set>

#include <nlopt.hpp>

#include "common/rng.h"
#include "logs/mcap.h"
#include "job_names.h"
#include "plan.h"
#include "engine/stage.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A tunable quantity and the manifest keys it sets. The two lambda
// combinations set both lambdas: ratio = lambda_rl / lambda_bc,
// scale = lambda_rl + lambda_bc (the paper's 30/4 and 10/4: ratio 3, scale 10).
struct KnownParameter {
  std::string name;
  std::string key;  // empty for the lambda combinations
};

std::string lambda_rl_key() {
  return settings::key_of("train", train_fields(), &TrainSettings::td3, &learn::Td3Config::lambda_rl);
}
std::string lambda_bc_key() {
  return settings::key_of("train", train_fields(), &TrainSettings::td3, &learn::Td3Config::lambda_bc);
}

const std::vector<KnownParameter>& known_parameters() {
  static const std::vector<KnownParameter> known = [] {
    using R = RewardSettings;
    using P = world2d::RewardParams;
    auto reward = [](world2d::RewardParams R::*set, double P::*term) {
      const std::string key = settings::key_of("reward", reward_fields(), set, term);
      return KnownParameter{key.substr(key.find('.') + 1), key};
    };
    return std::vector<KnownParameter>{
        {"lambda_rl", lambda_rl_key()},
        {"lambda_bc", lambda_bc_key()},
        {"lambda_ratio", ""},
        {"lambda_scale", ""},
        reward(&R::training, &P::collision),
        reward(&R::training, &P::goal),
        reward(&R::demonstration, &P::goal),
        reward(&R::demonstration, &P::demonstration_state_bonus),
        reward(&R::training, &P::timeout),
    };
  }();
  return known;
}

const KnownParameter* find_known(const std::string& name) {
  for (const KnownParameter& k : known_parameters()) {
    if (name == k.name) return &k;
  }
  return nullptr;
}

// The objective's weights (tune.objective.*), one per metric.
struct ObjectiveWeights {
  double success = 1.0, collision = 0.0, timeout = 0.0, scenario_success = 0.0, f_t_star_m = -0.25,
         frechet_m = 0.0;
};

const settings::Fields<ObjectiveWeights>& objective_fields() {
  using settings::field;
  using W = ObjectiveWeights;
  static const settings::Fields<W> f = {
      field("success", &W::success, "objective weight of the success rate (random human modes)"),
      field("collision", &W::collision, "objective weight of the collision rate (random human modes)"),
      field("timeout", &W::timeout, "objective weight of the timeout rate (random human modes)"),
      field("scenario_success", &W::scenario_success,
            "objective weight of the success rate on the validation scenarios"),
      field("f_t_star_m", &W::f_t_star_m,
            "objective weight of the mean deviation-aware Fréchet distance f(t*) on the validation scenarios, per "
            "metre"),
      field("frechet_m", &W::frechet_m,
            "objective weight of the mean Fréchet distance on the validation scenarios, per metre"),
  };
  return f;
}

const settings::Fields<TuneSpec>& tune_fields() {
  using settings::field;
  using T = TuneSpec;
  static const settings::Fields<T> f = {
      field("algorithm", &T::algorithm,
            "NLopt algorithm of the search: LN_BOBYQA or LN_SBPLX (local), GN_DIRECT_L or GN_CRS2_LM (global); "
            "with tune.constraints: LN_COBYLA or GN_ISRES"),
      field("local_algorithm", &T::local_algorithm,
            "global then local: this local algorithm continues from the best point of tune.algorithm (empty: none)"),
      field("global_share", &T::global_share,
            "share of tune.max_evaluations for the global algorithm when tune.local_algorithm is set", 0.0, 1.0),
      field("max_evaluations", &T::max_evaluations, "objective evaluations at most", 1, 100000),
      field("max_wall_s", &T::max_wall_s,
            "wall-time budget of one `runner tune` in seconds (0: none); a wall-time stop makes the trace length "
            "machine-dependent", 0.0, 1e9),
      field("xtol", &T::xtol, "stop once a step moves every parameter by less than this share of its (log) range",
            0.0, 1.0),
      field("objective_noise", &T::objective_noise,
            "the objective's noise as measured: how far it moves between two disjoint sets of train.seeds seeds "
            "at one point; the output and the page name the evaluations within it of the best, which the search "
            "cannot tell apart (0: not measured)", 0.0, 1e9),
      field("seed", &T::seed, "seed of the optimizer's own random numbers (CRS2, ISRES)", 0, 4294967295.0),
      field("controller", &T::controller, "the controller whose training and evaluation is the objective"),
      field("validation", &T::validation,
            "scenarios of demos.index that each candidate's scenario evaluation uses instead of demos.use "
            "(must not overlap demos.use)"),
      field("synthetic", &T::synthetic,
            "test objective: one tune_synthetic job per seed, a known function with its optimum at the schema "
            "defaults (paper Table I), instead of training and evaluation"),
  };
  return f;
}

const settings::Fields<TuneParameter>& parameter_fields() {
  using settings::field;
  using P = TuneParameter;
  static const settings::Fields<P> f = {
      field("lower", &P::lower,
            "lower bound of a tuned parameter: lambda_rl, lambda_bc, lambda_ratio (lambda_rl/lambda_bc), "
            "lambda_scale (lambda_rl+lambda_bc), collision, goal, goal_demonstration, demonstration_state_bonus, "
            "timeout")
          .no_default(),
      field("upper", &P::upper, "upper bound of a tuned parameter").no_default(),
      field("log", &P::log_scale, "search the parameter's logarithm (positive bounds only)"),
  };
  return f;
}

const settings::Fields<TuneConstraint>& constraint_fields() {
  using settings::field;
  using C = TuneConstraint;
  static const settings::Fields<C> f = {
      field("metric", &C::metric, "a metric of the evaluation that must stay at most at_most")
          .no_default()
          .one_of(tune_metrics()),
      field("at_most", &C::at_most, "the constraint's bound: metric <= at_most").no_default(),
  };
  return f;
}

bool is_scenario_metric(const std::string& metric) {
  return metric == "scenario_success" || metric == "f_t_star_m" || metric == "frechet_m";
}

std::string where(const Manifest& m, const std::string& key) {
  auto it = m.values().find(key);
  if (it == m.values().end() || it->second.line == 0) {
    return (it == m.values().end() ? m.file().string() : it->second.file) + ": " + key;
  }
  return it->second.file + ":" + std::to_string(it->second.line) + ": " + key;
}

const KeySpec& schema_key(const std::string& path) {
  for (const KeySpec& k : manifest_schema()) {
    if (k.path == path) return k;
  }
  throw std::logic_error("no schema key " + path);
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// NLopt's initial step on the unit cube: a quarter of every range to start
// with; a local search after a global one refines what the global one found.
constexpr double kInitialStep = 0.25, kInitialStepAfterGlobal = 0.1;

std::string short_num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

// The problem with using this algorithm name for the search, or "".
std::string algorithm_problem(const std::string& name, size_t dims, bool constrained, bool must_be_local) {
  const nlopt_algorithm a = nlopt_algorithm_from_string(name.c_str());
  if (int(a) < 0 || a >= NLOPT_NUM_ALGORITHMS) return "'" + name + "' is not an NLopt algorithm";
  if (name.size() < 3 || name[1] != 'N') {
    return name + " needs gradients or a sub-optimizer; the objective is a training run without gradients (use "
                  "LN_BOBYQA, LN_SBPLX, GN_DIRECT_L, GN_CRS2_LM, LN_COBYLA or GN_ISRES)";
  }
  if (must_be_local && name[0] != 'L') return name + " is not a local algorithm (LN_*)";
  if (constrained) {
    // NLopt itself says which algorithms take inequality constraints.
    nlopt::opt probe(nlopt::algorithm(a), unsigned(std::max<size_t>(dims, 1)));
    try {
      probe.add_inequality_constraint([](unsigned, const double*, double*, void*) { return 0.0; }, nullptr, 0.0);
    } catch (const std::invalid_argument&) {
      return name + " does not take inequality constraints (tune.constraints); LN_COBYLA and GN_ISRES do";
    }
  }
  return "";
}

}  // namespace

// The metrics are the objective's weights.
const std::vector<std::string>& tune_metrics() {
  static const std::vector<std::string> metrics = [] {
    std::vector<std::string> names;
    for (const auto& f : objective_fields()) names.push_back(f.name);
    return names;
  }();
  return metrics;
}

void tune_keys(Schema& schema) {
  // runner tune (runner/README.md, "runner tune"); `runner run` ignores these.
  settings::append_keys(schema, "tune", tune_fields());
  settings::append_keys(schema, "tune.objective", objective_fields());
  settings::append_keys(schema, "tune.parameters.*", parameter_fields());
  settings::append_keys(schema, "tune.constraints.*", constraint_fields());
}

namespace {

template <class M>
std::string tune_key(M TuneSpec::*member) {
  return settings::key_of("tune", tune_fields(), member);
}

// The tune.parameters.* tables, each checked against its key's range.
void read_parameters(const Manifest& m, TuneSpec& spec, std::vector<std::string>& problems) {
  std::set<std::string> names;
  for (const std::string& name : m.tables("tune.parameters")) {
    const std::string prefix = "tune.parameters." + name;
    TuneParameter p;
    p.name = name;
    settings::read(m, prefix, parameter_fields(), p);
    const auto at = [&](auto member) { return where(m, settings::key_of(prefix, parameter_fields(), member)); };
    const KnownParameter* known = find_known(name);
    if (!known) {
      std::string list;
      for (const KnownParameter& k : known_parameters()) list += (list.empty() ? "" : ", ") + k.name;
      problems.push_back(at(&TuneParameter::lower) + ": unknown parameter '" + name + "' (known: " + list + ")");
      continue;
    }
    if (!(p.lower < p.upper)) {
      problems.push_back(at(&TuneParameter::upper) + ": bounds reversed or empty: lower " + short_num(p.lower) +
                         " is not below upper " + short_num(p.upper));
    }
    if (p.log_scale && p.lower <= 0) {
      problems.push_back(at(&TuneParameter::log_scale) +
                         ": a log-scale parameter needs a positive lower bound, not " + short_num(p.lower));
    }
    double key_min = 0, key_max = 1000;  // what the lambda combinations may reach
    if (!known->key.empty()) {
      const KeySpec& k = schema_key(known->key);
      key_min = k.min.value_or(-INFINITY), key_max = k.max.value_or(INFINITY);
    }
    if (p.lower < key_min || p.upper > key_max) {
      problems.push_back(at(&TuneParameter::lower) + ": bounds [" + short_num(p.lower) + ", " + short_num(p.upper) +
                         "] leave the range of " + (known->key.empty() ? name : known->key) + ", [" +
                         short_num(key_min) + ", " + short_num(key_max) + "]");
    }
    names.insert(name);
    spec.parameters.push_back(p);
  }
  if (m.tables("tune.parameters").empty()) {
    problems.push_back(m.file().string() + ": tune.parameters: no parameter to tune (add e.g. "
                       "[tune.parameters.lambda_bc] with lower and upper)");
  }
  if ((names.count("lambda_ratio") || names.count("lambda_scale")) &&
      (names.count("lambda_rl") || names.count("lambda_bc"))) {
    problems.push_back(m.file().string() + ": tune.parameters: tune either lambda_rl / lambda_bc or "
                       "lambda_ratio / lambda_scale, not both");
  }
}

// The objective's non-zero weights and the constraints.
void read_objective(const Manifest& m, TuneSpec& spec, std::vector<std::string>& problems) {
  ObjectiveWeights weights;
  settings::read(m, "tune.objective", objective_fields(), weights);
  for (const auto& f : objective_fields()) {
    const double w = f.get(weights).get<double>();
    if (w != 0) spec.weights[f.name] = w;
  }
  if (spec.weights.empty()) problems.push_back(m.file().string() + ": tune.objective: every weight is zero");
  for (const std::string& name : m.tables("tune.constraints")) {
    TuneConstraint c;
    c.name = name;
    settings::read(m, "tune.constraints." + name, constraint_fields(), c);
    spec.constraints.push_back(c);
  }
}

void check_algorithms(const Manifest& m, const TuneSpec& spec, std::vector<std::string>& problems) {
  const bool constrained = !spec.constraints.empty();
  if (std::string p = algorithm_problem(spec.algorithm, spec.parameters.size(), constrained, false); !p.empty()) {
    problems.push_back(where(m, tune_key(&TuneSpec::algorithm)) + ": " + p);
  }
  if (spec.local_algorithm.empty()) return;
  const std::string local = where(m, tune_key(&TuneSpec::local_algorithm));
  if (spec.algorithm.rfind("GN_", 0) != 0) {
    problems.push_back(local + ": global then local needs a global tune.algorithm (GN_*), not " + spec.algorithm);
  }
  if (std::string p = algorithm_problem(spec.local_algorithm, spec.parameters.size(), constrained, true);
      !p.empty()) {
    problems.push_back(local + ": " + p);
  }
}

// What the objective and the constraints read must be evaluated, by a
// controller the manifest has, on validation scenarios apart from the report's.
void check_evaluations(const Manifest& m, const PipelineSettings& run, const TuneSpec& spec,
                       std::vector<std::string>& problems) {
  std::set<std::string> used;
  for (const auto& [metric, w] : spec.weights) used.insert(metric);
  for (const TuneConstraint& c : spec.constraints) used.insert(c.metric);
  if (!run.controllers.count(spec.controller)) {
    problems.push_back(where(m, tune_key(&TuneSpec::controller)) + ": no controller named '" + spec.controller + "'");
  }
  const std::vector<std::string>& demo_use = run.demos.use;
  for (const std::string& v : spec.validation) {
    if (demo_use.empty() || std::find(demo_use.begin(), demo_use.end(), v) != demo_use.end()) {
      problems.push_back(where(m, tune_key(&TuneSpec::validation)) + ": scenario '" + v + "' is also in demos.use (" +
                         (demo_use.empty() ? "empty: every scenario" : "the report's scenarios") +
                         "); validation scenarios must be separate");
    }
  }
  for (const std::string& metric : used) {
    const std::string what = spec.weights.count(metric) ? "tune.objective." + metric : "tune.constraints";
    if (is_scenario_metric(metric)) {
      if (spec.validation.empty()) {
        problems.push_back(where(m, what) + ": " + metric + " needs validation scenarios (tune.validation)");
      } else if (run.eval.episodes_per_demo == 0) {
        problems.push_back(where(m, what) + ": " + metric + " needs scenario episodes (eval.episodes_per_demo > 0)");
      }
    } else if (run.eval.episodes == 0) {
      problems.push_back(where(m, what) + ": " + metric + " needs random-mode episodes (eval.episodes > 0)");
    }
  }
}

}  // namespace

TuneSpec read_tune_spec(const Manifest& m) {
  std::vector<std::string> problems;
  TuneSpec spec;
  settings::read(m, "tune", tune_fields(), spec);
  read_parameters(m, spec, problems);
  read_objective(m, spec, problems);
  check_algorithms(m, spec, problems);
  const PipelineSettings run = PipelineSettings::read(m);
  const double rl = run.train.td3.lambda_rl, bc = run.train.td3.lambda_bc;
  spec.manifest_ratio = bc > 0 ? rl / bc : 1000.0;
  spec.manifest_scale = rl + bc;
  if (!spec.synthetic) check_evaluations(m, run, spec, problems);
  if (!problems.empty()) throw ManifestError(problems);
  return spec;
}

std::map<std::string, double> candidate_keys(const TuneSpec& spec, const std::vector<double>& values) {
  std::map<std::string, double> keys;
  std::optional<double> ratio, scale;
  for (size_t i = 0; i < spec.parameters.size(); ++i) {
    const std::string& name = spec.parameters[i].name;
    if (name == "lambda_ratio") {
      ratio = values[i];
    } else if (name == "lambda_scale") {
      scale = values[i];
    } else {
      keys[find_known(name)->key] = values[i];
    }
  }
  if (ratio || scale) {
    const double r = ratio.value_or(spec.manifest_ratio), s = scale.value_or(spec.manifest_scale);
    keys[lambda_rl_key()] = s * r / (1 + r);
    keys[lambda_bc_key()] = s / (1 + r);
  }
  return keys;
}

namespace {

// The parameter values of a manifest (the search's start), in spec order.
std::vector<double> manifest_values(const TuneSpec& spec, const Manifest& m) {
  std::vector<double> v;
  for (const TuneParameter& p : spec.parameters) {
    if (p.name == "lambda_ratio") {
      v.push_back(spec.manifest_ratio);
    } else if (p.name == "lambda_scale") {
      v.push_back(spec.manifest_scale);
    } else {
      v.push_back(m.get<double>(find_known(p.name)->key));
    }
  }
  return v;
}

double to_unit(const TuneParameter& p, double v) {
  v = std::clamp(v, p.lower, p.upper);
  if (p.log_scale) return (std::log(v) - std::log(p.lower)) / (std::log(p.upper) - std::log(p.lower));
  return (v - p.lower) / (p.upper - p.lower);
}

// Clamped: exp(log(upper)) may round past the bound, and past the key's range.
double from_unit(const TuneParameter& p, double u) {
  const double v = p.log_scale ? std::exp(std::log(p.lower) + u * (std::log(p.upper) - std::log(p.lower)))
                               : p.lower + u * (p.upper - p.lower);
  return std::clamp(v, p.lower, p.upper);
}

}  // namespace

Graph candidate_graph(const Manifest& m, const TuneSpec& spec, std::vector<std::string>& objective_jobs) {
  objective_jobs.clear();
  if (spec.synthetic) {
    const PipelineSettings run = PipelineSettings::read(m);
    Graph g(stage_versions(stage_table()));
    json x = json::object(), optimum = json::object();
    // Only the names of the keys the search sets matter here.
    for (const auto& [key, unused] : candidate_keys(spec, std::vector<double>(spec.parameters.size(), 1.0))) {
      x[key] = m.get<double>(key);
      optimum[key] = schema_key(key).default_value;
    }
    for (int i = 0; i < run.train.seeds; ++i) {
      Job job;
      job.stage = "tune_synthetic";
      job.name = "tune_synthetic/seed" + std::to_string(i);
      job.params = {{"seed", common::stream_key(uint64_t(run.run.seed), "train-seed", uint64_t(i))},
                    {"controller", spec.controller},
                    {"x", x},
                    {"optimum", optimum}};
      objective_jobs.push_back(g.add(std::move(job)).name);
    }
    return g;
  }

  ControllerFocus focus{spec.controller, json::array()};
  if (!spec.validation.empty()) {
    const std::string key = tune_key(&TuneSpec::validation);
    const PipelineSettings run = PipelineSettings::read(m);
    focus.scenario_demos = demonstration_refs(m, run.scenes, spec.validation, key);
    const std::vector<std::string>& scenes = run.scenes.use;
    for (const json& d : focus.scenario_demos) {
      const std::string scene = d.at("scene").at("name").get<std::string>();
      if (std::find(scenes.begin(), scenes.end(), scene) == scenes.end()) {
        throw ManifestError({where(m, key) + ": scenario '" + d.at("scenario").get<std::string>() + "' is in scene '" +
                             scene + "', which scenes.use does not list"});
      }
    }
  }
  return plan_controller(m, focus, objective_jobs);
}

// The tune_synthetic stage: a test objective for the search machinery. With
// r2 the sum of squared relative distances of x from the optimum, it writes
// rates.json and frechet.json in the analysis stage's format with success
// exp(-r2) and f(t*) = 0.3 + 0.5 r2 m, each scaled by a seed-dependent factor
// that moves no optimum, so K seeds have something to average.
void run_tune_synthetic_stage(StageContext& ctx) {
  const json& p = ctx.job.params;
  double r2 = 0;
  for (const auto& [key, x] : p.at("x").items()) {
    const double opt = p.at("optimum").at(key).get<double>();
    const double d = (x.get<double>() - opt) / std::abs(opt);
    r2 += d * d;
  }
  common::Rng rng(p.at("seed").get<uint64_t>(), "tune_synthetic");
  const double success = std::exp(-r2) * (1 - 0.05 * rng.uniform());
  const double f_t_star_m = (0.3 + 0.5 * r2) * (1 + 0.05 * rng.uniform());
  const std::string config = p.at("controller").get<std::string>();
  auto row = [&](json scenario) {
    return json{{"config", config},       {"human_mode", scenario.is_null() ? 1 : 5},
                {"scene", "synthetic"},   {"scenario", scenario},
                {"episodes", 100},        {"success", success},
                {"collision", 1 - success}, {"timeout", 0.0}};
  };
  const json rates = json::array({row(nullptr), row("synthetic")});
  const json frechet = json::array({{{"scenario", "synthetic"},
                                     {"config", config},
                                     {"episode", 0},
                                     {"f_t_star_m", f_t_star_m},
                                     {"frechet_m", f_t_star_m + 0.1}}});
  write_file_atomic(ctx.out_dir / "rates.json", rates.dump(1) + "\n");
  write_file_atomic(ctx.out_dir / "frechet.json", frechet.dump(1) + "\n");
}

namespace {

// The metrics of one seed from its analysis (or tune_synthetic) artifact:
// rates pooled over the rows of the controller, episode-weighted.
std::map<std::string, double> seed_parts(const fs::path& dir, const std::string& controller) {
  double n_random = 0, n_scenario = 0;
  std::map<std::string, double> sums;
  for (const json& r : json::parse(read_file(dir / "rates.json"))) {
    if (r.at("config").get<std::string>() != controller) continue;
    const double n = r.at("episodes").get<double>();
    if (r.at("scenario").is_null()) {
      n_random += n;
      for (const char* k : {"success", "collision", "timeout"}) sums[k] += n * r.at(k).get<double>();
    } else {
      n_scenario += n;
      sums["scenario_success"] += n * r.at("success").get<double>();
    }
  }
  double n_frechet = 0;
  for (const json& f : json::parse(read_file(dir / "frechet.json"))) {
    if (f.at("config").get<std::string>() != controller) continue;
    n_frechet += 1;
    sums["f_t_star_m"] += f.at("f_t_star_m").get<double>();
    sums["frechet_m"] += f.at("frechet_m").get<double>();
  }
  std::map<std::string, double> parts;
  for (const auto& [k, s] : sums) {
    const double n = k == "scenario_success" ? n_scenario : is_scenario_metric(k) ? n_frechet : n_random;
    if (n > 0) parts[k] = s / n;
  }
  return parts;
}


std::string spec_line(const TuneSpec& spec, const std::vector<double>& values) {
  std::string s;
  for (size_t i = 0; i < spec.parameters.size(); ++i) {
    s += (i ? " " : "") + spec.parameters[i].name + "=" + short_num(values[i]);
  }
  return s;
}

json evaluation_json(const TuneSpec& spec, const TuneEvaluation& e, bool with_internals) {
  json params = json::object();
  for (size_t i = 0; i < spec.parameters.size(); ++i) params[spec.parameters[i].name] = e.values[i];
  json out = {{"evaluation", e.index}, {"phase", e.phase},         {"parameters", params},
              {"objective", e.objective}, {"parts", e.parts},      {"feasible", e.feasible},
              {"jobs_wall_s", e.jobs_wall_s}, {"seed_objectives", e.seed_objectives}};
  if (with_internals) {
    out["unit"] = e.unit;
    out["job_keys"] = e.job_keys;
  }
  return out;
}

// One search: runs NLopt's phases, evaluates candidates (or takes them from
// the earlier trace while that trace agrees: same index, point, phase and job
// keys) and keeps the trace and its outputs current after every evaluation.
class Search {
 public:
  Search(const fs::path& manifest_file, const Manifest& base, TuneSpec spec, TuneOptions options)
      : file_(manifest_file), base_(base), spec_(std::move(spec)), options_(std::move(options)),
        store_(options_.run_dir), out_dir_(options_.run_dir / "tune"), start_(std::chrono::steady_clock::now()) {}

  // The candidate's manifest and graph, planned without running anything.
  struct Candidate {
    std::vector<double> values;
    Manifest manifest;
    Graph graph;
    std::vector<std::string> objective_jobs;
  };
  Candidate prepare(const std::vector<double>& unit) const {
    // At the start point, the manifest's own values: through the log scale
    // and back, 7.5 returns as 7.4999999999999991, a different job key.
    const std::vector<double> start = start_unit(), start_values = manifest_values(spec_, base_);
    std::vector<double> values;
    for (size_t i = 0; i < unit.size(); ++i) {
      values.push_back(unit[i] == start[i] ? start_values[i] : from_unit(spec_.parameters[i], unit[i]));
    }
    std::vector<std::string> overrides = options_.overrides;
    for (const auto& [key, v] : candidate_keys(spec_, values)) overrides.push_back(key + "=" + num(v));
    Manifest m = load_manifest(file_, overrides);
    std::vector<std::string> objective_jobs;
    Graph g = candidate_graph(m, spec_, objective_jobs);
    return {values, std::move(m), std::move(g), std::move(objective_jobs)};
  }

  std::vector<double> start_unit() const {
    const std::vector<double> v = manifest_values(spec_, base_);
    std::vector<double> u;
    for (size_t i = 0; i < v.size(); ++i) u.push_back(to_unit(spec_.parameters[i], v[i]));
    return u;
  }

  // BOBYQA moves a start that lies closer to a bound than its initial step
  // to that distance (observed: experiments/tune.toml's first bounds), so
  // its first evaluation is not the manifest's point: said before the search.
  void warn_of_a_moved_start() const {
    if (spec_.algorithm != "LN_BOBYQA" || !spec_.local_algorithm.empty()) return;
    const std::vector<double> x = start_unit();
    for (size_t i = 0; i < x.size(); ++i) {
      const double margin = std::min(x[i], 1.0 - x[i]);
      if (margin >= kInitialStep) continue;
      std::fprintf(stderr,
                   "tune: warning: the start's %s lies %s of its range from a bound, closer than BOBYQA's initial "
                   "step (%s), so BOBYQA moves it and the first evaluation is not the manifest's point; widen "
                   "tune.parameters.%s (runner/README.md, runner tune)\n",
                   spec_.parameters[i].name.c_str(), short_num(margin).c_str(), short_num(kInitialStep).c_str(),
                   spec_.parameters[i].name.c_str());
    }
  }

  TuneResult run() {
    load_earlier_trace();
    fs::create_directories(out_dir_);
    std::vector<double> x = start_unit();
    const bool two_phases = !spec_.local_algorithm.empty();
    const int global_evals =
        two_phases ? std::max(1, int(std::lround(spec_.global_share * spec_.max_evaluations))) : spec_.max_evaluations;
    std::string stop = optimize(spec_.algorithm, two_phases || spec_.algorithm[0] == 'G' ? "global" : "local",
                                global_evals, x);
    if (two_phases && !stopped_ && spec_.max_evaluations > global_evals) {
      if (best() >= 0) x = trace_[size_t(best())].unit;
      stop = optimize(spec_.local_algorithm, "local", spec_.max_evaluations - global_evals, x);
    }
    write_outputs(stop);
    return {trace_, best(), reused_, stop, within_noise(), spec_.objective_noise};
  }

  const TuneEvaluation& evaluate(const std::vector<double>& unit) {
    // NLopt asks for the objective and each constraint at the same point.
    if (!trace_.empty() && trace_.back().unit == unit) return trace_.back();
    const size_t index = trace_.size();
    // NLopt's own count lets CRS2 go one over; the trace keeps the budget exactly.
    if (int(index) >= evaluation_limit_) throw nlopt::forced_stop();
    Candidate c = prepare(unit);
    std::vector<std::string> keys;
    for (const Job& j : c.graph.jobs()) keys.push_back(j.key);

    TuneEvaluation e;
    e.index = int(index);
    e.phase = phase_;
    e.unit = unit;
    e.values = c.values;
    e.job_keys = keys;
    if (index < earlier_.size() && earlier_[index].unit == unit && earlier_[index].phase == phase_ &&
        earlier_[index].job_keys == keys) {
      e.parts = earlier_[index].parts;
      e.jobs_wall_s = earlier_[index].jobs_wall_s;
      e.seed_objectives = earlier_[index].seed_objectives;
      // A trace written before seed objectives were recorded: from the seeds' artifacts, while they are there.
      if (e.seed_objectives.empty() && objective_artifacts_exist(c)) {
        for (const auto& seed : seeds_parts(c)) e.seed_objectives.push_back(objective_of(seed));
      }
      ++reused_;
    } else {
      if (index < earlier_.size()) earlier_.resize(index);  // the search changed here; later entries cannot match
      const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
      if (spec_.max_wall_s > 0 && elapsed_s > spec_.max_wall_s) {
        stopped_ = true;
        throw nlopt::forced_stop();
      }
      RunOptions run = options_.run;
      run.manifest_dir = c.manifest.dir();
      // Candidates share job names: each its own group, so the index keeps them all.
      run.index_group = "evaluation" + std::to_string(index);
      const RunSummary summary = run_graph(c.graph, store_, run);
      if (!summary.ok()) {
        std::string why;
        for (const JobOutcome& o : summary.outcomes) {
          if (o.status == JobOutcome::Status::kFailed) why += "\n  " + o.name + ": " + o.message;
        }
        throw std::runtime_error("tune: evaluation " + std::to_string(index) + " (" + spec_line(spec_, c.values) +
                                 "): jobs failed:" + why);
      }
      std::map<std::string, double> sums;
      std::map<std::string, int> counts;
      for (const std::map<std::string, double>& seed : seeds_parts(c)) {
        for (const auto& [k, v] : seed) {
          sums[k] += v;
          counts[k] += 1;
        }
        e.seed_objectives.push_back(objective_of(seed));
      }
      for (const auto& [k, s] : sums) e.parts[k] = s / counts[k];
      for (const Job& j : c.graph.jobs()) {
        if (seen_keys_.count(j.key)) continue;
        e.jobs_wall_s += json::parse(read_file(store_.dir(j) / "meta.json")).value("wall_s", 0.0);
      }
    }
    for (const std::string& k : keys) seen_keys_.insert(k);
    e.objective = objective_of(e.parts);
    e.feasible = feasible(e.parts);
    trace_.push_back(std::move(e));
    write_outputs("");
    const TuneEvaluation& t = trace_.back();
    std::string parts;
    for (const auto& [k, v] : t.parts) parts += (parts.empty() ? "" : ", ") + k + " " + short_num(v);
    std::fprintf(stderr, "tune: %3d %-6s %s -> %s (%s)%s\n", t.index, t.phase.c_str(), spec_line(spec_, t.values).c_str(),
                 short_num(t.objective).c_str(), parts.c_str(), t.feasible ? "" : " infeasible");
    return trace_.back();
  }

 private:
  void load_earlier_trace() {
    const fs::path file = out_dir_ / "trace.json";
    if (!fs::exists(file)) return;
    try {
      const json t = json::parse(read_file(file));
      for (const json& e : t.at("evaluations")) {
        TuneEvaluation ev;
        ev.index = e.at("evaluation").get<int>();
        ev.phase = e.at("phase").get<std::string>();
        ev.unit = e.at("unit").get<std::vector<double>>();
        for (const TuneParameter& p : spec_.parameters) ev.values.push_back(e.at("parameters").at(p.name).get<double>());
        ev.parts = e.at("parts").get<std::map<std::string, double>>();
        ev.jobs_wall_s = e.at("jobs_wall_s").get<double>();
        ev.seed_objectives = e.value("seed_objectives", std::vector<double>{});
        ev.job_keys = e.at("job_keys").get<std::vector<std::string>>();
        earlier_.push_back(std::move(ev));
      }
    } catch (const std::exception& e) {
      // The artifacts still hold every finished evaluation; only their order is lost.
      std::fprintf(stderr, "tune: ignoring %s (%s); finished jobs are still reused\n", file.c_str(), e.what());
      earlier_.clear();
    }
  }

  int best() const {
    int b = -1;
    for (const TuneEvaluation& e : trace_) {
      if (e.feasible && (b < 0 || e.objective > trace_[size_t(b)].objective)) b = e.index;
    }
    return b;
  }

  std::vector<int> within_noise() const {
    std::vector<int> tied;
    const int b = best();
    if (b < 0 || spec_.objective_noise <= 0) return tied;
    for (const TuneEvaluation& e : trace_) {
      if (e.feasible && e.index != b && trace_[size_t(b)].objective - e.objective <= spec_.objective_noise) {
        tied.push_back(e.index);
      }
    }
    return tied;
  }

  // Each training seed's metrics, in seed order.
  std::vector<std::map<std::string, double>> seeds_parts(const Candidate& c) const {
    std::vector<std::map<std::string, double>> out;
    for (const std::string& name : c.objective_jobs)
      out.push_back(seed_parts(store_.dir(c.graph.at(name)), spec_.controller));
    return out;
  }

  bool objective_artifacts_exist(const Candidate& c) const {
    for (const std::string& name : c.objective_jobs) {
      const fs::path dir = store_.dir(c.graph.at(name));
      if (!fs::exists(dir / "rates.json") || !fs::exists(dir / "frechet.json")) return false;
    }
    return true;
  }

  double objective_of(const std::map<std::string, double>& parts) const {
    double f = 0;
    for (const auto& [metric, w] : spec_.weights) {
      auto it = parts.find(metric);
      if (it == parts.end()) throw std::runtime_error("tune: the evaluation has no data for " + metric);
      f += w * it->second;
    }
    if (!std::isfinite(f)) throw std::runtime_error("tune: the objective is not finite");
    return f;
  }

  bool feasible(const std::map<std::string, double>& parts) const {
    for (const TuneConstraint& c : spec_.constraints) {
      if (!(parts.at(c.metric) <= c.at_most)) return false;
    }
    return true;
  }

  std::string optimize(const std::string& algorithm, const std::string& phase, int max_evals, std::vector<double>& x);
  void write_outputs(const std::string& stop_reason) const;
  void write_trace_json(const std::string& stop_reason) const;
  std::vector<std::string> metric_columns() const;
  void write_trace_csv() const;
  void write_evaluations_mcap() const;
  void write_best_toml() const;
  void write_index_html(const std::string& stop_reason) const;
  static double objective_callback(unsigned n, const double* x, double*, void* data);
  struct ConstraintData {
    Search* search;
    const TuneConstraint* constraint;
  };
  static double constraint_callback(unsigned n, const double* x, double*, void* data);

  fs::path file_;
  const Manifest& base_;
  TuneSpec spec_;
  TuneOptions options_;
  ArtifactStore store_;
  fs::path out_dir_;
  std::chrono::steady_clock::time_point start_;
  std::vector<TuneEvaluation> earlier_, trace_;
  std::set<std::string> seen_keys_;
  std::string phase_;
  int reused_ = 0;
  int evaluation_limit_ = 0;  // of the trace, at the end of the current phase
  bool stopped_ = false;      // by the wall-time budget
  std::exception_ptr error_;  // what ended an evaluation, kept across NLopt
};

double Search::objective_callback(unsigned n, const double* x, double*, void* data) {
  auto* search = static_cast<Search*>(data);
  try {
    return search->evaluate(std::vector<double>(x, x + n)).objective;
  } catch (const nlopt::forced_stop&) {
    throw;
  } catch (...) {
    // NLopt would replace the message by its own; keep it for after optimize().
    search->error_ = std::current_exception();
    throw nlopt::forced_stop();
  }
}

double Search::constraint_callback(unsigned n, const double* x, double*, void* data) {
  auto* d = static_cast<ConstraintData*>(data);
  try {
    return d->search->evaluate(std::vector<double>(x, x + n)).parts.at(d->constraint->metric) - d->constraint->at_most;
  } catch (const nlopt::forced_stop&) {
    throw;
  } catch (...) {
    d->search->error_ = std::current_exception();
    throw nlopt::forced_stop();
  }
}

std::string Search::optimize(const std::string& algorithm, const std::string& phase, int max_evals,
                             std::vector<double>& x) {
  phase_ = phase;
  evaluation_limit_ = int(trace_.size()) + max_evals;
  const unsigned n = unsigned(x.size());
  nlopt::opt opt(algorithm.c_str(), n);
  opt.set_lower_bounds(std::vector<double>(n, 0.0));
  opt.set_upper_bounds(std::vector<double>(n, 1.0));
  opt.set_max_objective(objective_callback, this);
  std::vector<ConstraintData> constraints;
  constraints.reserve(spec_.constraints.size());
  for (const TuneConstraint& c : spec_.constraints) {
    constraints.push_back({this, &c});
    opt.add_inequality_constraint(constraint_callback, &constraints.back(), 0.0);
  }
  opt.set_maxeval(max_evals);
  opt.set_xtol_abs(spec_.xtol);
  opt.set_initial_step(spec_.local_algorithm.empty() ? kInitialStep : kInitialStepAfterGlobal);
  nlopt::srand(spec_.seed);
  double f = 0;
  nlopt::result r;
  try {
    r = opt.optimize(x, f);
  } catch (const nlopt::forced_stop&) {
    if (error_) std::rethrow_exception(error_);
    return phase + ": " + (stopped_ ? "wall-time budget reached (tune.max_wall_s)" : "evaluation budget reached");
  } catch (const nlopt::roundoff_limited&) {
    return phase + ": limited by round-off";
  }
  switch (r) {
    case nlopt::MAXEVAL_REACHED: return phase + ": evaluation budget reached";
    case nlopt::XTOL_REACHED: return phase + ": converged (tune.xtol)";
    default: return phase + ": " + nlopt_result_to_string(nlopt_result(r));
  }
}

// A scatter plot as inline SVG: points (hollow where infeasible), the best
// one marked, and optionally the best-so-far line.
std::string svg_plot(const std::string& x_label, const std::vector<double>& xs, const std::vector<double>& ys,
                     const std::vector<bool>& feasible, int best, bool log_x, bool running_best) {
  const double w = 460, h = 250, left = 60, right = 15, top = 15, bottom = 40;
  auto tx = [&](double v) { return log_x ? std::log10(v) : v; };
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (size_t i = 0; i < xs.size(); ++i) {
    x0 = std::min(x0, tx(xs[i])), x1 = std::max(x1, tx(xs[i]));
    y0 = std::min(y0, ys[i]), y1 = std::max(y1, ys[i]);
  }
  if (!(x1 > x0)) x0 -= 0.5, x1 += 0.5;
  if (!(y1 > y0)) y0 -= 0.5, y1 += 0.5;
  auto px = [&](double v) { return left + (tx(v) - x0) / (x1 - x0) * (w - left - right); };
  auto py = [&](double v) { return h - bottom - (v - y0) / (y1 - y0) * (h - top - bottom); };
  std::string s = "<svg width=\"" + short_num(w) + "\" height=\"" + short_num(h) + "\" font-size=\"11\">";
  s += "<rect x=\"" + short_num(left) + "\" y=\"" + short_num(top) + "\" width=\"" + short_num(w - left - right) +
       "\" height=\"" + short_num(h - top - bottom) + "\" fill=\"none\" stroke=\"#999\"/>";
  auto text = [&](double x, double y, const std::string& t, const char* anchor) {
    s += "<text x=\"" + short_num(x) + "\" y=\"" + short_num(y) + "\" text-anchor=\"" + anchor + "\">" + t + "</text>";
  };
  text(left, h - bottom + 14, short_num(log_x ? std::pow(10, x0) : x0), "start");
  text(w - right, h - bottom + 14, short_num(log_x ? std::pow(10, x1) : x1), "end");
  text((left + w - right) / 2, h - 8, x_label + (log_x ? " (log scale)" : ""), "middle");
  text(left - 4, h - bottom, short_num(y0), "end");
  text(left - 4, top + 10, short_num(y1), "end");
  s += "<text transform=\"translate(14," + short_num((top + h - bottom) / 2) +
       ") rotate(-90)\" text-anchor=\"middle\">objective</text>";
  if (running_best) {
    std::string pts;
    double so_far = -INFINITY;
    for (size_t i = 0; i < xs.size(); ++i) {
      if (feasible[i]) so_far = std::max(so_far, ys[i]);
      if (std::isfinite(so_far)) pts += short_num(px(xs[i])) + "," + short_num(py(so_far)) + " ";
    }
    s += "<polyline points=\"" + pts + "\" fill=\"none\" stroke=\"#2a7\"/>";
  }
  for (size_t i = 0; i < xs.size(); ++i) {
    const bool b = int(i) == best;
    s += "<circle cx=\"" + short_num(px(xs[i])) + "\" cy=\"" + short_num(py(ys[i])) + "\" r=\"" + (b ? "5" : "3") +
         "\" fill=\"" + (feasible[i] ? (b ? "#d22" : "#357") : "none") + "\" stroke=\"" + (b ? "#d22" : "#357") +
         "\"><title>evaluation " + std::to_string(i) + ": " + short_num(ys[i]) + "</title></circle>";
  }
  return s + "</svg>";
}

// trace.json: what a rerun resumes from.
void Search::write_trace_json(const std::string& stop_reason) const {
  const int b = best();
  json evaluations = json::array();
  for (const TuneEvaluation& e : trace_) evaluations.push_back(evaluation_json(spec_, e, true));
  json names = json::array();
  for (const TuneParameter& p : spec_.parameters) names.push_back(p.name);
  write_file_atomic(out_dir_ / "trace.json", json{{"parameters", names},
                                                  {"evaluations", evaluations},
                                                  {"best", b},
                                                  {"stop_reason", stop_reason}}
                                                 .dump(1) +
                                                 "\n");
}

// The metrics that have data, in tune_metrics() order: trace.csv's and index.html's columns.
std::vector<std::string> Search::metric_columns() const {
  std::vector<std::string> metrics;
  for (const std::string& m : tune_metrics()) {
    if (!trace_.empty() && trace_.front().parts.count(m)) metrics.push_back(m);
  }
  return metrics;
}

// trace.csv: one row per evaluation, every number exact (%.17g).
void Search::write_trace_csv() const {
  const std::vector<std::string> metrics = metric_columns();
  std::string csv = "evaluation,phase";
  auto cell = [&csv](const std::string& v) {
    csv += ',';
    csv += v;
  };
  for (const TuneParameter& p : spec_.parameters) cell(p.name);
  cell("objective");
  for (const std::string& m : metrics) cell(m);
  csv += ",feasible,jobs_wall_s\n";
  for (const TuneEvaluation& e : trace_) {
    csv += std::to_string(e.index);
    cell(e.phase);
    for (double v : e.values) cell(num(v));
    cell(num(e.objective));
    for (const std::string& m : metrics) cell(e.parts.count(m) ? num(e.parts.at(m)) : "");
    cell(e.feasible ? "true" : "false");
    cell(num(e.jobs_wall_s));
    csv += '\n';
  }
  write_file_atomic(out_dir_ / "trace.csv", csv);
}

// evaluations.mcap: the same rows as JSON messages, one second of log time per evaluation.
void Search::write_evaluations_mcap() const {
  logs::Writer w(out_dir_ / "evaluations.mcap");
  const uint16_t schema = w.add_schema("pernav.TuneEvaluation", "jsonschema",
                                       R"({"type":"object","properties":{"evaluation":{"type":"integer"},)"
                                       R"("phase":{"type":"string"},"parameters":{"type":"object"},)"
                                       R"("objective":{"type":"number"},"parts":{"type":"object"},)"
                                       R"("feasible":{"type":"boolean"},"jobs_wall_s":{"type":"number"},)"
                                       R"("seed_objectives":{"type":"array","items":{"type":"number"}}}})");
  const uint16_t channel = w.add_channel(schema, "/tune/evaluations", "json");
  for (const TuneEvaluation& e : trace_) {
    w.write_message(channel, uint64_t(e.index) * 1000000000ull, evaluation_json(spec_, e, false).dump(),
                    uint32_t(e.index));
  }
  w.close();
}

// best.toml: a manifest that includes the tuned one and sets the best values.
void Search::write_best_toml() const {
  const int b = best();
  if (b < 0) return;
  const TuneEvaluation& e = trace_[size_t(b)];
  std::map<std::string, std::string> lines;  // key -> TOML value
  std::string set_args;
  for (const std::string& o : options_.overrides) {
    const std::string key = o.substr(0, o.find('='));
    json v = base_.at(key);
    for (const KeySpec& k : manifest_schema()) {
      if (k.path == key && k.is_path) {
        v = fs::relative(fs::absolute(base_.dir() / v.get<std::string>()), fs::absolute(out_dir_)).string();
      }
    }
    lines[key] = v.dump();
  }
  std::string controller_set;
  for (const auto& [key, v] : candidate_keys(spec_, e.values)) {
    lines[key] = num(v);
    set_args += " --set " + key + "=" + num(v);
    controller_set += std::string(controller_set.empty() ? "" : ", ") + "\"" + key + "=" + num(v) + "\"";
  }
  std::string toml = "# The best point of `runner tune` (evaluation " + std::to_string(b) + " of " +
                     std::to_string(trace_.size()) + ", objective " + num(e.objective) + "):\n# " +
                     file_.string() + " with the tuned values; `runner run` takes this file. To reuse the\n"
                     "# search's artifacts, run the tuned manifest itself with" + set_args + "\n"
                     "# To run it beside " + spec_.controller + " in one analysis (experiments/tuned.toml): a "
                     "controller with " + spec_.controller + "'s keys and\n#   set = [" + controller_set + "]\n";
  // Relative while the run folder lies in the manifest's tree (a checkout moves as a whole).
  const fs::path manifest = fs::weakly_canonical(file_), folder = fs::weakly_canonical(out_dir_);
  const bool same_tree = *std::next(manifest.begin()) == *std::next(folder.begin());
  toml += "include = [" + json((same_tree ? fs::relative(manifest, folder) : manifest).string()).dump() + "]\n\n";
  for (const auto& [key, v] : lines) toml += key + " = " + v + "\n";
  write_file_atomic(out_dir_ / "best.toml", toml);
}

// "text" as a sentence of the page: "Text."
std::string sentence(std::string text) {
  if (!text.empty()) text[0] = char(std::toupper(static_cast<unsigned char>(text[0])));
  return text + ".";
}

// index.html: the objective per evaluation and per parameter, and the table.
void Search::write_index_html(const std::string& stop_reason) const {
  const int b = best();
  const std::vector<std::string> metrics = metric_columns();
  std::vector<double> idx, obj;
  std::vector<bool> feas;
  for (const TuneEvaluation& e : trace_) {
    idx.push_back(e.index), obj.push_back(e.objective), feas.push_back(e.feasible);
  }
  std::string objective_text;
  for (const auto& [metric, w] : spec_.weights) {
    objective_text += (objective_text.empty() ? "" : " + ") + short_num(w) + " &times; " + metric;
  }
  std::string html = "<!doctype html><html><head><meta charset=\"utf-8\"><title>runner tune</title><style>"
                     "body{font-family:sans-serif;margin:2em}td,th{padding:2px 8px;text-align:right}"
                     "tr.best{background:#fdd}</style></head><body><h1>runner tune: " + file_.filename().string() +
                     "</h1><p>" + spec_.algorithm + (spec_.local_algorithm.empty() ? "" : " then " + spec_.local_algorithm) +
                     ", " + std::to_string(trace_.size()) + " evaluations" +
                     (stop_reason.empty() ? " so far" : " (" + stop_reason + ")") + "; objective (maximized): " +
                     objective_text + ", the mean over train.seeds = " +
                     std::to_string(PipelineSettings::read(base_).train.seeds) + " seeds.</p>" +
                     "<p>" + sentence(within_noise_text(within_noise(), spec_.objective_noise)) + "</p>";
  if (!trace_.empty()) {
    html += "<h2>Objective per evaluation</h2>" + svg_plot("evaluation", idx, obj, feas, b, false, true);
    html += "<h2>Objective per parameter</h2>";
    for (size_t i = 0; i < spec_.parameters.size(); ++i) {
      std::vector<double> xs;
      for (const TuneEvaluation& e : trace_) xs.push_back(e.values[i]);
      html += svg_plot(spec_.parameters[i].name, xs, obj, feas, b, spec_.parameters[i].log_scale, false);
    }
  }
  html += "<h2>Evaluations</h2><table><tr><th>#</th><th>phase</th>";
  for (const TuneParameter& p : spec_.parameters) html += "<th>" + p.name + "</th>";
  html += "<th>objective</th>";
  for (const std::string& m : metrics) html += "<th>" + m + "</th>";
  html += "<th>jobs wall s</th></tr>";
  for (const TuneEvaluation& e : trace_) {
    html += std::string("<tr") + (e.index == b ? " class=\"best\"" : "") + "><td>" + std::to_string(e.index) +
            "</td><td>" + e.phase + (e.feasible ? "" : " (infeasible)") + "</td>";
    for (double v : e.values) html += "<td>" + short_num(v) + "</td>";
    html += "<td>" + short_num(e.objective) + "</td>";
    for (const std::string& m : metrics) html += "<td>" + (e.parts.count(m) ? short_num(e.parts.at(m)) : "") + "</td>";
    html += "<td>" + short_num(e.jobs_wall_s) + "</td></tr>";
  }
  html += "</table></body></html>\n";
  write_file_atomic(out_dir_ / "index.html", html);
}

void Search::write_outputs(const std::string& stop_reason) const {
  write_trace_json(stop_reason);
  write_trace_csv();
  write_evaluations_mcap();
  write_best_toml();
  write_index_html(stop_reason);
}

}  // namespace

std::string within_noise_text(const std::vector<int>& tied, double noise) {
  if (noise <= 0) return "the objective's noise is not measured (tune.objective_noise)";
  std::string list;
  for (int i : tied) list += (list.empty() ? "" : ", ") + std::to_string(i);
  return "within the objective's measured noise (tune.objective_noise = " + short_num(noise) + ") of the best: " +
         (tied.empty() ? "no other evaluation" : "evaluations " + list + ", which the search cannot tell apart from it");
}

TuneResult run_tune(const fs::path& manifest_file, const TuneOptions& options) {
  const Manifest base = load_manifest(manifest_file, options.overrides);
  Search search(manifest_file, base, read_tune_spec(base), options);
  // Every problem a candidate's manifest or plan can have shows at the start
  // point, before anything runs.
  search.prepare(search.start_unit());
  search.warn_of_a_moved_start();
  if (options.on_checked) options.on_checked();
  return search.run();
}

}  // namespace runner
