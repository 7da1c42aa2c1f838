#include "plan.h"

#include <algorithm>
#include <functional>
#include <map>
#include <set>
#include <stdexcept>

#include "claims/claims.h"
#include "common/hash.h"
#include "common/rng.h"
#include "demos/demos.h"
#include "job_names.h"
#include "navstate.h"
#include "personas/personas.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const settings::Fields<RunSettings>& run_fields() {
  using settings::field;
  static const settings::Fields<RunSettings> f = {
      field("name", &RunSettings::name, "name of the run; the run folder is runs/NAME unless --out is given"),
      field("seed", &RunSettings::seed, "master seed; every random stream is derived from it", 0, 4294967295.0),
  };
  return f;
}

const settings::Fields<ScenesSettings>& scenes_fields() {
  using settings::field;
  static const settings::Fields<ScenesSettings> f = {
      field("dir", &ScenesSettings::dir, "folder of scene files, relative to the manifest").path(),
      field("use", &ScenesSettings::use, "scene names (file stems) this run uses"),
  };
  return f;
}


// A scene set is a scenes table of its own; its list has no default, so that a
// set names every scene it adds.
const settings::Fields<ScenesSettings>& scene_set_fields() {
  using settings::field;
  static const settings::Fields<ScenesSettings> f = {
      field("dir", &ScenesSettings::dir, "folder of the set's scene files, relative to the manifest").path(),
      field("use", &ScenesSettings::use,
            "scene names (file stems) that the controllers naming this set (controllers.*.extra_scenes) train in "
            "besides scenes.use")
          .no_default(),
  };
  return f;
}

fs::path scene_file(const ScenesSettings& scenes, const std::string& name) { return fs::path(scenes.dir) / (name + ".toml"); }

std::string no_scene_file(const Manifest& m, const fs::path& file) {
  const std::string key = settings::key_of("scenes", scenes_fields(), &ScenesSettings::use);
  const ManifestValue& v = m.values().at(key);
  return v.file + (v.line ? ":" + std::to_string(v.line) : "") + ": " + key + ": no scene file " +
         file.lexically_normal().string();
}

}  // namespace

const settings::Fields<ControllerSettings>& controller_fields() {
  using settings::field;
  using C = ControllerSettings;
  static const settings::Fields<C> f = {
      field("demonstrations", &C::demonstrations,
            "learn from the demonstration buffer with the BC loss (false: plain TD3, the VAE-ND configuration)"),
      field("goal_distance", &C::goal_distance, "d_G in the state (false: the VAE-NG ablation)"),
      field("human_detection", &C::human_detection,
            "k_H, d_H, delta-alpha_H at evaluation (false: VAE-HU, human detection off)"),
      field("camera_hfov_deg", &C::camera_hfov_deg,
            "the controller's camera field of view, with its own sim datasets, VAE and demonstration buffer "
            "(VAE-FOV-120: 120; 0: sim.camera_hfov_deg)", 0.0, 170.0),
      field("predictor", &C::predictor,
            "append the predictor's next human pose to the state (S-LSTM, the LSTM-HP configuration; needs "
            "sim.dataset_every = 1)"),
      field(kMemoryLagSteps, &C::memory_lag_steps,
            "append the latent of this many steps before and the last command to the state (not the paper's, "
            "whose state is one frame; 0: the paper's state)", 0, 50)
          .the_papers_default(),
      field("time_left", &C::time_left,
            "append the share of the episode's step budget (train.max_steps) left to the state (not the paper's, "
            "whose state cannot see the timeout coming; false: the paper's state)")
          .the_papers_default(),
      field("obstacle_memory_steps", &C::obstacle_memory_steps,
            "append the nearest obstacle in each of 8 sectors around the robot over the depth frames of this many "
            "steps before and now, placed by odometry (not the paper's, whose state is one frame; 0: the paper's "
            "state)", 0, 50)
          .the_papers_default(),
      field("train_as", &C::train_as,
            "evaluate the controller trained under this other name instead of training one (VAE-HU: VAE-HA)"),
      field("persona", &C::persona,
            "learn from this persona's demonstrations (personas.dir/PERSONA/index.toml, the same situations as "
            "demos.index's) instead of demos.index's (persona \"paper\")"),
      field(kExtraScenes, &C::extra_scenes,
            "train in scenes.use plus the scene set of this name (scene_sets.NAME), with a data controller, sim "
            "datasets, VAE, predictor and demonstration buffer of its own; its random-mode evaluation is in all of "
            "them (empty: scenes.use alone)"),
      field(kControllerSet, &C::set,
            "this controller's own values of train.* and reward.* keys, each \"KEY=VALUE\", VALUE in TOML syntax as "
            "for --set (e.g. a point of runner tune beside Table I's: \"train.lambda_bc=4.4\"); its training, and a "
            "demonstration buffer of its own when the demonstration reward differs, take them; not train.seeds, "
            "train.max_steps, train.human_modes, which every controller shares (empty: the sections' values)")
          .the_papers_default(),
  };
  return f;
}

