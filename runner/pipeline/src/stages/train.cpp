// The `train` stage: one controller and training seed, TD3 (+BC) on its
// state space, with the demonstration buffer when it learns from one.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "common/hash.h"
#include "episode_logging.h"
#include "nav.h"
#include "common/rng.h"
#include "job_names.h"
#include "plan.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
// The up-to-n steps from t that one n-step transition spans: it ends after
// a step that is done, after the n-th, or where the sequence does not go on.
struct StepWindow {
  size_t last;  // the last step's index
  float reward;  // sum over the window of gamma^k * reward
  bool done;
};
template <class RewardDone, class GoesOn>
StepWindow n_step_window(size_t t, int n, double gamma, const RewardDone& reward_done, const GoesOn& goes_on) {
  double sum = 0, discount = 1;
  for (size_t j = t;; ++j, discount *= gamma) {
    const auto [reward, done] = reward_done(j);
    sum += discount * double(reward);
    if (done || j - t + 1 == size_t(n) || !goes_on(j)) return {j, float(sum), done};
  }
}
}  // namespace

void add_demo_buffer(learn::Td3Agent& agent, const DemoBuffer& demos, int n_step, double gamma) {
  const size_t d = size_t(demos.state_dim), count = demos.rewards.size();
  const auto row = [d](const std::vector<float>& v, size_t i) { return std::span<const float>(&v[i * d], d); };
  // A demonstration goes on where the next transition starts from this one's next state.
  const auto goes_on = [&](size_t j) {
    return j + 1 < count && std::ranges::equal(row(demos.next_states, j), row(demos.states, j + 1));
  };
  const auto reward_done = [&](size_t j) { return std::pair{demos.rewards[j], demos.dones[j] != 0}; };
  for (size_t i = 0; i < count; ++i) {
    const StepWindow w = n_step_window(i, n_step, gamma, reward_done, goes_on);
    agent.add_demonstration({row(demos.states, i), std::span<const float>(&demos.actions[i * 2], 2), w.reward,
                             row(demos.next_states, w.last), w.done, int(w.last - i + 1)});
  }
}

void run_train_stage(StageContext& ctx) {
  const TrainSpec spec = train_spec_from_params(ctx.job.params, ctx.manifest_dir);
  std::unique_ptr<learn::BetaVae> vae = load_vae(ctx.input_of("vae"));
  const auto predictor = spec.nav.state.predicted_pose ? load_predictor(ctx.input_of("predictor")) : nullptr;
  StateBuilder states(*vae, spec.nav.state, predictor.get());
  learn::Td3Agent agent(spec.td3);
  // The static demonstration buffer, when the controller learns from demonstrations.
  for (const auto& [name, dir] : ctx.inputs) {
    if (name.rfind("demos/", 0) != 0) continue;
    const DemoBuffer demos = read_demo_buffer(dir / "demos.bin");
    if (demos.state_dim != spec.td3.state_dim) {
      throw std::runtime_error(dir.string() + "/demos.bin: state size " + std::to_string(demos.state_dim) +
                               ", the controller's is " + std::to_string(spec.td3.state_dim));
    }
    add_demo_buffer(agent, demos, spec.td3.n_step, spec.td3.gamma);
    std::printf("train %s: %zu demonstration transitions\n", spec.nav.controller.c_str(), demos.rewards.size());
  }
  RewardShaping progress;
  if (spec.progress_reward != 0.0) {
    progress = [&](const StepRecord& step, const world2d::Episode& episode) {
      return spec.progress_reward * (step.goal.distance_m - episode.relative_goal().distance_m);
    };
  }
  train_agent(
      ctx, spec, agent,
      [&](const Observation& obs, const world2d::Action& last, bool episode_start) {
        if (episode_start) states.reset();
        return states.next(obs, last);
      },
      progress, [&](const world2d::Polar& goal, std::span<float> state) { write_goal(spec.nav.state, goal, state); });
}

