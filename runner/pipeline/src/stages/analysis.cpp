// The `analysis` stage (paper Sec. V): from every evaluation job's episodes,
// the rates with Wilson intervals (Fig. 6), the deviation-aware Fréchet
// metric of every scenario episode against its demonstration (Fig. 7), the
// social metrics, the trajectories of every scenario and configuration
// (Fig. 5, 8), and the claims file of analysis.claims decided across training
// seeds by the claims module (experiments/claims/README.md). Writes the
// report's input files (experiments/report/README.md), except run.json,
// which `runner run` adds with the run's wall times.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

#include "claims/claims.h"
#include "demos/demos.h"
#include "world2d/world2d.h"
#include "engine/graph.h"
#include "episode_logging.h"
#include "metrics/frechet.h"
#include "metrics/social.h"
#include "plan.h"
#include "scoring.h"
#include "engine/stage.h"
#include "job_names.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using RateKey = std::tuple<std::string, int, int, std::string, std::string>;  // config, seed, mode, scene, scenario
using SocialKey = std::tuple<std::string, int, std::string, std::string>;     // config, mode, scene, scenario

struct Episode {
  std::string config;
  int seed = 0;      // the training seed (eval/NAME/seedI)
  size_t run = 0;    // its eval job's claims::EvaluatedRun
  json data;         // one entry of an eval job's episodes.json
};

json ci(const metrics::Rate& r) { return json::array({r.lo95, r.hi95}); }

json polygon(const world2d::Polygon& p) {
  json out = json::array();
  for (const auto& v : p) out.push_back({v.x, v.y});
  return out;
}

json curve_json(const std::vector<world2d::Vec2>& c) {
  json out = json::array();
  for (const auto& v : c) out.push_back({v.x, v.y});
  return out;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / double(v.size());
}

// The per-episode social metrics under social.json's names, as the claims
// module takes them; a metric undefined for the episode is absent.
std::map<std::string, double> social_of(const metrics::EpisodeMetrics& m) {
  std::map<std::string, double> out = {{"path_length_m", m.path_length_m},
                                       {"path_irregularity", m.path_irregularity_rad_per_m}};
  if (m.time_to_goal_s) out["time_to_goal_s"] = *m.time_to_goal_s;
  if (m.min_centre_distance_m) out["min_human_distance_m"] = *m.min_centre_distance_m;
  // The zone shares are of the steps with a human, as social.json averages them.
  if (m.min_clearance_m) {
    out["intimate_share"] = m.intimate_share;
    out["personal_share"] = m.personal_share;
  }
  if (m.mean_jerk_m_per_s3) out["mean_jerk"] = *m.mean_jerk_m_per_s3;
  return out;
}

// The claims file the planner named by {file, sha256}, decided on the runs;
// its path in the output is the planned (manifest-relative) one, so the
// artifact does not depend on where the checkout is.
void write_claims(const StageContext& ctx, const std::vector<claims::EvaluatedRun>& runs) {
  const json& ref = ctx.job.params.at("claims");
  claims::ClaimsFile file = claims::load_claims(planned_file(ref, ctx.manifest_dir).string());
  file.path = ref.at("file").get<std::string>();
  const claims::Table table = claims::make_table(runs);
  write_file_atomic(ctx.out_dir / "claims.json", claims::results_json(file, claims::evaluate(file, table)));
  write_file_atomic(ctx.out_dir / "aggregates.json",
                    claims::aggregates_json(file.statistics, claims::aggregate_table(table, file.statistics)));
}

// One rates.json row per (config, training seed, human mode, scene, scenario).
json rates_json(const std::map<RateKey, std::vector<metrics::EpisodeRecord>>& groups) {
  json rates = json::array();
  for (const auto& [key, records] : groups) {
    const auto& [config, seed, mode, scene, scenario] = key;
    const metrics::EpisodeSummary s = metrics::summarize(records);
    rates.push_back({{"config", config},
                     {"seed", seed},
                     {"human_mode", mode},
                     {"scene", scene},
                     {"scenario", scenario.empty() ? json(nullptr) : json(scenario)},
                     {"episodes", s.episodes},
                     {"success", s.success.rate},
                     {"collision", s.collision.rate},
                     {"timeout", s.timeout.rate},
                     {"success_ci", ci(s.success)},
                     {"collision_ci", ci(s.collision)},
                     {"timeout_ci", ci(s.timeout)},
                     {"collisions_by_kind",
                      {{"wall", s.collision_wall.count},
                       {"furniture", s.collision_furniture.count},
                       {"human", s.collision_human.count}}}});
  }
  return rates;
}

