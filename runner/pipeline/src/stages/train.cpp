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
    const size_t d = size_t(demos.state_dim);
    for (size_t i = 0; i < demos.rewards.size(); ++i) {
      agent.add_demonstration({std::span<const float>(&demos.states[i * d], d),
                               std::span<const float>(&demos.actions[i * 2], 2), demos.rewards[i],
                               std::span<const float>(&demos.next_states[i * d], d), demos.dones[i] != 0});
    }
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
      progress);
}

void train_agent(StageContext& ctx, const TrainSpec& spec, learn::Td3Agent& agent, const StateFunction& state_of,
                 const RewardShaping& shaping) {
  const auto cameras = make_cameras(spec.nav);
  world2d::Episode episode;
  EpisodeLogger logger(ctx.out_dir / "episodes.mcap", job_description(ctx), spec.nav.controller);
  common::Rng explore(spec.nav.seed, train_purpose(spec, "exploration"));
  common::Rng warmup(spec.nav.seed, train_purpose(spec, "warmup"));

  std::string curve = "step,episode,critic_loss,actor_loss,bc_loss,q_mean,return_mean_20\n";
  std::string episodes_csv = "episode,scene,human_mode,outcome,collided_with,steps,return,total_steps\n";
  std::vector<double> returns;
  int total = 0;
  learn::Td3UpdateStats last;
  std::string validation_csv = validation_header();
  int next_validation = spec.validation.every_steps;
  ctx.progress.start("steps", spec.steps);
  for (int k = 0; total < spec.steps; ++k) {
    const PlannedEpisode pe = train_episode(spec, k);
    const world2d::Scene& scene = spec.nav.scenes[size_t(pe.scene)];
    // The transition of the last step waits for its next state (the next
    // observation) unless the step ended the episode.
    std::vector<float> state, action;
    float reward = 0.0f;
    auto controller = [&](const world2d::Episode&, const Observation& obs) {
      // An episode's first observation: no action led to it.
      std::vector<float> next = state_of(obs, action.empty() ? world2d::Action{} : to_action(action), state.empty());
      if (!state.empty()) agent.add_experience({state, action, reward, next, false});
      action = total < spec.warmup_steps ? agent.random_action(warmup) : agent.act(next, &explore);
      state = std::move(next);
      return to_action(action);
    };
    EpisodeRecord r = rollout(
        episode, *cameras[size_t(pe.scene)], scene, k, pe.key, train_episode_spec(spec, pe), controller,
        [&](const StepRecord& step, const Observation& obs) {
          logger.step(step, obs, false);
          reward = float(step.reward + (shaping ? shaping(step, episode) : 0.0));
          if (episode.done()) {
            // A time limit ends the episode, not the world: its target can
            // bootstrap from the state it cut off (rendered only for that).
            if (spec.timeout_bootstrap && episode.termination() == world2d::Termination::timeout) {
              Observation final_obs;
              observe(episode, *cameras[size_t(pe.scene)], final_obs);
              agent.add_experience({state, action, reward, state_of(final_obs, to_action(action), false), false});
            } else {
              agent.add_experience({state, action, reward, state, true});
            }
          }
          ++total;
          for (int u = 0; total > spec.warmup_steps && u < spec.updates_per_step; ++u) {
            last = agent.update();
            if (agent.updates() % 100 == 0) {
              char row[200];
              const double mean20 = returns.empty() ? NAN : [&] {
                double sum = 0;
                const size_t n = std::min<size_t>(20, returns.size());
                for (size_t i = returns.size() - n; i < returns.size(); ++i) sum += returns[i];
                return sum / double(n);
              }();
              std::snprintf(row, sizeof row, "%d,%d,%.9g,%.9g,%.9g,%.9g,%.9g\n", total, k, last.critic_loss,
                            last.actor_loss, last.bc_loss, last.q_mean, mean20);
              curve += row;
              logger.training({"td3", "critic_loss", uint64_t(agent.updates()), last.critic_loss});
              if (last.actor_updated) logger.training({"td3", "actor_loss", uint64_t(agent.updates()), last.actor_loss});
            }
          }
          ctx.progress.update(std::min(total, spec.steps));
        },
        [&](const EpisodeRecord& head) { logger.begin(head, scene, "train"); });
    logger.end(r);
    returns.push_back(r.return_sum);
    char row[200];
    std::snprintf(row, sizeof row, "%d,%s,%d,%s,%s,%zu,%.6f,%d\n", k, scene.name.c_str(), pe.human_mode,
                  outcome_name(r.outcome), world2d::to_string(r.collided_with.kind), r.steps.size(), r.return_sum,
                  total);
    episodes_csv += row;
    if (spec.validation.every_steps > 0 && (total >= next_validation || total >= spec.steps)) {
      validation_csv += validation_rows(validate(spec, cameras, agent, state_of, total, k, last, logger));
      while (next_validation <= total) next_validation += spec.validation.every_steps;
    }
  }
  logger.close();
  if (spec.validation.every_steps > 0) write_file_atomic(ctx.out_dir / "validation.csv", validation_csv);
  agent.save(ctx.out_dir / "agent.ckpt");
  write_file_atomic(ctx.out_dir / "training.csv", curve);
  write_file_atomic(ctx.out_dir / "episodes.csv", episodes_csv);
  std::printf("train %s: %d steps, %zu episodes, %lld updates, weight hash %s\n", spec.nav.controller.c_str(), total,
              returns.size(), (long long)agent.updates(), common::to_hex(agent.weight_hash()).c_str());
  ctx.progress.finish();
}