// reward.collision and reward.timeout are the training's and the
// demonstrations' (read_general_settings copies them over); the data
// controller has its own (datactl.*_reward).
const settings::Fields<RewardSettings>& reward_fields() {
  using settings::field;
  using R = RewardSettings;
  using P = world2d::RewardParams;
  static const settings::Fields<R> f = {
      field("collision", &R::training, &P::collision,
            "reward on a collision, in training and demonstrations (paper: -c/2, c = 10)", -1000.0, 0.0)
          .the_papers_default(),
      field("goal", &R::training, &P::goal, "reward on reaching the goal in training (paper: +c/2)", 0.0, 1000.0)
          .the_papers_default(),
      field("goal_demonstration", &R::demonstration, &P::goal,
            "reward on reaching the goal in the demonstration buffer (paper: +c, higher than in training)", 0.0,
            1000.0)
          .the_papers_default(),
      field("demonstration_state_bonus", &R::demonstration, &P::demonstration_state_bonus,
            "reward on every demonstration state (paper: +c/100)", 0.0, 1000.0)
          .the_papers_default(),
      field("timeout", &R::training, &P::timeout,
            "reward on a timeout, in training and demonstrations (paper: -c/4)", -1000.0, 0.0)
          .the_papers_default(),
  };
  return f;
}

void general_keys(Schema& schema) {
  settings::append_keys(schema, "run", run_fields());
  settings::append_keys(schema, "scenes", scenes_fields());
  settings::append_keys(schema, "scene_sets.*", scene_set_fields());
  settings::append_keys(schema, "controllers.*", controller_fields());
  settings::append_keys(schema, "reward", reward_fields());
}

void read_general_settings(const Manifest& m, PipelineSettings& s) {
  settings::read(m, "run", run_fields(), s.run);
  settings::read(m, "scenes", scenes_fields(), s.scenes);
  for (const std::string& name : m.tables("scene_sets")) {
    settings::read(m, "scene_sets." + name, scene_set_fields(), s.scene_sets[name]);
  }
  for (const std::string& name : m.tables("controllers")) {
    settings::read(m, "controllers." + name, controller_fields(), s.controllers[name]);
  }
  settings::read(m, "reward", reward_fields(), s.reward);
  s.reward.demonstration.collision = s.reward.training.collision;
  s.reward.demonstration.timeout = s.reward.training.timeout;
}