// One social.json row per (config, human mode, scene, scenario), over every seed.
json social_json(const std::map<SocialKey, std::vector<metrics::EpisodeRecord>>& groups) {
  json social = json::array();
  for (const auto& [key, records] : groups) {
    const auto& [config, mode, scene, scenario] = key;
    const metrics::EpisodeSummary s = metrics::summarize(records);
    auto stat_or_null = [](const metrics::Stat& st) { return st.n ? json(st.mean) : json(nullptr); };
    // Centre to centre, as the report's column is defined; the clearance (surface to surface) is that minus 0.43 m.
    std::vector<double> min_centre;
    for (size_t i = 0; i < records.size(); ++i) {
      const auto m = metrics::episode_metrics(records[i], i);
      if (m.min_centre_distance_m) min_centre.push_back(*m.min_centre_distance_m);
    }
    social.push_back({{"config", config},
                      {"scenario", scenario.empty() ? json(nullptr) : json(scenario)},
                      {"human_mode", mode},
                      {"episodes", s.episodes},
                      {"path_length_m", s.path_length_m.mean},
                      {"time_to_goal_s", stat_or_null(s.time_to_goal_s)},
                      {"min_human_distance_m", min_centre.empty() ? json(nullptr) : json(mean(min_centre))},
                      {"intimate_share", s.intimate_share.n ? s.intimate_share.mean : 0.0},
                      {"personal_share", s.personal_share.n ? s.personal_share.mean : 0.0},
                      {"path_irregularity", s.path_irregularity_rad_per_m.mean},
                      {"mean_jerk", s.mean_jerk_m_per_s3.n ? s.mean_jerk_m_per_s3.mean : 0.0}});
  }
  return social;
}

}  // namespace