namespace {

// What a training writes besides its checkpoint, grown as it runs: the loss
// curve (a row every 100 updates), a row per episode, and the episodes' returns.
struct TrainingRecords {
  std::string curve = "step,episode,critic_loss,actor_loss,bc_loss,q_mean,return_mean_20\n";
  std::string episodes = "episode,scene,human_mode,outcome,collided_with,steps,return,total_steps\n";
  std::string validation = validation_header();
  std::vector<double> returns;
  learn::Td3UpdateStats last;  // of the latest update
};

// The mean return of the last 20 episodes, NaN before the first.
double recent_mean_return(const std::vector<double>& returns) {
  if (returns.empty()) return NAN;
  const size_t n = std::min<size_t>(20, returns.size());
  double sum = 0;
  for (size_t i = returns.size() - n; i < returns.size(); ++i) sum += returns[i];
  return sum / double(n);
}

// The updates that follow environment step `total` of episode k.
void update_agent(const TrainSpec& spec, learn::Td3Agent& agent, int total, int k, EpisodeLogger& logger,
                  TrainingRecords& records) {
  for (int u = 0; total > spec.warmup_steps && u < spec.updates_per_step; ++u) {
    records.last = agent.update();
    if (agent.updates() % 100 != 0) continue;
    const learn::Td3UpdateStats& last = records.last;
    char row[200];
    std::snprintf(row, sizeof row, "%d,%d,%.9g,%.9g,%.9g,%.9g,%.9g\n", total, k, last.critic_loss, last.actor_loss,
                  last.bc_loss, last.q_mean, recent_mean_return(records.returns));
    records.curve += row;
    logger.training({"td3", "critic_loss", uint64_t(agent.updates()), last.critic_loss});
    if (last.actor_updated) logger.training({"td3", "actor_loss", uint64_t(agent.updates()), last.actor_loss});
  }
}

void learn_from(learn::Td3Agent& agent, const LearnedStep& s) {
  agent.add_experience({s.state, s.action, s.reward, s.next_state, s.done, s.steps},
                       s.termination == world2d::Termination::collision);
}

// The transition of an episode's last step. A time limit ends the episode,
// not the world: with timeout_bootstrap its target can bootstrap from the
// state it cut off (rendered only for that).
void finish_last_step(const TrainSpec& spec, const world2d::Episode& episode, raycast::DepthCamera& camera,
                      const StateFunction& state_of, LearnedStep& last) {
  last.done = !(spec.timeout_bootstrap && episode.termination() == world2d::Termination::timeout);
  if (last.done) {
    last.next_state = last.state;  // never read: the target does not bootstrap
  } else {
    Observation final_obs;
    observe(episode, camera, final_obs);
    last.next_state = state_of(final_obs, to_action(last.action), false);
  }
}

std::string episode_row(int k, const world2d::Scene& scene, int human_mode, const EpisodeRecord& r, int total) {
  char row[200];
  std::snprintf(row, sizeof row, "%d,%s,%d,%s,%s,%zu,%.6f,%d\n", k, scene.name.c_str(), human_mode,
                outcome_name(r.outcome), world2d::to_string(r.collided_with.kind), r.steps.size(), r.return_sum,
                total);
  return row;
}

}  // namespace

namespace {
double distance_m(const world2d::Pose2& p, const world2d::Vec2& q) { return std::hypot(q.x - p.x, q.y - p.y); }
}  // namespace

LearnedStep n_step_transition(const std::vector<LearnedStep>& steps, size_t t, int n, double gamma) {
  const StepWindow w = n_step_window(
      t, n, gamma, [&](size_t j) { return std::pair{steps[j].reward, steps[j].done}; },
      [&](size_t j) { return j + 1 < steps.size(); });
  LearnedStep out = steps[t];
  const LearnedStep& last = steps[w.last];
  out.reward = w.reward;
  out.done = last.done;
  out.next_state = last.next_state;
  out.next_pose = last.next_pose;
  out.termination = last.termination;
  out.steps = int(w.last - t + 1);
  return out;
}

