// From a manifest to its job graph: which stage instances exist and what
// each reads. The parameters given to a job are everything that can change its
// result (file contents enter by their hash), and nothing else.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "demos/demos.h"
#include "engine/graph.h"
#include "engine/manifest.h"
#include "pipeline/pipeline.h"
#include "stage_settings.h"
#include "world2d/world2d.h"

namespace runner {

// runner tune's view of a manifest: one controller's training and
// evaluations per seed with everything they read, its scenario evaluations on
// other scenarios than the report's, and one analysis per seed.
struct ControllerFocus {
  std::string controller;
  nlohmann::json scenario_demos;  // as demonstration_refs gives them; empty: no scenario evaluation
};

// Where a controller's data controller, sim datasets, VAE and predictor come
// from: one camera in one list of scenes, scenes.use alone (scene_set "") or
// scenes.use plus a scene set (controllers.NAME.extra_scenes). The sources of
// sim.camera_hfov_deg and scenes.use keep the plain job names.
struct DataSource {
  double fov;
  std::string scene_set;
  auto operator<=>(const DataSource&) const = default;
};

// What the stage planners share while a manifest becomes its graph: the
// manifest and its settings, the graph so far, and the jobs a later stage
// reads. Each stage's planner (plan_* in its stages/*.cpp, registered in
// table.cpp) adds its jobs.
struct Planner {
  Planner(const Manifest& manifest, Graph& graph, const ControllerFocus* focus = nullptr);

  const Manifest& m;
  const PipelineSettings s;  // read once
  Graph& g;
  int64_t seed;
  std::vector<std::string> scenes, controllers;
  // Every field of view and scene list a controller needs has its own sim
  // datasets and VAE (VAE-FOV-120; extra_scenes).
  double sim_fov;
  std::vector<DataSource> sources;
  nlohmann::json scene_refs;  // every scene of scenes.use, as scene_ref gives it
  // Per scene set: scene_refs followed by the set's scenes (set "": scene_refs).
  std::map<std::string, nlohmann::json> training_scene_refs;
  nlohmann::json demo_files;  // the demonstrations of demos.use (demonstration_refs)
  // Every persona a controller learns from or the matrix compares, with its
  // files of demos.use (persona_refs); "paper" is demo_files.
  std::map<std::string, nlohmann::json> persona_files;
  // The scenarios whose persona indexes name an obstacle: {scenario: {name, centre: [x, y]}}.
  nlohmann::json scenario_obstacles = nlohmann::json::object();
  std::map<DataSource, std::vector<std::string>> sim_jobs;
  std::map<DataSource, std::string> datactl_jobs, vae_jobs, predictor_jobs;
  // With a focus, `controllers` holds the focused one and the one it is
  // trained as; eval plans the focused one only, analysis one job per seed.
  const ControllerFocus* focus;
  std::vector<std::string> seed_analyses;

