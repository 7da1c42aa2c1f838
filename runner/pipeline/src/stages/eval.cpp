// The `eval` stage: episodes of a trained controller with a fixed policy,
// summarized per episode in episodes.json for the analysis.
#include <algorithm>
#include <cstdio>

#include "common/hash.h"
#include "episode_logging.h"
#include "nav.h"
#include "job_names.h"
#include "plan.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json episode_summary(const EpisodeRecord& r, const NavSpec& nav, const PlannedEpisode& e) {
  json robot = json::array(), yaw = json::array(), human = json::array(), in_view = json::array();
  for (const auto& s : r.steps) {
    robot.push_back({s.robot.x, s.robot.y});
    yaw.push_back(s.robot.yaw);
    if (s.human_present) human.push_back({s.human.x, s.human.y});
    in_view.push_back(s.detection.k_H == 1);
  }
  robot.push_back({r.final_robot.x, r.final_robot.y});
  yaw.push_back(r.final_robot.yaw);
  in_view.push_back(false);
  return {{"episode", r.index},
          {"scene", nav.scenes[size_t(e.scene)].name},
          {"human_mode", e.human_mode},
          {"rng_key", common::to_hex(r.rng_key)},
          {"start", {r.start.x, r.start.y, r.start.yaw}},
          {"goal", {r.goal.x, r.goal.y}},
          {"outcome", outcome_name(r.outcome)},
          {"collided_with", world2d::to_string(r.collided_with.kind)},
          {"steps", r.steps.size()},
          {"return", r.return_sum},
          {"robot", robot},
          {"robot_yaw", yaw},
          {"human", human},
          {"human_in_view", in_view}};
}


}  // namespace

void run_eval_stage(StageContext& ctx) {
  const EvalSpec spec = eval_spec_from_params(ctx.job.params, ctx.manifest_dir);
  std::unique_ptr<learn::BetaVae> vae = load_vae(ctx.input_of("vae"));
  const std::unique_ptr<learn::Td3Agent> agent = load_agent(ctx.input_of("train"), ctx.manifest_dir);
  const auto cameras = make_cameras(spec.nav);
  world2d::Episode episode;
  EpisodeLogger logger(ctx.out_dir / "episodes.mcap", job_description(ctx), spec.nav.controller);
  const auto predictor = spec.nav.state.predicted_pose ? load_predictor(ctx.input_of("predictor")) : nullptr;
  const Controller policy = policy_controller(*agent, *vae, spec.nav.state, predictor.get());
  const int n = eval_episode_count(spec);
  json summaries = json::array();
  ctx.progress.start("episodes", n);
  for (int k = 0; k < n; ++k) {
    PlannedEpisode pe;
    const world2d::EpisodeSpec ep_spec = eval_episode_spec(spec, k, pe);
    const world2d::Scene& scene = spec.nav.scenes[size_t(pe.scene)];
    EpisodeRecord r = rollout(
        episode, *cameras[size_t(pe.scene)], scene, k, pe.key, ep_spec, policy,
        [&](const StepRecord& step, const Observation& obs) { logger.step(step, obs, false); },
        [&](const EpisodeRecord& head) { logger.begin(head, scene, "eval"); });
    logger.end(r);
    json summary = episode_summary(r, spec.nav, pe);
    if (!spec.demos.empty()) {
      const ScenarioDemo& d = spec.demos[size_t(k / spec.episodes_per_demo)];
      summary["scenario"] = d.scenario;
      summary["demonstration"] = d.file;
    }
    summaries.push_back(std::move(summary));
    ctx.progress.update(k + 1);
  }
  logger.close();
  write_file_atomic(ctx.out_dir / "episodes.json", summaries.dump() + "\n");
  int goals = 0;
  for (const auto& e : summaries) {
    goals += metrics::outcome_from_string(e.at("outcome").get<std::string>()) == metrics::Outcome::success;
  }
  std::printf("eval %s (trained as %s): %d episodes, %d reached the goal\n",
              ctx.job.params.value("evaluated_as", spec.nav.controller).c_str(), spec.nav.controller.c_str(), n, goals);
  ctx.progress.finish();
}