namespace {

// One "KEY=VALUE" of controllers.NAME.set applied to the field of `fields`
// (under `prefix`) it names; false if no field of them has that key.
template <class S>
bool apply_setting(const std::string& prefix, const settings::Fields<S>& fields, const std::string& key,
                   const std::string& value, S& s, const std::vector<std::string>& shared,
                   const std::function<void(const std::string&)>& fail) {
  for (const settings::Field<S>& f : fields) {
    if (prefix + "." + f.name != key) continue;
    if (std::find(shared.begin(), shared.end(), key) != shared.end()) fail(key + " is every controller's");
    json v = manifest_value(value);
    const Schema& schema = manifest_schema();
    const auto spec = std::find_if(schema.begin(), schema.end(), [&](const KeySpec& k) { return k.path == key; });
    const std::string problem = check_value(*spec, v);
    if (!problem.empty()) fail(key + ": '" + value + "': " + problem);
    f.set(s, v);
    return true;
  }
  return false;
}

// controllers.NAME.set on copies of the train and reward sections.
void read_controller_sets(const Manifest& m, PipelineSettings& s) {
  const std::vector<std::string> shared = {
      settings::key_of("train", train_fields(), &TrainSettings::seeds),
      settings::key_of("train", train_fields(), &TrainSettings::max_steps),
      settings::key_of("train", train_fields(), &TrainSettings::human_modes)};
  for (const auto& [name, c] : s.controllers) {
    TrainSettings& train = s.controller_train[name] = s.train;
    RewardSettings& reward = s.controller_reward[name] = s.reward;
    const std::string set_key = "controllers." + name + "." + kControllerSet;
    const auto fail = [&](const std::string& problem) {
      const ManifestValue& v = m.values().at(set_key);
      throw ManifestError({v.file + ":" + std::to_string(v.line) + ": " + set_key + ": " + problem});
    };
    for (const std::string& entry : c.set) {
      const auto eq = entry.find('=');
      if (eq == std::string::npos) fail("'" + entry + "' is not KEY=VALUE");
      const std::string key = entry.substr(0, eq), value = entry.substr(eq + 1);
      if (!apply_setting("train", train_fields(), key, value, train, shared, fail) &&
          !apply_setting("reward", reward_fields(), key, value, reward, shared, fail)) {
        fail("'" + key + "' is not a key of train or reward");
      }
    }
    reward.demonstration.collision = reward.training.collision;
    reward.demonstration.timeout = reward.training.timeout;
  }
}

}  // namespace

PipelineSettings PipelineSettings::read(const Manifest& m) {
  PipelineSettings s;
  read_general_settings(m, s);
  read_sim_settings(m, s.sim);
  read_datactl_settings(m, s.datactl);
  read_vae_settings(m, s.vae);
  read_predictor_settings(m, s.predictor);
  read_demos_settings(m, s.demos);
  read_train_settings(m, s.train);
  read_eval_settings(m, s.eval);
  read_analysis_settings(m, s.analysis);
  read_personas_settings(m, s.personas);
  read_report_settings(m, s.report);
  read_controller_sets(m, s);
  return s;
}

json reward_params(const world2d::RewardParams& r) {
  return {{"collision", r.collision},
          {"goal", r.goal},
          {"timeout", r.timeout},
          {"demonstration_state_bonus", r.demonstration_state_bonus}};
}

fs::path default_run_folder(const Manifest& m) {
  RunSettings run;
  settings::read(m, "run", run_fields(), run);
  return fs::path("runs") / run.name;
}

void missing_scenes(const Manifest& m, std::vector<std::string>& problems) {
  // Alone, or for the default scene list, planning reports it (scene_ref), at the same line.
  const std::string use_key = settings::key_of("scenes", scenes_fields(), &ScenesSettings::use);
  const std::string dir_key = settings::key_of("scenes", scenes_fields(), &ScenesSettings::dir);
  if (problems.empty() || !m.has(use_key) || !m.has(dir_key)) return;
  if (!m.is_set(use_key)) return;
  ScenesSettings scenes;
  settings::read(m, "scenes", scenes_fields(), scenes);
  // A scenes.dir that failed validation left its default here, which may not exist: its own error says it.
  if (!fs::is_directory(m.dir() / scenes.dir)) return;
  for (const std::string& name : scenes.use) {
    const fs::path file = m.dir() / scene_file(scenes, name);
    if (!fs::is_regular_file(file)) problems.push_back(no_scene_file(m, file));
  }
}

json scene_ref(const Manifest& m, const ScenesSettings& scenes, const std::string& name) {
  const fs::path rel = scene_file(scenes, name);
  const fs::path file = m.dir() / rel;
  if (!fs::is_regular_file(file)) throw ManifestError({no_scene_file(m, file)});
  return {{"name", name}, {"file", rel.lexically_normal().string()}, {"sha256", sha256_file(file)}};
}

fs::path planned_file(const json& ref, const fs::path& manifest_dir) {
  const fs::path file = manifest_dir / ref.at("file").get<std::string>();
  if (sha256_file(file) != ref.at("sha256").get<std::string>()) {
    throw std::runtime_error(file.string() + ": file changed since the job was planned (its hash is in the job key)");
  }
  return file;
}

world2d::Scene load_scene_ref(const json& ref, const fs::path& manifest_dir) {
  return world2d::load_scene(planned_file(ref, manifest_dir).string());
}