std::vector<LearnedStep> hindsight_steps(const std::vector<LearnedStep>& steps, int goals_per_step,
                                         const world2d::EpisodeSpec& episode, const GoalWriter& write_goal,
                                         common::Rng& rng, int n_step, double gamma) {
  std::vector<LearnedStep> out;
  const double tolerance_m = episode.goal_tolerance_m;
  for (size_t t = 0; t < steps.size(); ++t) {
    for (int k = 0; k < goals_per_step; ++k) {
      const world2d::Pose2& later = steps[t + size_t(rng.below(steps.size() - t))].next_pose;
      const world2d::Vec2 goal{later.x, later.y};
      if (distance_m(steps[t].pose, goal) <= tolerance_m) continue;  // a state the episode would have ended in
      const auto relabelled = [&](size_t j) {
        const LearnedStep& s = steps[j];
        if (s.termination == world2d::Termination::collision) return std::pair{float(episode.reward.collision), s.done};
        if (distance_m(s.next_pose, goal) <= tolerance_m) return std::pair{float(episode.reward.goal), true};
        return std::pair{0.0f, false};  // a step before the last: the last step's only later position is its own end
      };
      const StepWindow w =
          n_step_window(t, n_step, gamma, relabelled, [&](size_t j) { return j + 1 < steps.size(); });
      LearnedStep& h = out.emplace_back(n_step_transition(steps, t, int(w.last - t + 1), gamma));
      h.reward = w.reward;
      h.done = w.done;
      write_goal(world2d::relative_polar(h.pose, goal), h.state);
      write_goal(world2d::relative_polar(h.next_pose, goal), h.next_state);
    }
  }
  return out;
}

namespace {
// The best validation so far; its actor is on disk, so a new best costs one
// small file (the actor's weights), not the whole agent with its buffers.
struct BestValidation {
  double success = -1;

  void offer(const std::vector<logs::episode::ValidationPoint>& points, learn::Td3Agent& agent,
             const fs::path& out_dir) {
    const double s = overall_success(points);
    if (s < success) return;
    success = s;
    agent.save_actor(out_dir / kBestActorFile);
    uint64_t episodes = 0;
    for (const auto& p : points) episodes += p.episodes;
    write_file_atomic(out_dir / kBestValidationFile,
                      json{{"step", points.front().step}, {"episodes", episodes}, {"success", s}}.dump(2) + "\n");
  }
};
}  // namespace

void train_agent(StageContext& ctx, const TrainSpec& spec, learn::Td3Agent& agent, const StateFunction& state_of,
                 const RewardShaping& shaping, const GoalWriter& write_goal) {
  if (spec.hindsight_goals > 0 && !write_goal) {
    throw std::invalid_argument("train_agent: hindsight goals need a state whose goal part can be rewritten");
  }
  const auto cameras = make_cameras(spec.nav);
  world2d::Episode episode;
  EpisodeLogger logger(ctx.out_dir / "episodes.mcap", job_description(ctx), spec.nav.controller);
  common::Rng explore(spec.nav.seed, train_purpose(spec, "exploration"));
  common::Rng warmup(spec.nav.seed, train_purpose(spec, "warmup"));
  common::Rng hindsight(spec.nav.seed, train_purpose(spec, "hindsight"));
  TrainingRecords records;
  BestValidation best;
  int total = 0;
  int next_validation = spec.validation.every_steps;
  ctx.progress.start("steps", spec.steps);
  for (int k = 0; total < spec.steps; ++k) {
    const PlannedEpisode pe = train_episode(spec, k);
    const world2d::Scene& scene = spec.nav.scenes[size_t(pe.scene)];
    raycast::DepthCamera& camera = *cameras[size_t(pe.scene)];
    const world2d::EpisodeSpec episode_spec = train_episode_spec(spec, pe);
    // A step's transition waits for the next state (the next observation)
    // of the n-th step from it (n = train.n_step), or for the episode's end.
    std::vector<LearnedStep> steps;
    size_t learned = 0;  // steps whose transition the agent has
    const auto learn_ready = [&](bool episode_over) {
      const int n = spec.td3.n_step;
      for (; learned < steps.size() && (episode_over || learned + size_t(n) <= steps.size()); ++learned)
        learn_from(agent, n_step_transition(steps, learned, n, spec.td3.gamma));
    };
    std::vector<float> state, action;
    auto controller = [&](const world2d::Episode&, const Observation& obs) {
      // An episode's first observation: no action led to it.
      std::vector<float> next = state_of(obs, action.empty() ? world2d::Action{} : to_action(action), state.empty());
      if (!steps.empty()) {
        steps.back().next_state = next;
        learn_ready(false);
      }
      action = total < spec.warmup_steps ? agent.random_action(warmup) : agent.act(next, &explore);
      state = std::move(next);
      return to_action(action);
    };
    EpisodeRecord r = rollout(
        episode, camera, scene, k, pe.key, episode_spec, controller,
        [&](const StepRecord& step, const Observation& obs) {
          logger.step(step, obs, false);
          steps.push_back({state, action, {}, float(step.reward + (shaping ? shaping(step, episode) : 0.0)), false,
                           step.robot, episode.robot_pose(), episode.termination()});
          if (episode.done()) {
            finish_last_step(spec, episode, camera, state_of, steps.back());
            learn_ready(true);
            for (const LearnedStep& h : hindsight_steps(steps, spec.hindsight_goals, episode_spec, write_goal,
                                                        hindsight, spec.td3.n_step, spec.td3.gamma))
              learn_from(agent, h);
          }
          update_agent(spec, agent, ++total, k, logger, records);
          ctx.progress.update(std::min(total, spec.steps));
        },
        [&](const EpisodeRecord& head) { logger.begin(head, scene, "train"); });
    logger.end(r);
    records.returns.push_back(r.return_sum);
    records.episodes += episode_row(k, scene, pe.human_mode, r, total);
    if (spec.validation.every_steps > 0 && (total >= next_validation || total >= spec.steps)) {
      const auto points = validate(spec, cameras, agent, state_of, total, k, records.last, logger);
      records.validation += validation_rows(points);
      if (spec.validation.keep_best) best.offer(points, agent, ctx.out_dir);
      while (next_validation <= total) next_validation += spec.validation.every_steps;
    }
  }
  logger.close();
  if (spec.validation.every_steps > 0) write_file_atomic(ctx.out_dir / "validation.csv", records.validation);
  agent.save(ctx.out_dir / "agent.ckpt");
  write_file_atomic(ctx.out_dir / "training.csv", records.curve);
  write_file_atomic(ctx.out_dir / "episodes.csv", records.episodes);
  std::printf("train %s: %d steps, %zu episodes, %lld updates, weight hash %s\n", spec.nav.controller.c_str(), total,
              records.returns.size(), (long long)agent.updates(), common::to_hex(agent.weight_hash()).c_str());
  ctx.progress.finish();
}