namespace {

// The master seed, not the training seed: every controller meets the same
// episodes. eval.seed gives a search (runner tune) episodes of its own, so
// that it never sees the report's.
uint64_t episode_seed(const Planner& p) { return uint64_t(p.s.eval.seed < 0 ? p.seed : p.s.eval.seed); }

// The scenario evaluations (paper Fig. 5, 8) of one controller and seed, and
// their ablations (Fig. 8 D-H).
void plan_scenario_evals(Planner& p, const std::string& name, int i, const std::vector<std::string>& variants,
                         const json& demos) {
  const std::string trained = p.trained_as(name);
  for (const std::string& ablation : variants) {
    Job job;
    job.stage = "eval";
    job.name = job_names::scenario_eval(name, i, ablation);
    job.params = p.nav_params(name, trained, episode_seed(p));
    job.params["evaluated_as"] = ablation.empty() ? name : name + "/" + ablation;
    job.params["human_modes"] = json::array();
    job.params["episodes"] = 0;
    job.params["scenario_demos"] = demos;
    job.params["episodes_per_demo"] = p.s.eval.episodes_per_demo;
    if (!ablation.empty()) job.params["ablation"] = ablation;
    job.inputs = p.state_inputs(trained);
    job.inputs.push_back(job_names::train(trained, i));
    p.g.add(std::move(job));
  }
}

}  // namespace

const settings::Fields<EvalSettings>& eval_fields();

namespace {

bool same_scene(const json& a, const json& b) {
  return a.at("name") == b.at("name") || a.at("file") == b.at("file") || a.at("sha256") == b.at("sha256");
}

// The key that lists a training scene equal to `ref` (by name, file or
// content: a copy under another name is still seen in training), or "".
// Every set's list starts with scenes.use's, and set "" comes first.
std::string training_use_of(const Planner& p, const json& ref) {
  for (const auto& [set, refs] : p.training_scene_refs) {
    for (const json& t : refs) {
      if (same_scene(t, ref)) return p.scene_list_key(set);
    }
  }
  return "";
}

// The held-out scenes as job parameters, checked: none is a training scene
// of any controller (by name, file or content), each has its file.
json heldout_scene_refs(const Planner& p) {
  const EvalSettings& e = p.s.eval;
  const std::string key = settings::key_of("eval", eval_fields(), &EvalSettings::scenes);
  ScenesSettings heldout = p.s.scenes;
  if (!e.scenes_dir.empty()) heldout.dir = e.scenes_dir;
  json refs = json::array();
  for (const std::string& name : e.scenes) {
    if (std::find(p.scenes.begin(), p.scenes.end(), name) != p.scenes.end()) {
      throw p.error_at(key, "'" + name + "' is in scenes.use: a held-out scene is one no other stage reads");
    }
    const fs::path file = p.m.dir() / heldout.dir / (name + ".toml");
    if (!fs::is_regular_file(file)) throw p.error_at(key, "no scene file " + file.lexically_normal().string());
    json ref = scene_ref(p.m, heldout, name);
    const std::string trained_in = training_use_of(p, ref);
    if (!trained_in.empty()) {
      throw p.error_at(key, "'" + name + "' is in " + trained_in + ": a held-out scene is one no other stage reads");
    }
    refs.push_back(std::move(ref));
  }
  return refs;
}

// Every controller and seed on random episodes in the held-out scenes, with
// the training's settings otherwise: the same human modes and episode count
// per scene and mode as eval.episodes.
void plan_heldout_evals(Planner& p) {
  if (p.s.eval.episodes == 0) {
    throw p.error_at(settings::key_of("eval", eval_fields(), &EvalSettings::scenes),
                     "held-out scenes take eval.episodes per scene and human mode: set eval.episodes > 0");
  }
  const json scenes = heldout_scene_refs(p);
  const std::vector<std::string>& only = p.s.eval.scenes_controllers;
  for (const std::string& name : only) {
    if (!p.s.controllers.count(name)) {
      throw p.error_at(settings::key_of("eval", eval_fields(), &EvalSettings::scenes_controllers),
                       "no controller named '" + name + "'");
    }
  }
  for (const std::string& name : p.controllers) {
    if (!only.empty() && std::find(only.begin(), only.end(), name) == only.end()) continue;
    const std::string trained = p.trained_as(name);
    for (int i = 0; i < p.s.train.seeds; ++i) {
      Job job;
      job.stage = "eval";
      job.name = job_names::heldout_eval(name, i);
      job.params = p.nav_params(name, trained, episode_seed(p));
      job.params["scenes"] = scenes;
      job.params["held_out"] = true;
      job.params["evaluated_as"] = name + "/held_out";
      job.params["human_modes"] = p.s.eval.human_modes;
      job.params["episodes"] = p.s.eval.episodes;
      job.inputs = p.state_inputs(trained);
      job.inputs.push_back(job_names::train(trained, i));
      p.g.add(std::move(job));
    }
  }
}

}  // namespace