DrivenFile drive_demonstration(const json& ref, const fs::path& manifest_dir) {
  DrivenFile d;
  d.file = planned_file(ref, manifest_dir);
  d.demo = demos::load_demonstration(d.file.string());
  d.scene = load_scene_ref(ref.at("scene"), manifest_dir);
  d.driven = demos::drive(d.demo, d.scene);
  demos::check(d.demo, d.driven, d.scene);
  return d;
}

namespace {

// The demonstration files of the named scenarios of an index (none named:
// every scenario); index_key names the manifest key that gave the index,
// use_key the one that named the scenarios, for errors.
json index_refs(const Manifest& m, const ScenesSettings& scenes, const fs::path& index, const std::string& index_key,
                const std::vector<std::string>& wanted, const std::string& use_key) {
  json refs = json::array();
  std::vector<demos::Scenario> scenarios;
  try {
    scenarios = demos::load_index(index.string());
  } catch (const std::exception& e) {
    throw ManifestError({m.file().string() + ": " + index_key + ": " + e.what()});
  }
  for (const std::string& w : wanted) {
    if (std::none_of(scenarios.begin(), scenarios.end(), [&](const auto& s) { return s.name == w; })) {
      const auto& v = m.values().at(use_key);
      throw ManifestError({v.file + ":" + std::to_string(v.line) + ": " + use_key + ": no scenario named '" + w +
                           "' in " + index.string()});
    }
  }
  for (const demos::Scenario& sc : scenarios) {
    if (!wanted.empty() && std::find(wanted.begin(), wanted.end(), sc.name) == wanted.end()) continue;
    for (const std::string& f : sc.files) {
      const fs::path file = index.parent_path() / f;
      refs.push_back({{"file", fs::relative(file, m.dir()).lexically_normal().string()},
                      {"sha256", sha256_file(file)},
                      {"scenario", sc.name},
                      {"scene", scene_ref(m, scenes, sc.scene)}});
    }
  }
  return refs;
}

}  // namespace

json demonstration_refs(const Manifest& m, const ScenesSettings& scenes, const std::vector<std::string>& wanted,
                        const std::string& key) {
  const std::string index_key = settings::key_of("demos", demos_fields(), &DemosSettings::index);
  if (m.get<std::string>(index_key).empty()) return json::array();
  return index_refs(m, scenes, m.path(index_key), index_key, wanted, key);
}

fs::path persona_index(const Manifest& m, const std::string& persona) {
  return m.path(settings::key_of("personas", personas_fields(), &PersonasSettings::dir)) / persona / "index.toml";
}

json persona_refs(const Manifest& m, const PipelineSettings& s, const std::string& persona, const std::string& key) {
  const std::string use_key = settings::key_of("demos", demos_fields(), &DemosSettings::use);
  if (persona == kPaperPersona) return demonstration_refs(m, s.scenes, s.demos.use, use_key);
  const fs::path index = persona_index(m, persona);
  if (!fs::is_regular_file(index)) {
    const auto& v = m.values().at(key);
    throw ManifestError({v.file + ":" + std::to_string(v.line) + ": " + key + ": no persona '" + persona + "' (" +
                         index.string() + " is missing)"});
  }
  return index_refs(m, s.scenes, index, key, s.demos.use, use_key);
}

namespace {

// scenes.use's scenes followed by the set's, each checked: a set adds scenes,
// so one of scenes.use, or a missing file, is an error at the set's list.
json scene_set_refs(const Planner& p, const std::string& set, const json& base) {
  const ScenesSettings& scenes = p.s.scene_sets.at(set);
  const std::string key = p.scene_list_key(set);
  json refs = base;
  for (const std::string& name : scenes.use) {
    if (std::find(p.scenes.begin(), p.scenes.end(), name) != p.scenes.end()) {
      throw p.error_at(key, "'" + name + "' is in scenes.use already: a scene set adds scenes to it");
    }
    const fs::path file = p.m.dir() / scene_file(scenes, name);
    if (!fs::is_regular_file(file)) throw p.error_at(key, "no scene file " + file.lexically_normal().string());
    refs.push_back(scene_ref(p.m, scenes, name));
  }
  return refs;
}

}  // namespace

