// Learned navigation controllers: the `train` stage (TD3, with behaviour
// cloning when demonstrations are given) and the `eval` stage (fixed policy
// episodes). Both roll episodes through rollout(), log them to MCAP, and can
// re-create any episode alone for replay.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/rng.h"
#include "learn/td3.h"
#include "learn/vae.h"
#include "navstate.h"
#include "pipeline/policy.h"
#include "rollout.h"
#include "stage_settings.h"
#include "validation.h"
#include "engine/stage.h"

namespace demos {
struct Demonstration;
}

namespace runner {

// What the train and eval stages share: the scenes, the camera, the state.
struct NavSpec {
  std::vector<world2d::Scene> scenes;
  std::vector<int> human_modes;
  uint64_t seed = 1;
  std::string controller;  // e.g. "VAE-HA"
  StateSpec state;
  double camera_hfov_deg = 87.0;
  int max_steps = world2d::kMaxEpisodeSteps;
  world2d::RewardParams reward = world2d::RewardParams::training();
};

// The state space of a train, eval or demos job's parameters
// (Planner::state_params); human detection is the evaluation's, not read here.
StateSpec state_spec_from_params(const nlohmann::json& p);

// The reward terms of job parameters ({collision, goal, timeout, demonstration_state_bonus}).
world2d::RewardParams reward_from_params(const nlohmann::json& reward);

// Training episode k: which scene (changing every `scene_change_every`
// episodes), which human mode, and its random stream.
struct PlannedEpisode {
  int scene = 0;
  int human_mode = 1;
  uint64_t key = 0;
  int demo = -1;  // mode 5 in training: the index into TrainSpec::replay_demos
};

// A demonstration scenario evaluated as the paper's Fig. 5 and 8 do: the
// demonstration's goal and human (static, or replaying the demonstrated
// walk), the start taken from the demonstration and randomized around it.
// Training episodes of human mode 5 are built the same way.
struct ScenarioDemo {
  std::string scenario;
  std::string file;    // relative to the manifest, as planned
  int scene = 0;       // index into NavSpec::scenes
  world2d::EpisodeSpec spec;  // from demos::episode_spec, the nav reward
  std::vector<world2d::Vec2> drawn_path;  // the demonstrated preference
  std::vector<world2d::Vec2> human_path;  // one point: static
};

// The scenario of a demonstration file in `nav`'s scenes (the scene of the
// demonstration's name; else scene 0); `planned_name` is the file as the plan
// names it, which keys the scenario's episodes (eval_episode_spec).
ScenarioDemo scenario_demo(const std::filesystem::path& file, const std::string& planned_name,
                           const std::string& scenario, const NavSpec& nav);

// A train job's settings: the loop's (TrainLoop: steps, warm-up, the
// diagnosis' knobs) and the agent's, read from its parameters through the
// same tables that wrote them (stages/train.cpp).
struct TrainSpec : TrainLoop {
  NavSpec nav;
  learn::Td3Config td3;
  // Mode 5 (paper Sec. IV-C: the human moves according to recorded
  // demonstrations): the episode takes a demonstration's scene, goal, human
  // and a start randomized around its start.
  std::vector<ScenarioDemo> replay_demos;
  ValidationSpec validation;
};
TrainSpec train_spec_from_params(const nlohmann::json& params, const std::filesystem::path& manifest_dir);
PlannedEpisode train_episode(const TrainSpec& spec, int k);
world2d::EpisodeSpec train_episode_spec(const TrainSpec& spec, const PlannedEpisode& e);

struct EvalSpec {
  NavSpec nav;
  // Paper Fig. 8 D-H on the scenario episodes: "opposite_human" (the human
  // walks from the goal towards the start on A*, mode 1), "no_human",
  // "no_furniture", "no_human_no_furniture"; empty: the scenario as demonstrated.
  std::string ablation;
  int episodes = 10;  // per scene and human mode (random episodes)
  std::vector<ScenarioDemo> demos;  // when set, scenario episodes instead
  int episodes_per_demo = 0;
};
EvalSpec eval_spec_from_params(const nlohmann::json& params, const std::filesystem::path& manifest_dir);
// Evaluation episode k: scenes x modes x episodes in that order. The stream
// depends on (seed, scene, mode, index) only, so every controller meets the
// same starts, goals and humans.
PlannedEpisode eval_episode(const EvalSpec& spec, int k);
int eval_episode_count(const EvalSpec& spec);
// The episode spec of evaluation episode k (random or scenario episode).
world2d::EpisodeSpec eval_episode_spec(const EvalSpec& spec, int k, PlannedEpisode& planned);

world2d::EpisodeSpec episode_spec(const NavSpec& nav, const PlannedEpisode& e);
// A start around a demonstration's start, clear of obstacles (key: the episode's stream).
world2d::Pose2 jittered_start(const world2d::Scene& scene, const world2d::Pose2& demo_start, uint64_t key);
raycast::CameraSpec camera_spec(const NavSpec& nav);

// A deterministic policy from an actor checkpoint and the state's models
// (the predictor only for S-LSTM); it follows the episode it is called in.
Controller policy_controller(learn::Td3Agent& agent, learn::BetaVae& vae, const StateSpec& state,
                             const learn::Predictor* predictor);

// The random stream of demonstration file's replay (nothing is sampled; fixed for replay).
uint64_t demonstration_key(const std::filesystem::path& file);
// The episode a demos job replays a demonstration in (its max_steps and demonstration reward).
world2d::EpisodeSpec demonstration_episode_spec(const demos::Demonstration& demo, const nlohmann::json& params);
void write_demo_buffer(const std::filesystem::path& path, const DemoBuffer& buffer);
// The demonstration buffer into the agent's, as n-step transitions
// (train.n_step): a window runs on while the next transition starts where
// the last one ended, and ends at a done one.
void add_demo_buffer(learn::Td3Agent& agent, const DemoBuffer& demos, int n_step, double gamma);

void run_train_stage(StageContext& ctx);
// The train stage's loop for any state: warm-up, exploration, `updates_per_step`
// updates a step; writes agent.ckpt, training.csv, episodes.csv, episodes.mcap
// and, with validation, validation.csv.
// `shaping` (optional) adds to the reward the agent learns from, after the
// step (the episode is past it); logs and returns keep the world's reward.
// `state_of(obs, last_action, episode_start)`: the state of an observation,
// given the command that led to it; episode_start on an episode's first.
using StateFunction = std::function<std::vector<float>(const Observation&, const world2d::Action&, bool)>;
using RewardShaping = std::function<double(const StepRecord&, const world2d::Episode&)>;
// Rewrites the goal's part of a state: what hindsight relabelling needs.
using GoalWriter = std::function<void(const world2d::Polar&, std::span<float>)>;
void train_agent(StageContext& ctx, const TrainSpec& spec, learn::Td3Agent& agent, const StateFunction& state_of,
                 const RewardShaping& shaping = {}, const GoalWriter& write_goal = {});

// One step of a training episode as it was learned from, kept until the
// episode ends for hindsight relabelling: the transition and the robot's pose
// before and after it.
struct LearnedStep {
  std::vector<float> state, action, next_state;
  float reward = 0;
  bool done = false;
  world2d::Pose2 pose, next_pose;
  world2d::Termination termination = world2d::Termination::none;
  int steps = 1;  // environment steps from state to next_state (learn::Transition::steps)
};

// n-step returns, train.n_step (not in the paper; docs/diagnosis.md): the
// transition from step t of an episode's steps spans the next n steps, or
// fewer where the episode ends first: its reward is their discounted sum,
// its next state, done and termination the last one's. n = 1 is steps[t].
LearnedStep n_step_transition(const std::vector<LearnedStep>& steps, size_t t, int n, double gamma);

// Hindsight experience replay (Andrychowicz et al. 2017, the "future"
// strategy), train.hindsight_goals: each step of an episode learned again,
// goals_per_step times, as if the goal had been where the robot stood after
// the same or a later step of that episode, so that the critic sees goals
// reached even in episodes that reached none. The reward stays the sparse one
// of the episode spec: the collision penalty where the step collided, else
// the goal reward where the relabelled goal is reached (then terminal), else
// zero; a timeout cannot remain one, since the last step's only later
// position is its own end. A copy whose state already lies at its goal is
// skipped. With n_step > 1 a copy spans up to n_step steps as
// n_step_transition's do, its rewards the relabelled ones, ending where the
// relabelled goal is reached. Not in the paper (docs/diagnosis.md).
std::vector<LearnedStep> hindsight_steps(const std::vector<LearnedStep>& steps, int goals_per_step,
                                         const world2d::EpisodeSpec& episode, const GoalWriter& write_goal,
                                         common::Rng& rng, int n_step, double gamma);

// One camera per scene, built once per job (each holds its Embree scene).
std::vector<std::unique_ptr<raycast::DepthCamera>> make_cameras(const NavSpec& nav);
// What a job's logs attach as job.json.
nlohmann::json job_description(const StageContext& ctx);
// A policy's normalized output as the world's command.
world2d::Action to_action(const std::vector<float>& a);
// The random streams of one controller's training, named by controller and purpose.
std::string train_purpose(const TrainSpec& s, const char* what);
void run_eval_stage(StageContext& ctx);

// The β-VAE of a vae artifact and the agent of a train artifact (their
// configurations come from the artifacts' meta.json).
std::unique_ptr<learn::BetaVae> load_vae(const std::filesystem::path& vae_dir);
// The predictor of a predictor artifact (stages/predictor.cpp), and its
// configuration from job parameters.
learn::PredictorConfig predictor_config(const nlohmann::json& params);
std::unique_ptr<learn::Predictor> load_predictor(const std::filesystem::path& predictor_dir);
// The last agent of a train artifact, its actor the best validation's when
// the training kept one (train.keep_best).
std::unique_ptr<learn::Td3Agent> load_agent(const std::filesystem::path& train_dir,
                                            const std::filesystem::path& manifest_dir);

}  // namespace runner