  const ControllerSettings& controller(const std::string& name) const;
  double own_fov(const std::string& controller) const;
  DataSource own_source(const std::string& controller) const;
  // The scenes a source's jobs and the trainings on it read, as scene_ref gives them.
  const nlohmann::json& scene_refs_of(const DataSource& source) const;
  // The manifest key that lists a scene set's scenes (set "": scenes.use), for errors.
  std::string scene_list_key(const std::string& scene_set) const;
  bool predicts(const std::string& controller) const;  // S-LSTM (LSTM-HP)
  // The controller whose training it evaluates (train_as), else itself.
  std::string trained_as(const std::string& controller) const;
  // The inputs that make a controller's state: its VAE, for S-LSTM the predictor.
  std::vector<std::string> state_inputs(const std::string& trained) const;
  // The state space's parameters (d_G, latent size, S-LSTM, memory), which
  // train, eval and demos jobs share; state_spec_from_params reads them back.
  nlohmann::json state_params(const std::string& trained) const;
  // The parameters train and eval jobs share.
  nlohmann::json nav_params(const std::string& name, const std::string& trained, uint64_t job_seed) const;
  // The demonstration buffer's name for a controller's state space and persona.
  std::string demos_job(const std::string& controller) const;
  // The persona a controller learns from ("paper" unless it names one), and its files.
  std::string persona_of(const std::string& controller) const;
  const nlohmann::json& demo_files_of(const std::string& controller) const;
  // A ManifestError at the place where `key` was set.
  ManifestError error_at(const std::string& key, const std::string& problem) const;
};

// A stage kind with its keys and its planner: plan_per_camera is called once
// per data source (datactl, sim, vae, predictor), plan once (the others);
// any of the three may be null.
struct PipelineStage {
  StageKind kind;
  void (*keys)(Schema& schema);  // appends the stage's manifest keys
  void (*plan_per_camera)(Planner& planner, const DataSource& source);
  void (*plan)(Planner& planner);
};

// The graph of a focus: what plan() gives for its controller, with the
// scenario evaluations on the focus' scenarios and an analysis per seed
// (`analyses`, in seed order), without the jobs none of them reads.
Graph plan_controller(const Manifest& manifest, const ControllerFocus& focus, std::vector<std::string>& analyses);

// Every stage in planning order (table.cpp).
const std::vector<PipelineStage>& pipeline_stages();

// A scene as a job parameter: {name, file (relative to the manifest), sha256}.
nlohmann::json scene_ref(const Manifest& manifest, const ScenesSettings& scenes, const std::string& name);

// The demonstration files of the named scenarios of demos.index (none named:
// every scenario), each as {file, sha256, scenario, scene}, what demos and
// eval jobs take; `key` is the manifest key that named them, for errors.
// Empty when demos.index is.
nlohmann::json demonstration_refs(const Manifest& manifest, const ScenesSettings& scenes,
                                  const std::vector<std::string>& scenarios,
                                  const std::string& key);

// The files of a persona as demonstration_refs gives them: "paper" is
// demos.index, another personas.dir/PERSONA/index.toml, with demos.use's
// scenarios; `key` is the manifest key that named the persona, for errors.
nlohmann::json persona_refs(const Manifest& manifest, const PipelineSettings& settings, const std::string& persona,
                            const std::string& key);
// A persona's index other than "paper"'s: personas.dir/PERSONA/index.toml.
std::filesystem::path persona_index(const Manifest& manifest, const std::string& persona);

// The claims file a manifest key names, as a job parameter {file, sha256},
// checked when the run is planned: a malformed file fails before any job runs.
nlohmann::json claims_file_ref(const Planner& planner, const std::string& key);

// The file a job parameter names as {file, sha256} (relative to
// manifest_dir), after checking that it did not change since planning.
std::filesystem::path planned_file(const nlohmann::json& ref, const std::filesystem::path& manifest_dir);

// Loads a scene named in job parameters as {name, file, sha256}, the file
// relative to manifest_dir; throws if the file changed since planning.
world2d::Scene load_scene_ref(const nlohmann::json& ref, const std::filesystem::path& manifest_dir);

// Manifest::Check: every scenes.use name without its file in scenes.dir, at
// the line of scenes.use, added to the manifest's other problems (when there
// are none, plan() reports it the same way).
void missing_scenes(const Manifest& m, std::vector<std::string>& problems);

// A planned demonstration ({file, sha256, scene}) loaded, driven through its
// scene with its analytic commands and checked (demos::check): what the demos
// stage learns from, and what check_job_inputs() tries before a run starts.
// Throws "FILE: t=T s (step K): problem".
struct DrivenFile {
  std::filesystem::path file;
  demos::Demonstration demo;
  world2d::Scene scene;
  demos::DrivenDemonstration driven;
};
DrivenFile drive_demonstration(const nlohmann::json& ref, const std::filesystem::path& manifest_dir);

}  // namespace runner