Planner::Planner(const Manifest& manifest, Graph& graph, const ControllerFocus* focus_on)
    : m(manifest),
      s(PipelineSettings::read(manifest)),
      g(graph),
      seed(s.run.seed),
      scenes(s.scenes.use),
      controllers(m.tables("controllers")),
      sim_fov(s.sim.camera_hfov_deg),
      sources({{sim_fov, ""}}),
      scene_refs(json::array()),
      focus(focus_on) {
  if (focus) {
    // Manifest order, as in the whole plan.
    const std::string trained = trained_as(focus->controller);
    std::erase_if(controllers, [&](const std::string& c) { return c != focus->controller && c != trained; });
  }
  for (const std::string& scene : scenes) scene_refs.push_back(scene_ref(m, s.scenes, scene));
  training_scene_refs[""] = scene_refs;
  for (const std::string& name : controllers) {
    const std::string& set = controller(name).extra_scenes;
    if (!set.empty() && !s.scene_sets.count(set)) {
      throw error_at(settings::key_of("controllers." + name, controller_fields(), &ControllerSettings::extra_scenes),
                     "no scene set '" + set + "' (a table [scene_sets." + set + "])");
    }
    if (!training_scene_refs.count(set)) training_scene_refs[set] = scene_set_refs(*this, set, scene_refs);
    if (std::find(sources.begin(), sources.end(), own_source(name)) == sources.end()) sources.push_back(own_source(name));
  }
}

const ControllerSettings& Planner::controller(const std::string& name) const { return s.controllers.at(name); }

DataSource Planner::own_source(const std::string& name) const { return {own_fov(name), controller(name).extra_scenes}; }

const json& Planner::scene_refs_of(const DataSource& source) const { return training_scene_refs.at(source.scene_set); }

std::string Planner::scene_list_key(const std::string& set) const {
  if (set.empty()) return settings::key_of("scenes", scenes_fields(), &ScenesSettings::use);
  return settings::key_of("scene_sets." + set, scene_set_fields(), &ScenesSettings::use);
}

double Planner::own_fov(const std::string& name) const {
  const double f = controller(name).camera_hfov_deg;
  return f > 0 ? f : sim_fov;
}

bool Planner::predicts(const std::string& name) const { return controller(name).predictor; }

std::string Planner::trained_as(const std::string& name) const {
  const std::string& trained = controller(name).train_as;
  return trained.empty() ? name : trained;
}

std::vector<std::string> Planner::state_inputs(const std::string& trained) const {
  std::vector<std::string> inputs = {vae_jobs.at(own_source(trained))};
  if (predicts(trained)) inputs.push_back(predictor_jobs.at(own_source(trained)));
  return inputs;
}

json Planner::state_params(const std::string& trained) const {
  const ControllerSettings& c = controller(trained);
  json p = {{"goal_distance", c.goal_distance}, {"latent", s.vae.config.latent}};
  // Only when set, so that the S-VAE state's job keys stay as they were.
  if (c.predictor) p["predictor"] = true;
  if (c.memory_lag_steps > 0) p[kMemoryLagSteps] = c.memory_lag_steps;
  if (c.time_left) p[kTimeBudgetSteps] = s.train.max_steps;
  if (c.obstacle_memory_steps > 0) p[kObstacleMemorySteps] = c.obstacle_memory_steps;
  return p;
}

json Planner::nav_params(const std::string& name, const std::string& trained, uint64_t job_seed) const {
  json p = {{"seed", job_seed},
            {"controller", trained},
            {"scenes", scene_refs_of(own_source(trained))},
            {"human_detection", controller(name).human_detection},
            {"camera_hfov_deg", own_fov(trained)},
            {"max_steps", s.train.max_steps},
            {"reward", reward_params(s.controller_reward.at(trained).training)}};
  p.update(state_params(trained));
  // Only for another persona than the paper's, so that the other keys stay as they were.
  if (persona_of(trained) != kPaperPersona) p["persona"] = persona_of(trained);
  // Likewise; the analysis tells such a controller's evaluations apart by it.
  const std::string& set = controller(trained).extra_scenes;
  if (!set.empty()) p[kExtraScenes] = set;
  return p;
}