namespace {

// The train keys that issue 14's diagnosis added (docs/diagnosis.md) enter a
// train job only when they differ from their defaults, so that the keys of
// every job planned before them stay as they were. The loop's knobs and the
// validation go to the job's parameters, q_filter to the agent's.
void add_diagnosis_keys(const Manifest& m, uint64_t master_seed, json& td3, json& params) {
  auto is_default = [&](const std::string& key) {
    for (const KeySpec& k : manifest_schema()) {
      if (k.path == key) return m.at(key) == k.default_value;
    }
    throw std::logic_error("add_diagnosis_keys: no key " + key);
  };
  for (const char* k : {"updates_per_step", "timeout_bootstrap", "progress_reward", "eval_every",
                        "validation_episodes", "validation_per_demo", "q_filter"}) {
    const std::string key = std::string("train.") + k;
    if (std::string(k) == "q_filter" && !is_default(key)) continue;  // stays in the agent's parameters
    td3.erase(k);
    if (std::string(k).rfind("eval", 0) == 0 || std::string(k).rfind("validation", 0) == 0) continue;
    if (!is_default(key)) params[k] = m.at(key);
  }
  if (m.get<int>("train.eval_every") > 0) {
    params["validation"] = {{"every_steps", m.at("train.eval_every")},
                            {"episodes", m.at("train.validation_episodes")},
                            {"per_demo", m.at("train.validation_per_demo")},
                            {"seed", master_seed}};
  }
}

// A train job's TD3 configuration: train.* without the keys that are not the
// agent's (or, seeds, not this job's at all); plain TD3 (VAE-ND) without
// demonstrations.
json td3_params(const Manifest& m, bool learns_from_demos) {
  json td3 = m.subtree("train");
  for (const char* k : {"seeds", "steps", "warmup_steps", "scene_change_every", "human_modes", "max_steps"}) {
    td3.erase(k);
  }
  if (!learns_from_demos) {
    td3["lambda_bc"] = 0.0;  // plain TD3 (VAE-ND): no BC loss, no demonstration batch
    td3["batch_demo"] = 0;
  }
  return td3;
}

}  // namespace

// One training per controller and seed, unless it evaluates another's training.
void plan_train(Planner& p) {
  const Manifest& m = p.m;
  if (!p.controllers.empty() && p.vae_jobs.empty()) {
    throw ManifestError({m.file().string() + ": controllers: controllers need the vae stage (vae.steps > 0)"});
  }
  const auto modes = m.get<std::vector<int>>("train.human_modes");
  const bool replays_demos = std::find(modes.begin(), modes.end(), 5) != modes.end();
  for (const std::string& name : p.controllers) {
    const std::string trained = m.get<std::string>("controllers." + name + ".train_as");
    if (!trained.empty() && std::find(p.controllers.begin(), p.controllers.end(), trained) == p.controllers.end()) {
      throw p.error_at("controllers." + name + ".train_as", "no controller named '" + trained + "'");
    }
    if (!trained.empty()) continue;
    if (replays_demos && p.demo_files.empty()) {
      throw p.error_at("train.human_modes", "mode 5 replays demonstrations; set demos.index");
    }
    const bool learns_from_demos = m.get<bool>("controllers." + name + ".demonstrations");
    for (int i = 0; i < m.get<int>("train.seeds"); ++i) {
      Job job;
      job.stage = "train";
      job.name = job_names::train(name, i);
      job.params = p.nav_params(name, name, common::stream_key(uint64_t(p.seed), "train-seed", uint64_t(i)));
      job.params["human_modes"] = m.at("train.human_modes");
      if (replays_demos) job.params["replay_demos"] = p.demo_files;
      job.params["td3"] = td3_params(m, learns_from_demos);
      for (const char* k : {"steps", "warmup_steps", "scene_change_every"}) job.params[k] = m.at(std::string("train.") + k);
      add_diagnosis_keys(m, uint64_t(p.seed), job.params["td3"], job.params);
      job.inputs = p.state_inputs(name);
      if (learns_from_demos && !p.demo_files.empty()) job.inputs.push_back(p.demos_job(name));
      p.g.add(std::move(job));
    }
  }
}

}  // namespace runner
