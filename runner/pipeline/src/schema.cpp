// Every manifest key the runner understands: its type, default and meaning.
// runner/README.md's key table is printed from this list (`runner keys`), and
// a test checks that the README names every key.
#include "engine/manifest.h"

namespace runner {
using nlohmann::json;

const std::vector<KeySpec>& manifest_schema() {
  using K = KeyType;
  static const std::vector<KeySpec> schema = {
      {"run.name", K::kString, "run", "name of the run; the run folder is runs/NAME unless --out is given"},
      {"run.seed", K::kInt, 1, "master seed; every random stream is derived from it", 0, 4294967295.0},

      {"scenes.dir", K::kString, "scenes", "folder of scene files, relative to the manifest", {}, {}, {}, true},
      {"scenes.use", K::kStringList, json::array({"living_room"}), "scene names (file stems) this run uses"},

      {"sim.episodes", K::kInt, 0, "episodes per scene and human mode with the sim controller (0: no sim stage)",
       0, 100000},
      {"sim.controller", K::kString, "scripted",
       "who drives the sim episodes: scripted (A* and pure pursuit) or td3 (the datactl job's policy, paper III-B)",
       {}, {}, {"scripted", "td3"}},
      {"sim.human_modes", K::kIntList, json::array({1, 2, 3, 4}), "human behaviour modes (paper IV-C: 1-4)", 1, 4},
      {"sim.max_steps", K::kInt, 150, "N_ep, steps per episode at most", 1, 100000},
      {"sim.camera_hfov_deg", K::kFloat, 87.0, "horizontal field of view of the depth camera", 30.0, 170.0},
      {"sim.depth_every", K::kInt, 1, "log every k-th depth frame in the job's MCAP (0: none)", 0, 1000},
      {"sim.dataset_every", K::kInt, 0, "keep every k-th step's frame in the job's dataset.bin (0: no dataset)", 0,
       1000},

      {"datactl.steps", K::kInt, 20000, "environment steps of the TD3 data controller's training (sim.controller = td3)",
       1, 100000000},
      {"datactl.warmup_steps", K::kInt, 5000, "random-action steps before the first update (paper: 5e3)", 0,
       100000000},
      {"datactl.scene_change_every", K::kInt, 50, "episodes between scene changes (paper: 50)", 1, 1000000},
      {"datactl.max_steps", K::kInt, 150, "N_ep of the data controller's training episodes", 1, 100000},
      {"datactl.bins", K::kInt, 16, "column bins of the depth frame; each gives its nearest obstacle to the state", 1,
       128},
      {"datactl.progress_reward", K::kFloat, 5.0,
       "reward per metre of progress towards the goal, added to reward.* in the data controller's training "
       "(0: the terminal rewards only)", 0.0, 1000.0},
      {"datactl.hidden", K::kIntList, json::array({256, 256}), "hidden layer sizes of actor and critics", 1, 4096},
      {"datactl.lr_actor", K::kFloat, 1e-3,
       "actor learning rate (Table I's 1e-4 and 8e-4 are the navigation controller's: at this budget they learn "
       "far slower, runner/README.md)", 1e-8, 1.0},
      {"datactl.lr_critic", K::kFloat, 1e-3, "critic learning rate", 1e-8, 1.0},
      {"datactl.gamma", K::kFloat, 0.99, "discount (paper Table I)", 0.0, 1.0},
      {"datactl.tau", K::kFloat, 0.005, "Polyak factor of the target networks", 0.0, 1.0},
      {"datactl.policy_delay", K::kInt, 2, "critic updates per actor update", 1, 100},
      {"datactl.target_noise", K::kFloat, 0.05, "target policy noise (paper Table I)", 0.0, 2.0},
      {"datactl.exploration_noise", K::kFloat, 0.2, "exploration noise (paper Table I)", 0.0, 2.0},
      {"datactl.batch", K::kInt, 64, "experience batch (paper: 64)", 1, 100000},
      {"datactl.replay_capacity", K::kInt, 200000, "experience buffer size (paper: 2e5)", 1, 100000000},

      {"vae.steps", K::kInt, 0, "beta-VAE training steps on the sim datasets (0: no vae stage)", 0, 10000000},
      {"vae.batch", K::kInt, 32, "frames per training step", 1, 4096},
      {"vae.lr", K::kFloat, 1e-3, "Adam learning rate", 1e-7, 1.0},
      {"vae.beta", K::kFloat, 3.0, "weight of the KL term (paper Table I: 3)", 0.0, 100.0},
      {"vae.latent", K::kInt, 32, "latent size (paper: 32)", 1, 1024},
      {"vae.dropout", K::kFloat, 0.05, "pixel dropout of the noisy training input (paper: 5 %)", 0.0, 1.0},
      {"vae.range_m", K::kFloat, 6.0, "depth normalization range (paper: 6 m)", 0.1, 100.0},

      {"predictor.steps", K::kInt, 0,
       "LSTM predictor training steps on the sim datasets (0: no predictor stage unless a controller needs one)", 0,
       10000000},
      {"predictor.batch", K::kInt, 64, "windows per training step", 1, 4096},
      {"predictor.lr", K::kFloat, 1e-3, "Adam learning rate", 1e-7, 1.0},
      {"predictor.history", K::kInt, 5, "steps in a window (paper: the last 5)", 1, 100},
      {"predictor.hidden", K::kInt, 64, "LSTM units per layer (paper: 64)", 1, 4096},
      {"predictor.layers", K::kInt, 2, "LSTM layers (paper: 2)", 1, 16},
      {"predictor.pose_hidden", K::kInt, 64, "hidden units of the pose head's MLP", 1, 4096},
      {"predictor.pose_weight", K::kFloat, 100.0,
       "weight of the pose error against the latent NLL (learn/predictor.h: 1 never learns the pose)", 0.0, 1e6},
      {"predictor.validation", K::kFloat, 0.2, "share of the recorded episodes held out for validation (at least one)", 0.0, 0.9},

      {"demos.index", K::kString, "", "index of the demonstration scenarios (e.g. demonstrations/index.toml); "
       "empty: no demonstrations", {}, {}, {}, true},
      {"demos.use", K::kStringList, json::array(), "scenario names to use (empty: every scenario of the index)"},

      {"controllers.*.demonstrations", K::kBool, true,
       "learn from the demonstration buffer with the BC loss (false: plain TD3, the VAE-ND configuration)"},
      {"controllers.*.goal_distance", K::kBool, true, "d_G in the state (false: the VAE-NG ablation)"},
      {"controllers.*.human_detection", K::kBool, true,
       "k_H, d_H, delta-alpha_H at evaluation (false: VAE-HU, human detection off)"},
      {"controllers.*.camera_hfov_deg", K::kFloat, 0.0,
       "the controller's camera field of view, with its own sim datasets, VAE and demonstration buffer "
       "(VAE-FOV-120: 120; 0: sim.camera_hfov_deg)", 0.0, 170.0},
      {"controllers.*.predictor", K::kBool, false,
       "append the predictor's next human pose to the state (S-LSTM, the LSTM-HP configuration; needs "
       "sim.dataset_every = 1)"},
      {"controllers.*.train_as", K::kString, "",
       "evaluate the controller trained under this other name instead of training one (VAE-HU: VAE-HA)"},

      {"train.steps", K::kInt, 1000, "environment steps per controller training", 1, 100000000},
      {"train.warmup_steps", K::kInt, 5000, "random-action steps before the first update (paper: 5e3)", 0, 100000000},
      {"train.seeds", K::kInt, 1, "training seeds per controller", 1, 1000},
      {"train.human_modes", K::kIntList, json::array({1, 2, 3, 4}),
       "human modes sampled in training (paper: 1-5; 5 replays a demonstration's human, its start and goal, "
       "and needs demos.index)", 1, 5},
      {"train.scene_change_every", K::kInt, 50, "episodes between scene changes (paper: 50)", 1, 1000000},
      {"train.max_steps", K::kInt, 150, "N_ep in training and evaluation", 1, 100000},
      {"train.hidden", K::kIntList, json::array({256, 256}), "hidden layer sizes of actor and critics", 1, 4096},
      {"train.lr_actor", K::kFloat, 1e-4, "actor learning rate (paper Table I)", 1e-8, 1.0},
      {"train.lr_critic", K::kFloat, 8e-4, "critic learning rate (paper Table I)", 1e-8, 1.0},
      {"train.gamma", K::kFloat, 0.99, "discount (paper Table I)", 0.0, 1.0},
      {"train.tau", K::kFloat, 0.005, "Polyak factor of the target networks", 0.0, 1.0},
      {"train.policy_delay", K::kInt, 2, "critic updates per actor update", 1, 100},
      {"train.target_noise", K::kFloat, 0.05, "target policy noise (paper Table I)", 0.0, 2.0},
      {"train.exploration_noise", K::kFloat, 0.2, "exploration noise (paper Table I)", 0.0, 2.0},
      {"train.lambda_rl", K::kFloat, 7.5, "weight of the RL gradient on the actor (paper: 30/4)", 0.0, 1000.0},
      {"train.lambda_bc", K::kFloat, 2.5, "weight of the BC loss on the actor (paper: 10/4)", 0.0, 1000.0},
      {"train.batch_experience", K::kInt, 64, "experience batch (paper: 64)", 1, 100000},
      {"train.batch_demo", K::kInt, 64, "demonstration batch (paper: 64)", 0, 100000},
      {"train.replay_capacity", K::kInt, 200000, "experience buffer size (paper: 2e5)", 1, 100000000},
      {"train.q_filter", K::kBool, false, "BC loss only where Q1(s, a_demo) > Q1(s, pi(s)) (Nair et al.; not in the paper)"},
      {"train.updates_per_step", K::kInt, 1, "TD3 updates per environment step (the replay ratio)", 1, 64},
      {"train.timeout_bootstrap", K::kBool, false,
       "a timeout's TD3 target bootstraps from the state it cut off (false: terminal, as the paper's episodes end)"},
      {"train.progress_reward", K::kFloat, 0.0,
       "reward per metre closer to the goal in the transitions learned from (0: the paper's sparse reward)", -1000.0,
       1000.0},
      {"train.eval_every", K::kInt, 0,
       "environment steps between validations of the current policy, written to validation.csv (0: none)", 0,
       100000000},
      {"train.validation_episodes", K::kInt, 2, "validation episodes per scene and human mode 1-4", 0, 1000},
      {"train.validation_per_demo", K::kInt, 2, "validation episodes per mode-5 demonstration", 0, 1000},

      {"reward.collision", K::kFloat, -5.0, "reward on a collision, in training and demonstrations (paper: -c/2, c = 10)",
       -1000.0, 0.0},
      {"reward.goal", K::kFloat, 5.0, "reward on reaching the goal in training (paper: +c/2)", 0.0, 1000.0},
      {"reward.goal_demonstration", K::kFloat, 10.0,
       "reward on reaching the goal in the demonstration buffer (paper: +c, higher than in training)", 0.0, 1000.0},
      {"reward.demonstration_state_bonus", K::kFloat, 0.1,
       "reward on every demonstration state (paper: +c/100)", 0.0, 1000.0},
      {"reward.timeout", K::kFloat, -2.5, "reward on a timeout, in training and demonstrations (paper: -c/4)", -1000.0,
       0.0},

      {"eval.episodes", K::kInt, 0, "evaluation episodes per scene and human mode (0: no evaluation)", 0, 1000000},
      {"eval.human_modes", K::kIntList, json::array({1, 2, 3, 4}), "human modes of the evaluation", 1, 4},
      {"eval.episodes_per_demo", K::kInt, 0,
       "episodes per demonstration of demos.index, from its start (randomized after the first), goal and human "
       "(paper Fig. 5, 8; 0: none)", 0, 1000000},
      {"eval.ablations", K::kStringList, json::array(),
       "scenario evaluations with the scene changed (paper Fig. 8 D-H): the human walking towards the robot on A*, "
       "the human, the furniture or both removed", {}, {},
       {"opposite_human", "no_human", "no_furniture", "no_human_no_furniture"}},
      {"eval.ablation_controllers", K::kStringList, json::array({"VAE-HA"}),
       "controllers whose scenario evaluation is repeated for each of eval.ablations"},

      {"analysis.claims", K::kString, "claims/paper.toml",
       "the claims file the analysis decides across training seeds (experiments/claims/README.md), relative to the "
       "manifest", {}, {}, {}, true},

      // runner tune (runner/README.md, "runner tune"); `runner run` ignores these.
      {"tune.algorithm", K::kString, "LN_BOBYQA",
       "NLopt algorithm of the search: LN_BOBYQA or LN_SBPLX (local), GN_DIRECT_L or GN_CRS2_LM (global); "
       "with tune.constraints: LN_COBYLA or GN_ISRES"},
      {"tune.local_algorithm", K::kString, "",
       "global then local: this local algorithm continues from the best point of tune.algorithm (empty: none)"},
      {"tune.global_share", K::kFloat, 0.5,
       "share of tune.max_evaluations for the global algorithm when tune.local_algorithm is set", 0.0, 1.0},
      {"tune.max_evaluations", K::kInt, 20, "objective evaluations at most", 1, 100000},
      {"tune.max_wall_s", K::kFloat, 0.0,
       "wall-time budget of one `runner tune` in seconds (0: none); a wall-time stop makes the trace length "
       "machine-dependent", 0.0, 1e9},
      {"tune.xtol", K::kFloat, 1e-3,
       "stop once a step moves every parameter by less than this share of its (log) range", 0.0, 1.0},
      {"tune.seed", K::kInt, 1, "seed of the optimizer's own random numbers (CRS2, ISRES)", 0, 4294967295.0},
      {"tune.controller", K::kString, "VAE-HA", "the controller whose training and evaluation is the objective"},
      {"tune.validation", K::kStringList, json::array(),
       "scenarios of demos.index that each candidate's scenario evaluation uses instead of demos.use "
       "(must not overlap demos.use)"},
      {"tune.synthetic", K::kBool, false,
       "test objective: one tune_synthetic job per seed, a known function with its optimum at the schema defaults "
       "(paper Table I), instead of training and evaluation"},
      {"tune.objective.success", K::kFloat, 1.0, "objective weight of the success rate (random human modes)"},
      {"tune.objective.collision", K::kFloat, 0.0, "objective weight of the collision rate (random human modes)"},
      {"tune.objective.timeout", K::kFloat, 0.0, "objective weight of the timeout rate (random human modes)"},
      {"tune.objective.scenario_success", K::kFloat, 0.0,
       "objective weight of the success rate on the validation scenarios"},
      {"tune.objective.f_t_star_m", K::kFloat, -0.25,
       "objective weight of the mean deviation-aware Fréchet distance f(t*) on the validation scenarios, per metre"},
      {"tune.objective.frechet_m", K::kFloat, 0.0,
       "objective weight of the mean Fréchet distance on the validation scenarios, per metre"},
      {"tune.parameters.*.lower", K::kFloat, nullptr,
       "lower bound of a tuned parameter: lambda_rl, lambda_bc, lambda_ratio (lambda_rl/lambda_bc), lambda_scale "
       "(lambda_rl+lambda_bc), collision, goal, goal_demonstration, demonstration_state_bonus, timeout"},
      {"tune.parameters.*.upper", K::kFloat, nullptr, "upper bound of a tuned parameter"},
      {"tune.parameters.*.log", K::kBool, false, "search the parameter's logarithm (positive bounds only)"},
      {"tune.constraints.*.metric", K::kString, nullptr, "a metric of the evaluation that must stay at most at_most",
       {}, {}, {"success", "collision", "timeout", "scenario_success", "f_t_star_m", "frechet_m"}},
      {"tune.constraints.*.at_most", K::kFloat, nullptr, "the constraint's bound: metric <= at_most"},
  };
  return schema;
}

}  // namespace runner