std::string Planner::demos_job(const std::string& controller) const {
  const double fov = own_fov(controller);
  const ControllerSettings& c = this->controller(controller);
  std::string name = std::string("demos/") + (c.goal_distance ? "with_goal_distance" : "without_goal_distance");
  if (fov != sim_fov) name += "/" + job_names::fov_tag(fov);
  if (predicts(controller)) name += "/predicted_pose";
  if (c.memory_lag_steps > 0) name += "/memory_lag_" + std::to_string(c.memory_lag_steps);
  if (c.time_left) name += "/time_left";
  if (c.obstacle_memory_steps > 0) name += "/obstacle_memory_" + std::to_string(c.obstacle_memory_steps);
  if (persona_of(controller) != kPaperPersona) name += "/persona_" + persona_of(controller);
  if (!c.extra_scenes.empty()) name += "/" + job_names::scene_set_tag(c.extra_scenes);
  // A demonstration reward of its own (controllers.NAME.set): named by its
  // terms' hash, so that controllers setting the same values share the buffer.
  const json reward = reward_params(s.controller_reward.at(controller).demonstration);
  if (reward != reward_params(s.reward.demonstration)) {
    name += "/reward_" + common::Sha256().update(reward.dump()).hex_digest().substr(0, 8);
  }
  return name;
}

std::string Planner::persona_of(const std::string& controller) const {
  const std::string& persona = this->controller(controller).persona;
  return persona.empty() ? kPaperPersona : persona;
}

const json& Planner::demo_files_of(const std::string& controller) const {
  return persona_files.at(persona_of(controller));
}

json claims_file_ref(const Planner& p, const std::string& key) {
  const fs::path file = p.m.path(key);
  if (!fs::is_regular_file(file)) {
    const std::string problem = "no claims file " + file.string();
    // Left at its default, the key has no line of the manifest to point at.
    if (!p.m.is_set(key)) throw ManifestError({p.m.file().string() + ": " + key + ": " + problem});
    throw p.error_at(key, problem);
  }
  try {
    claims::load_claims(file.string());
  } catch (const claims::ClaimsError& e) {
    throw ManifestError(e.errors());
  }
  return {{"file", fs::relative(file, p.m.dir()).lexically_normal().string()}, {"sha256", sha256_file(file)}};
}

ManifestError Planner::error_at(const std::string& key, const std::string& problem) const {
  const auto& v = m.values().at(key);
  return ManifestError({v.file + ":" + std::to_string(v.line) + ": " + key + ": " + problem});
}

namespace {

// Where a persona's demonstration differs from the paper's of the same name
// in what the person and the room do (start, goal, human), or "": a persona
// changes what the robot does only (its path, speed and start delay, which
// the evaluation episodes do not take), so that every column of the matrix
// is measured on the same episodes.
std::string situation_difference(const demos::Demonstration& persona, const demos::Demonstration& paper) {
  auto same = [](world2d::Vec2 a, world2d::Vec2 b) { return a.x == b.x && a.y == b.y; };
  if (persona.scene != paper.scene) return "scene";
  if (!same(persona.path.points().front(), paper.path.points().front())) return "start (robot.path's first point)";
  if (!same(persona.path.points().back(), paper.path.points().back())) return "goal (robot.path's last point)";
  if (persona.static_human.has_value() != paper.static_human.has_value()) return "kind of human";
  if (persona.static_human && !same(*persona.static_human, *paper.static_human)) return "human.position";
  if (persona.human) {
    const auto &a = persona.human->points(), &b = paper.human->points();
    const bool equal = a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](const auto& x, const auto& y) {
                         return x.t_s == y.t_s && x.x == y.x && x.y == y.y;
                       });
    if (!equal) return "human.trajectory";
  }
  return "";
}

// The obstacles a persona's index names per scenario, centred in its scene;
// two personas naming different ones for a scenario are an error.
void add_obstacles(Planner& p, const std::string& persona, const std::string& key) {
  if (persona == kPaperPersona) return;
  for (const demos::Scenario& sc : demos::load_index(persona_index(p.m, persona).string())) {
    if (sc.obstacle.empty()) continue;
    if (!p.s.demos.use.empty() && std::find(p.s.demos.use.begin(), p.s.demos.use.end(), sc.name) == p.s.demos.use.end()) continue;
    json& named = p.scenario_obstacles[sc.name];
    if (!named.is_null() && named.at("name") != sc.obstacle) {
      throw p.error_at(key, "persona '" + persona + "' names obstacle '" + sc.obstacle + "' for scenario " + sc.name +
                                ", another persona '" + named.at("name").get<std::string>() + "'");
    }
    const world2d::Scene scene = world2d::load_scene((p.m.dir() / scene_file(p.s.scenes, sc.scene)).string());
    const world2d::Vec2 c = personas::furniture_centre(scene, sc.obstacle);
    named = {{"name", sc.obstacle}, {"centre", {c.x, c.y}}};
  }
}