const settings::Fields<TrainLoop>& train_loop_params() {
  using settings::field;
  using L = TrainLoop;
  static const settings::Fields<L> f = {
      field("steps", &L::steps, "environment steps per controller training", 1, 100000000),
      field("warmup_steps", &L::warmup_steps, "random-action steps before the first update (paper: 5e3)", 0,
            100000000).the_papers_default(),
      field("scene_change_every", &L::scene_change_every, "episodes between scene changes (paper: 50)", 1, 1000000)
          .the_papers_default(),
      // Issue 14's diagnosis (docs/diagnosis.md): absent at their defaults,
      // so that the keys of every job planned before them stay as they were.
      field("updates_per_step", &L::updates_per_step, "TD3 updates per environment step (the replay ratio)", 1, 64)
          .omitted_at_default()
          .the_papers_default(),
      field("timeout_bootstrap", &L::timeout_bootstrap,
            "a timeout's TD3 target bootstraps from the state it cut off (false: terminal, as the paper's episodes "
            "end)")
          .omitted_at_default()
          .the_papers_default(),
      field("progress_reward", &L::progress_reward,
            "reward per metre closer to the goal in the transitions learned from (0: the paper's sparse reward)",
            -1000.0, 1000.0)
          .omitted_at_default()
          .the_papers_default(),
      field("hindsight_goals", &L::hindsight_goals,
            "relabelled copies of each training transition, their goal a later position of the robot in the same "
            "episode (hindsight experience replay; 0: none, as the paper)",
            0, 16)
          .omitted_at_default()
          .the_papers_default(),
  };
  return f;
}