namespace {

// Each scenario's demonstration (the first of its files) and scene, for Fréchet and the plots.
struct ScenarioInfo {
  std::vector<world2d::Vec2> drawn, human;
  std::map<std::string, std::vector<world2d::Vec2>> drawn_by_file;
  json scene_ref;
};

// What the analysis reads: every evaluation's episodes and scenarios.
struct Evaluations {
  std::vector<Episode> episodes;
  std::map<std::string, ScenarioInfo> scenarios;
  std::vector<std::string> scenario_order;
  std::vector<claims::EvaluatedRun> runs;  // one per eval job, for the claims file
};

void add_scenarios(const StageContext& ctx, const json& scenario_demos, Evaluations& in) {
  for (const json& d : scenario_demos) {
    const std::string sc = d.at("scenario").get<std::string>();
    ScenarioInfo& info = in.scenarios[sc];
    const std::string file = d.at("file").get<std::string>();
    if (info.drawn_by_file.count(file)) continue;
    const demos::Demonstration demo = demos::load_demonstration((ctx.manifest_dir / file).string());
    info.drawn_by_file[file] = demo.path.sampled(0.05);
    if (!info.drawn.empty()) continue;
    in.scenario_order.push_back(sc);
    info.drawn = info.drawn_by_file[file];
    if (demo.static_human) info.human = {*demo.static_human};
    if (demo.human) {
      for (const auto& tp : demo.human->sampled().points) info.human.push_back({tp.x, tp.y});
    }
    info.scene_ref = d.at("scene");
  }
}

Evaluations read_evaluations(const StageContext& ctx) {
  Evaluations in;
  for (const auto& [name, dir] : ctx.inputs) {
    const json meta = json::parse(read_file(dir / "meta.json"));
    const json& p = meta.at("params");
    const std::string config = p.value("evaluated_as", p.at("controller").get<std::string>());
    const int seed = job_names::eval_seed_index(name);
    // A controller of another persona or trained in more scenes, or one
    // evaluated in held-out scenes, is a variant, as an ablation is: the
    // paper's claims about "every other configuration" leave it out.
    const bool variant = p.contains("ablation") || p.contains("persona") || p.contains("held_out") ||
                         p.contains(kExtraScenes);
    in.runs.push_back({config, std::to_string(seed), variant, {}});
    for (const json& e : json::parse(read_file(dir / "episodes.json"))) {
      in.episodes.push_back({config, seed, in.runs.size() - 1, e});
    }
    if (p.contains("scenario_demos")) add_scenarios(ctx, p.at("scenario_demos"), in);
  }
  return in;
}

// A scenario episode's deviation-aware Fréchet metric against its drawn
// demonstration path: into the claims' episode and a frechet.json row.
json frechet_row(const Episode& episode, const Evaluations& in, int index, claims::EvaluatedEpisode& evaluated) {
  const json& e = episode.data;
  const std::string scenario = e.at("scenario").get<std::string>();
  metrics::Curve drawn;
  for (const auto& v : in.scenarios.at(scenario).drawn_by_file.at(e.at("demonstration").get<std::string>())) {
    drawn.push_back({v.x, v.y});
  }
  const DemonstrationScore score = score_against(robot_curve(e), drawn);
  evaluated.t_star = score.deviation.t_star;
  evaluated.f_t_star_m = score.f_t_star_m;
  evaluated.frechet_m = score.frechet_m;
  evaluated.discrete_frechet_m = score.discrete_frechet_m;
  return {{"scenario", scenario},
          {"config", episode.config},
          {"seed", episode.seed},
          {"episode", index},
          {"t_star", score.deviation.t_star},
          {"f_t_star_m", score.f_t_star_m},
          {"frechet_m", score.frechet_m},
          {"discrete_frechet_m", score.discrete_frechet_m},
          {"direction", metrics::to_string(score.deviation.direction)}};
}

// Rates per (config, training seed, human mode, scene, scenario); social
// metrics per (config, human mode, scene, scenario), over the seeds.
struct Scores {
  std::map<RateKey, std::vector<metrics::EpisodeRecord>> by_seed;
  std::map<SocialKey, std::vector<metrics::EpisodeRecord>> groups;
  json frechet = json::array();
};

Scores score_episodes(Evaluations& in, Progress& progress) {
  Scores out;
  std::map<std::tuple<std::string, std::string, int>, int> frechet_episodes;  // per (scenario, config, seed)
  for (size_t i = 0; i < in.episodes.size(); ++i) {
    const Episode& episode = in.episodes[i];
    const json& e = episode.data;
    const std::string scenario = e.value("scenario", "");
    // A scenario episode's human does what the demonstration's did (standing
    // or walking): the paper's "demo behaviour", mode 5, in Fig. 6.
    const int mode = scenario.empty() ? e.at("human_mode").get<int>() : 5;
    const std::string scene = e.at("scene").get<std::string>();
    const metrics::EpisodeRecord record = summary_record(e);
    out.by_seed[{episode.config, episode.seed, mode, scene, scenario}].push_back(record);
    out.groups[{episode.config, mode, scene, scenario}].push_back(record);
    claims::EvaluatedEpisode& evaluated = in.runs[episode.run].episodes.emplace_back();
    evaluated.human_mode = mode;
    evaluated.scenario = scenario;
    evaluated.outcome = e.at("outcome").get<std::string>();
    if (evaluated.outcome == "collision") evaluated.collided_with = e.at("collided_with").get<std::string>();
    evaluated.social = social_of(metrics::episode_metrics(record, i));
    if (!scenario.empty()) {
      const int index = frechet_episodes[{scenario, episode.config, episode.seed}]++;
      out.frechet.push_back(frechet_row(episode, in, index, evaluated));
    }
    progress.update(int64_t(i + 1));
  }
  return out;
}

json scene_json(const world2d::Scene& scene, bool furnished) {
  json walls = json::array(), furniture = json::array(), rooms = json::array();
  for (const auto& w : scene.walls) walls.push_back({{"polygon", polygon(w.footprint)}});
  if (furnished) {
    for (const auto& f : scene.furniture) furniture.push_back({{"name", f.name}, {"polygon", polygon(f.footprint)}});
  }
  for (const auto& r : scene.rooms) rooms.push_back({{"name", r.name}, {"polygon", polygon(r.area)}});
  return {{"name", scene.name}, {"walls", walls}, {"furniture", furniture}, {"rooms", rooms}};
}

// The episodes of one configuration in one scenario, as the plots draw them.
json plot_episodes(const Evaluations& in, const std::string& config, const std::string& scenario) {
  json eps = json::array();
  for (const auto& e : in.episodes) {
    if (e.config != config || e.data.value("scenario", "") != scenario) continue;
    const metrics::Outcome outcome = metrics::outcome_from_string(e.data.at("outcome").get<std::string>());
    eps.push_back({{"robot", e.data.at("robot")},
                   {"human", e.data.at("human")},
                   {"human_in_view", e.data.at("human_in_view")},
                   {"start", {e.data.at("start")[0], e.data.at("start")[1]}},
                   {"goal", e.data.at("goal")},
                   {"outcome", world2d::to_string(termination_of(outcome))}});
  }
  return eps;
}

// Trajectories: every scenario and configuration.
json trajectory_plots(const StageContext& ctx, const Evaluations& in) {
  json plots = json::array();
  std::vector<std::string> configs;
  for (const auto& e : in.episodes) {
    if (std::find(configs.begin(), configs.end(), e.config) == configs.end()) configs.push_back(e.config);
  }
  for (const std::string& sc : in.scenario_order) {
    const ScenarioInfo& info = in.scenarios.at(sc);
    const world2d::Scene scene = load_scene_ref(info.scene_ref, ctx.manifest_dir);
    for (const std::string& config : configs) {
      // The furniture ablations (config "NAME/no_furniture") ran without it.
      const bool furnished = config.find("no_furniture") == std::string::npos;
      // Without the human, or with one walking on A* instead (drawn from the
      // episodes), the demonstration's human was not there.
      const bool demo_human = config.find("/no_human") == std::string::npos &&
                              config.find("/opposite_human") == std::string::npos;
      json eps = plot_episodes(in, config, sc);
      if (eps.empty()) continue;
      plots.push_back({{"scenario", sc},
                       {"title", sc},
                       {"config", config},
                       {"scene", scene_json(scene, furnished)},
                       {"demonstration", curve_json(info.drawn)},
                       {"human_demo", demo_human ? curve_json(info.human) : json::array()},
                       {"episodes", std::move(eps)}});
    }
  }
  return plots;
}

}  // namespace