// Each persona named by a controller or by personas.compare, its files
// checked against the paper's situations before anything runs.
void add_personas(Planner& p) {
  std::vector<std::pair<std::string, std::string>> named;  // persona, the key naming it
  for (const std::string& c : p.controllers) {
    named.push_back({p.persona_of(c), settings::key_of("controllers." + c, controller_fields(), &ControllerSettings::persona)});
  }
  for (const std::string& c : p.s.personas.compare) {
    named.push_back({c, settings::key_of("personas", personas_fields(), &PersonasSettings::compare)});
  }
  std::map<std::pair<std::string, std::string>, fs::path> paper;  // (scenario, file name) -> file
  for (const json& d : p.demo_files) {
    const fs::path f = d.at("file").get<std::string>();
    paper[{d.at("scenario").get<std::string>(), f.filename().string()}] = p.m.dir() / f;
  }
  for (const auto& [persona, key] : named) {
    if (p.persona_files.count(persona)) continue;
    json refs = persona_refs(p.m, p.s, persona, key);
    for (const json& d : refs) {
      const fs::path file = p.m.dir() / d.at("file").get<std::string>();
      const auto twin = paper.find({d.at("scenario").get<std::string>(), file.filename().string()});
      if (twin == paper.end()) {
        throw ManifestError({file.string() + ": persona '" + persona + "' has no paper demonstration of this name in "
                             "scenario " + d.at("scenario").get<std::string>() + " (demos.index)"});
      }
      const std::string differs = situation_difference(demos::load_demonstration(file.string()),
                                                       demos::load_demonstration(twin->second.string()));
      if (!differs.empty()) {
        throw ManifestError({file.string() + ": persona '" + persona + "': its " + differs + " differs from " +
                             twin->second.string() + "'s; a persona may change the robot's path only"});
      }
    }
    p.persona_files[persona] = std::move(refs);
    add_obstacles(p, persona, key);
  }
}

void plan_stages(Planner& p) {
  const Manifest& m = p.m;
  // The stages of one data source (datactl, sim, vae, predictor), source by source.
  for (const DataSource& source : p.sources) {
    for (const PipelineStage& stage : pipeline_stages()) {
      if (stage.plan_per_camera) stage.plan_per_camera(p, source);
    }
  }
  p.demo_files = demonstration_refs(m, p.s.scenes, p.s.demos.use,
                                    settings::key_of("demos", demos_fields(), &DemosSettings::use));
  // Every demonstration's scene must be one the run loads.
  for (const json& d : p.demo_files) {
    const std::string scene = d.at("scene").at("name").get<std::string>();
    if (std::find(p.scenes.begin(), p.scenes.end(), scene) == p.scenes.end()) {
      throw ManifestError({m.file().string() + ": " + settings::key_of("scenes", scenes_fields(), &ScenesSettings::use) +
                           ": the demonstration " + d.at("file").get<std::string>() + " is in scene '" + scene +
                           "', which scenes.use does not list"});
    }
  }
  p.persona_files[kPaperPersona] = p.demo_files;
  add_personas(p);
  // The stages over every camera (demos, train, eval, analysis, personas).
  for (const PipelineStage& stage : pipeline_stages()) {
    if (stage.plan) stage.plan(p);
  }
}

}  // namespace

Graph plan(const Manifest& m) {
  Graph g(stage_versions(stage_table()));
  Planner p(m, g);
  plan_stages(p);
  return g;
}

Graph plan_controller(const Manifest& m, const ControllerFocus& focus, std::vector<std::string>& analyses) {
  Graph planned(stage_versions(stage_table()));
  Planner p(m, planned, &focus);
  plan_stages(p);
  analyses = p.seed_analyses;
  return planned.needed_by(analyses);
}

}  // namespace runner