// The agent's settings: train.* keys of the same names, the defaults
// learn::Td3Config's; a job's "td3" parameters (a datactl job's too).
const settings::Fields<learn::Td3Config>& td3_params() {
  using settings::field;
  using T = learn::Td3Config;
  static const settings::Fields<T> f = {
      field("hidden", &T::hidden, "hidden layer sizes of actor and critics", 1, 4096),
      field("lr_actor", &T::lr_actor, "actor learning rate (paper Table I)", 1e-8, 1.0).the_papers_default(),
      field("lr_critic", &T::lr_critic, "critic learning rate (paper Table I)", 1e-8, 1.0).the_papers_default(),
      field("gamma", &T::gamma, "discount (paper Table I)", 0.0, 1.0).the_papers_default(),
      field("tau", &T::tau, "Polyak factor of the target networks", 0.0, 1.0),
      field("policy_delay", &T::policy_delay, "critic updates per actor update", 1, 100),
      field("target_noise", &T::target_noise, "target policy noise (paper Table I)", 0.0, 2.0).the_papers_default(),
      field("exploration_noise", &T::exploration_noise, "exploration noise (paper Table I)", 0.0, 2.0)
          .the_papers_default(),
      field("lambda_rl", &T::lambda_rl, "weight of the RL gradient on the actor (paper: 30/4)", 0.0, 1000.0)
          .the_papers_default(),
      field("lambda_bc", &T::lambda_bc, "weight of the BC loss on the actor (paper: 10/4)", 0.0, 1000.0)
          .the_papers_default(),
      field("batch_experience", &T::batch_experience, "experience batch (paper: 64)", 1, 100000).the_papers_default(),
      field("batch_demo", &T::batch_demo, "demonstration batch (paper: 64)", 0, 100000).the_papers_default(),
      field("replay_capacity", &T::replay_capacity, "experience buffer size (paper: 2e5)", 1, 100000000)
          .the_papers_default(),
      field("batch_collision", &T::batch_collision,
            "rows of every batch drawn from the experience's collision transitions alone, besides the experience "
            "and demonstration batches (0: none, as the paper)",
            0, 100000)
          .omitted_at_default()
          .the_papers_default(),
      field("q_filter", &T::q_filter,
            "BC loss only where Q1(s, a_demo) > Q1(s, pi(s)) (Nair et al.; not in the paper)")
          .omitted_at_default()
          .the_papers_default(),
      field("critic_layer_norm", &T::critic_layer_norm,
            "layer normalization of the critics' hidden layers, without gain or bias (not in the paper)")
          .omitted_at_default()
          .the_papers_default(),
      field("n_step", &T::n_step,
            "n-step returns: a transition spans up to n environment steps of its episode or demonstration, its "
            "reward their discounted sum, its target bootstrapping with gamma^n (1: one-step TD3, as the paper)",
            1, 16)
          .omitted_at_default()
          .the_papers_default(),
  };
  return f;
}

// The train.* keys in the README's order: the loop's, the agent's, the diagnosis', the validation's.
const settings::Fields<TrainSettings>& train_fields() {
  using settings::field;
  using S = TrainSettings;
  using V = ValidationSpec;
  static const settings::Fields<S> f = [] {
    const auto loop = settings::lift(train_loop_params(), &S::loop);
    const auto td3 = settings::lift(td3_params(), &S::td3);
    settings::Fields<S> all = {
        loop[0], loop[1],  // steps, warmup_steps
        field("seeds", &S::seeds, "training seeds per controller", 1, 1000),
        field("human_modes", &S::human_modes,
              "human modes sampled in training (paper: 1-5; 5 replays a demonstration's human, its start and goal, "
              "and needs demos.index)", 1, 5),
        loop[2],  // scene_change_every
        field("max_steps", &S::max_steps, "N_ep in training and evaluation", 1, 100000).the_papers_default()};
    all.insert(all.end(), td3.begin(), td3.end());
    all.insert(all.end(), loop.begin() + 3, loop.end());
    all.push_back(field("eval_every", &S::validation, &V::every_steps,
                        "environment steps between validations of the current policy, written to validation.csv "
                        "(0: none)", 0, 100000000));
    all.push_back(field("validation_episodes", &S::validation, &V::episodes,
                        "validation episodes per scene and human mode 1-4", 0, 1000));
    all.push_back(field("validation_per_demo", &S::validation, &V::per_demo,
                        "validation episodes per mode-5 demonstration", 0, 1000));
    all.push_back(field("keep_best", &S::validation, &V::keep_best,
                        "keep the actor of the validation with the highest success over all its episodes beside the "
                        "last agent, and evaluate that one (needs eval_every > 0; not in the paper)")
                      .the_papers_default());  // so that the report names the evaluated actor
    return all;
  }();
  return f;
}

void train_keys(Schema& schema) { settings::append_keys(schema, "train", train_fields()); }
void read_train_settings(const Manifest& m, TrainSettings& s) { settings::read(m, "train", train_fields(), s); }