const settings::Fields<EvalSettings>& eval_fields() {
  using settings::field;
  using E = EvalSettings;
  static const settings::Fields<E> f = {
      field("episodes", &E::episodes, "evaluation episodes per scene and human mode (0: no evaluation)", 0, 1000000),
      field("human_modes", &E::human_modes, "human modes of the evaluation", 1, 4),
      field("episodes_per_demo", &E::episodes_per_demo,
            "episodes per demonstration of demos.index, from its start (randomized after the first), goal and human "
            "(paper Fig. 5, 8; 0: none)", 0, 1000000),
      field("ablations", &E::ablations,
            "scenario evaluations with the scene changed (paper Fig. 8 D-H): the human walking towards the robot on "
            "A*, the human, the furniture or both removed")
          .one_of({"opposite_human", "no_human", "no_furniture", "no_human_no_furniture"}),
      field("ablation_controllers", &E::ablation_controllers,
            "controllers whose scenario evaluation is repeated for each of eval.ablations"),
      field("scenes", &E::scenes,
            "held-out scenes (names in eval.scenes_dir): random-mode evaluation episodes there, as configuration "
            "NAME/held_out, in scenes no other stage reads (not in scenes.use)"),
      field("scenes_dir", &E::scenes_dir, "folder of eval.scenes, relative to the manifest (empty: scenes.dir)").path(),
      field("scenes_controllers", &E::scenes_controllers,
            "the controllers evaluated in eval.scenes (empty: every controller)"),
      field("seed", &E::seed,
            "master seed of every evaluation's episodes (-1: run.seed); a search sets its own so that it never sees "
            "the report's episodes", -1, 4294967295.0),
  };
  return f;
}

void eval_keys(Schema& schema) { settings::append_keys(schema, "eval", eval_fields()); }
void read_eval_settings(const Manifest& m, EvalSettings& s) { settings::read(m, "eval", eval_fields(), s); }

// One evaluation per controller and seed on random episodes, then the
// scenario evaluations. With a focus (runner tune), the focused controller's
// only, its scenario evaluations on the focus' scenarios, without ablations.
void plan_eval(Planner& p) {
  const EvalSettings& e = p.s.eval;
  const int seeds = p.s.train.seeds;
  const std::vector<std::string> evaluated = p.focus ? std::vector{p.focus->controller} : p.controllers;
  if (e.episodes > 0) {
    for (const std::string& name : evaluated) {
      const std::string trained = p.trained_as(name);
      for (int i = 0; i < seeds; ++i) {
        Job job;
        job.stage = "eval";
        job.name = job_names::eval(name, i);
        job.params = p.nav_params(name, trained, episode_seed(p));
        job.params["evaluated_as"] = name;
        job.params["human_modes"] = e.human_modes;
        job.params["episodes"] = e.episodes;
        job.inputs = p.state_inputs(trained);
        job.inputs.push_back(job_names::train(trained, i));
        p.g.add(std::move(job));
      }
    }
  }
  if (!e.scenes.empty() && !p.focus) plan_heldout_evals(p);
  for (const std::string& name : e.ablations.empty() ? std::vector<std::string>{} : e.ablation_controllers) {
    if (!p.s.controllers.count(name)) {
      throw p.error_at(settings::key_of("eval", eval_fields(), &EvalSettings::ablation_controllers),
                       "no controller named '" + name + "'");
    }
  }
  const json& demos = p.focus ? p.focus->scenario_demos : p.demo_files;
  if (e.episodes_per_demo == 0 || p.demo_files.empty() || demos.empty()) return;
  for (const std::string& name : evaluated) {
    std::vector<std::string> variants = {""};
    const auto& ablated = e.ablation_controllers;
    if (!p.focus && std::find(ablated.begin(), ablated.end(), name) != ablated.end()) {
      variants.insert(variants.end(), e.ablations.begin(), e.ablations.end());
    }
    for (int i = 0; i < seeds; ++i) plan_scenario_evals(p, name, i, variants, demos);
  }
}

}  // namespace runner