void run_analysis_stage(StageContext& ctx) {
  Evaluations in = read_evaluations(ctx);
  ctx.progress.start("episodes", int64_t(in.episodes.size()));
  const Scores scores = score_episodes(in, ctx.progress);
  const json rates = rates_json(scores.by_seed), social = social_json(scores.groups);
  const json plots = trajectory_plots(ctx, in);
  write_file_atomic(ctx.out_dir / "rates.json", rates.dump(1) + "\n");
  write_file_atomic(ctx.out_dir / "frechet.json", scores.frechet.dump(1) + "\n");
  write_file_atomic(ctx.out_dir / "social.json", social.dump(1) + "\n");
  write_file_atomic(ctx.out_dir / "trajectories.json", json{{"scenarios", plots}}.dump() + "\n");
  write_claims(ctx, in.runs);
  std::printf("analysis: %zu episodes, %zu rate rows, %zu Fréchet rows, %zu trajectory plots\n", in.episodes.size(),
              rates.size(), scores.frechet.size(), plots.size());
  ctx.progress.finish();
}

namespace {

const settings::Fields<AnalysisSettings>& analysis_fields() {
  using settings::field;
  static const settings::Fields<AnalysisSettings> f = {
      field("claims", &AnalysisSettings::claims,
            "the claims file the analysis decides across training seeds (experiments/claims/README.md), relative to "
            "the manifest")
          .path(),
  };
  return f;
}

}  // namespace

void analysis_keys(Schema& schema) { settings::append_keys(schema, "analysis", analysis_fields()); }
void read_analysis_settings(const Manifest& m, AnalysisSettings& s) {
  settings::read(m, "analysis", analysis_fields(), s);
}

namespace {

// runner tune's analyses: one per training seed, of that seed's evaluations
// of the focused controller, as the run's analysis (the same metric and
// claims file).
void plan_seed_analyses(Planner& p, const json& params) {
  for (int i = 0; i < p.s.train.seeds; ++i) {
    Job job;
    job.stage = "analysis";
    job.name = job_names::seed_analysis(i);
    job.params = params;
    for (const std::string& e : {job_names::eval(p.focus->controller, i), job_names::scenario_eval(p.focus->controller, i)}) {
      if (p.g.find(e)) job.inputs.push_back(e);
    }
    if (job.inputs.empty()) {
      throw ManifestError({p.m.file().string() + ": tune: the plan has no evaluation of " + p.focus->controller +
                           " (eval.episodes or eval.episodes_per_demo with demos.use)"});
    }
    p.seed_analyses.push_back(p.g.add(std::move(job)).name);
  }
}

}  // namespace

// The analysis reads every evaluation and the claims file.
void plan_analysis(Planner& p) {
  std::vector<std::string> evals;
  for (const Job& j : p.g.jobs()) {
    if (j.stage == "eval") evals.push_back(j.name);
  }
  if (p.focus) {
    // The claims file is checked first, as the run's analysis checks it.
    plan_seed_analyses(p, evals.empty() ? json() : json{{"frechet", "continuous"}, {"claims", claims_file_ref(p, settings::key_of("analysis", analysis_fields(), &AnalysisSettings::claims))}});
    return;
  }
  if (evals.empty()) return;
  Job job;
  job.stage = "analysis";
  job.name = "analysis";
  job.params = {{"frechet", "continuous"}, {"claims", claims_file_ref(p, settings::key_of("analysis", analysis_fields(), &AnalysisSettings::claims))}};
  job.inputs = evals;
  p.g.add(std::move(job));
}

}  // namespace runner