namespace {

// One train job's parameters beside the shared ones (nav_params): the loop's
// at the top, the agent's as td3; plain TD3 (VAE-ND) without demonstrations.
void add_train_params(const TrainSettings& t, uint64_t master_seed, bool learns_from_demos, json& params) {
  params["human_modes"] = t.human_modes;
  settings::write_params(t.loop, train_loop_params(), params);
  learn::Td3Config td3 = t.td3;
  if (!learns_from_demos) {
    td3.lambda_bc = 0.0;  // plain TD3 (VAE-ND): no BC loss, no demonstration batch
    td3.batch_demo = 0;
  }
  settings::write_params(td3, td3_params(), params["td3"]);
  if (t.validation.every_steps > 0) {
    params["validation"] = {{"every_steps", t.validation.every_steps},
                            {"episodes", t.validation.episodes},
                            {"per_demo", t.validation.per_demo},
                            {"seed", master_seed}};
    if (t.validation.keep_best) params["validation"]["keep_best"] = true;  // absent: the keys of before
  }
}

// A controller evaluated as another's training (train_as) takes that
// training's state and learner: any key it sets otherwise would be ignored,
// so it is refused. Only human_detection (VAE-HU's point) and train_as
// itself are its own, so a state key added later is covered here unasked.
void check_trained_as(const Planner& p, const std::string& name, const std::string& trained) {
  const ControllerSettings& own = p.controller(name);
  const ControllerSettings& theirs = p.controller(trained);
  const std::string prefix = "controllers." + name;
  const std::string detection_key = settings::key_of(prefix, controller_fields(), &ControllerSettings::human_detection);
  const std::string train_as_key = settings::key_of(prefix, controller_fields(), &ControllerSettings::train_as);
  for (const settings::Field<ControllerSettings>& f : controller_fields()) {
    const std::string key = prefix + "." + f.name;
    if (key == detection_key || key == train_as_key || !p.m.is_set(key) || f.get(own) == f.get(theirs)) continue;
    throw p.error_at(key, "differs from controllers." + trained + "'s, whose training " + name +
                              " evaluates (train_as) with that training's state; leave it out or make it the same");
  }
}

}  // namespace

// One training per controller and seed, unless it evaluates another's training.
void plan_train(Planner& p) {
  const TrainSettings& t = p.s.train;
  if (!p.controllers.empty() && p.vae_jobs.empty()) {
    throw ManifestError({p.m.file().string() + ": controllers: controllers need the vae stage (vae.steps > 0)"});
  }
  if (t.validation.keep_best && t.validation.every_steps == 0) {
    using settings::key_of;
    throw p.error_at(key_of("train", train_fields(), &TrainSettings::validation, &ValidationSpec::keep_best),
                     "the best validation's actor needs validations: set " +
                         key_of("train", train_fields(), &TrainSettings::validation, &ValidationSpec::every_steps) +
                         " > 0");
  }
  const bool replays_demos = std::find(t.human_modes.begin(), t.human_modes.end(), 5) != t.human_modes.end();
  for (const std::string& name : p.controllers) {
    const std::string& trained = p.controller(name).train_as;
    if (!trained.empty() && std::find(p.controllers.begin(), p.controllers.end(), trained) == p.controllers.end()) {
      throw p.error_at(settings::key_of("controllers." + name, controller_fields(), &ControllerSettings::train_as),
                       "no controller named '" + trained + "'");
    }
    if (!trained.empty()) {
      check_trained_as(p, name, trained);
      continue;
    }
    if (replays_demos && p.demo_files.empty()) {
      throw p.error_at(settings::key_of("train", train_fields(), &TrainSettings::human_modes),
                       "mode 5 replays demonstrations; set demos.index");
    }
    const bool learns_from_demos = p.controller(name).demonstrations;
    for (int i = 0; i < t.seeds; ++i) {
      Job job;
      job.stage = "train";
      job.name = job_names::train(name, i);
      job.params = p.nav_params(name, name, common::stream_key(uint64_t(p.seed), "train-seed", uint64_t(i)));
      if (replays_demos) job.params["replay_demos"] = p.demo_files_of(name);
      add_train_params(p.s.controller_train.at(name), uint64_t(p.seed), learns_from_demos, job.params);
      job.inputs = p.state_inputs(name);
      if (learns_from_demos && !p.demo_files_of(name).empty()) job.inputs.push_back(p.demos_job(name));
      p.g.add(std::move(job));
    }
  }
}

}  // namespace runner
