// The pipeline's typed settings: one struct per manifest section, built once
// from the manifest (PipelineSettings::read) before any stage plans. Each
// struct's key table (name, member, meaning, range: settings.h) lives beside
// the stage that owns it, in stages/*.cpp (run, scenes, controllers, reward:
// plan.cpp); the defaults are the members' initializers here, or the library
// configurations they hold (learn::Td3Config, learn::VaeConfig,
// learn::PredictorConfig, world2d::RewardParams).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "engine/manifest.h"
#include "learn/predictor.h"
#include "learn/td3.h"
#include "learn/vae.h"
#include "raycast/raycast.h"
#include "settings.h"
#include "validation.h"
#include "world2d/world2d.h"

namespace runner {

struct RunSettings {  // run.*
  std::string name = "run";
  int64_t seed = 1;
};

struct ScenesSettings {  // scenes.*
  std::string dir = "scenes";
  std::vector<std::string> use{"living_room"};
};

struct ControllerSettings {  // controllers.NAME.*
  bool demonstrations = true;
  bool goal_distance = true;
  bool human_detection = true;
  double camera_hfov_deg = 0.0;  // 0: sim.camera_hfov_deg
  bool predictor = false;
  int memory_lag_steps = 0;
  bool time_left = false;
  int obstacle_memory_steps = 0;
  std::string train_as;
  std::string persona;  // learns from personas.dir/PERSONA/index.toml; empty: demos.index (persona "paper")
  std::string extra_scenes;  // trains on scenes.use plus scene_sets.NAME (issue 37); empty: scenes.use alone
  std::vector<std::string> set;  // "KEY=VALUE" of train.* and reward.* for this controller alone (issue 39)
};
inline constexpr const char* kControllerSet = "set";

// The controller key naming a scene set, also the job parameter of its trainings and evaluations.
inline constexpr const char* kExtraScenes = "extra_scenes";

struct RewardSettings {  // reward.*: collision and timeout are both sets' (paper Sec. III-D)
  world2d::RewardParams training = world2d::RewardParams::training();
  world2d::RewardParams demonstration = world2d::RewardParams::demonstration();
};
// The reward terms as job parameters ({collision, goal, timeout, demonstration_state_bonus}).
nlohmann::json reward_params(const world2d::RewardParams& reward);

struct SimSettings {  // sim.*
  int episodes = 0;
  std::string controller = "scripted";
  std::vector<int> human_modes{1, 2, 3, 4};
  int max_steps = world2d::kMaxEpisodeSteps;
  double camera_hfov_deg = raycast::CameraSpec{}.hfov_deg;
  int depth_every = 1;
  int dataset_every = 0;
};

// The training loop's settings, train.*'s and (with its own defaults) datactl.*'s.
struct TrainLoop {
  int steps = 1000;
  int warmup_steps = 5000;
  int scene_change_every = 50;
  // The diagnosis' knobs (docs/diagnosis.md), absent from job parameters at
  // their defaults so that the job keys stay as they were.
  int updates_per_step = 1;        // the replay ratio: TD3 updates per environment step
  bool timeout_bootstrap = false;  // a timeout's target bootstraps from the next state (not terminal)
  double progress_reward = 0.0;    // shaping per metre closer to the goal (not the paper's)
  int hindsight_goals = 0;         // relabelled copies of each transition (not the paper's)
};
// The loop's job parameters (steps, warmup_steps, ...), and the agent's (td3 = {hidden, lr_actor, ...}).
const settings::Fields<TrainLoop>& train_loop_params();
const settings::Fields<learn::Td3Config>& td3_params();

struct DatactlSettings {  // datactl.*
  DatactlSettings();
  TrainLoop loop;
  int max_steps = world2d::kMaxEpisodeSteps;
  int bins = 16;
  double progress_reward = 5.0;
  // Its own terminal rewards, not reward.*: the data controller only drives
  // the sim datasets, so a search over the navigation controller's reward
  // (runner tune) leaves datactl, sim and vae as they are.
  world2d::RewardParams reward = world2d::RewardParams::training();
  learn::Td3Config td3;  // plain TD3: no BC loss, no demonstration batch
};

struct VaeSettings {  // vae.*
  int steps = 0;
  int batch = 32;
  learn::VaeConfig config;  // lr, beta, latent, the depth input
  double dropout = 0.05;
};

struct PredictorSettings {  // predictor.*
  int steps = 0;
  int batch = 64;
  learn::PredictorConfig config;  // lr, history, hidden, layers, pose_hidden, pose_weight (latent: vae.latent)
  double validation = 0.2;
};

struct DemosSettings {  // demos.*
  std::string index;
  std::vector<std::string> use;
};

struct TrainSettings {  // train.*
  TrainLoop loop;
  int seeds = 1;
  std::vector<int> human_modes{1, 2, 3, 4};
  int max_steps = world2d::kMaxEpisodeSteps;
  learn::Td3Config td3;
  ValidationSpec validation;  // every_steps = train.eval_every
};

struct EvalSettings {  // eval.*
  int episodes = 0;
  std::vector<int> human_modes{1, 2, 3, 4};
  int episodes_per_demo = 0;
  std::vector<std::string> ablations;
  std::vector<std::string> ablation_controllers{"VAE-HA"};
  std::vector<std::string> scenes;  // held out: random-mode evaluation only (issue 37)
  std::string scenes_dir;           // their folder; empty: scenes.dir
  std::vector<std::string> scenes_controllers;  // who is evaluated there; empty: every controller
  int64_t seed = -1;  // master seed of the episodes; -1: run.seed (a search's own episodes: runner tune)
};

struct AnalysisSettings {  // analysis.*
  std::string claims = "claims/paper.toml";
};

// The cross-evaluation of issue 33: controllers trained on different
// persons' demonstrations, each measured against every person's.
struct PersonasSettings {  // personas.*
  std::string dir = "demonstrations/personas";
  std::vector<std::string> compare;      // the matrix's columns; empty: no cross-evaluation
  std::vector<std::string> controllers;  // its rows
  std::string claims;                    // decided on the matrix; empty: none
};
// What the report shows besides the run's own results.
struct ReportSettings {  // report.*
  std::string search_page;  // a runner tune page, relative to the manifest; empty: RUN/tune/index.html if there
};

// The persona every controller learns from when it names none: demos.index.
inline constexpr const char* kPaperPersona = "paper";

// Every section, read once from a validated manifest.
struct PipelineSettings {
  RunSettings run;
  ScenesSettings scenes;
  std::map<std::string, ScenesSettings> scene_sets;  // scene_sets.NAME.*: more training scenes for some controllers
  std::map<std::string, ControllerSettings> controllers;
  RewardSettings reward;
  SimSettings sim;
  DatactlSettings datactl;
  VaeSettings vae;
  PredictorSettings predictor;
  DemosSettings demos;
  TrainSettings train;
  EvalSettings eval;
  AnalysisSettings analysis;
  PersonasSettings personas;
  ReportSettings report;
  // Per controller: train and reward with its controllers.NAME.set applied
  // (the sections above where it sets nothing).
  std::map<std::string, TrainSettings> controller_train;
  std::map<std::string, RewardSettings> controller_reward;
  static PipelineSettings read(const Manifest& manifest);
};

// Each section's reader and key table, in its stage's file (plan.cpp for the first four).
void read_general_settings(const Manifest& m, PipelineSettings& s);
void general_keys(Schema& schema);
void read_sim_settings(const Manifest& m, SimSettings& s);
void sim_keys(Schema& schema);
void read_datactl_settings(const Manifest& m, DatactlSettings& s);
void datactl_keys(Schema& schema);
void read_vae_settings(const Manifest& m, VaeSettings& s);
void vae_keys(Schema& schema);
void read_predictor_settings(const Manifest& m, PredictorSettings& s);
void predictor_keys(Schema& schema);
void read_demos_settings(const Manifest& m, DemosSettings& s);
void demos_keys(Schema& schema);
void read_train_settings(const Manifest& m, TrainSettings& s);
void train_keys(Schema& schema);
void read_eval_settings(const Manifest& m, EvalSettings& s);
void eval_keys(Schema& schema);
void read_analysis_settings(const Manifest& m, AnalysisSettings& s);
void analysis_keys(Schema& schema);
void read_personas_settings(const Manifest& m, PersonasSettings& s);
void personas_keys(Schema& schema);
void tune_keys(Schema& schema);  // tune.cpp
void read_report_settings(const Manifest& m, ReportSettings& s);  // report.cpp
void report_keys(Schema& schema);

// The key tables other files name keys from (settings::key_of).
const settings::Fields<ControllerSettings>& controller_fields();  // under "controllers.NAME"
const settings::Fields<RewardSettings>& reward_fields();          // under "reward"
const settings::Fields<DemosSettings>& demos_fields();            // under "demos"
const settings::Fields<TrainSettings>& train_fields();            // under "train"
const settings::Fields<PersonasSettings>& personas_fields();      // under "personas"

}  // namespace runner
