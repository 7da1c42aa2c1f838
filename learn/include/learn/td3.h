// TD3 (Fujimoto et al. 2018) with the behaviour-cloning actor loss of Nair et
// al. 2018, as the paper's Sec. III-A and Table I use it:
//   grad J_total = lambda_RL * grad J - lambda_BC * grad L_BC,
//   L_BC = sum over the demo batch of ||pi(s_i) - a_i||^2.
// J is the mean of Q1(s, pi(s)) over the union of the experience and the
// demonstration batch; the critics also train on that union. lambda_BC = 0
// (or an empty demonstration buffer and batch_demo = 0) is plain TD3.
//
// Not in the paper (issue 14's diagnosis, docs/diagnosis.md): batch_collision
// > 0 adds that many rows to every batch, drawn from a second buffer that
// holds only the experience's collision transitions, so that the critics see
// the rare -c/2 targets more often than their share of the replay.
// critic_layer_norm normalizes the critics' hidden layers (HiddenNorm::Layer
// in learn/nn.h), theirs only: the actor, and so a policy's actions, are the
// plain MLP's. n_step > 1 lets the buffers hold n-step transitions
// (Transition::steps up to n_step): the runner sums their rewards, and the
// target bootstraps with gamma^steps. The agent does not form them: it has
// no episodes, only transitions.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "common/rng.h"
#include "learn/buffers.h"
#include "learn/nn.h"

namespace learn {

struct Td3Config {
  int state_dim = 37;
  int action_dim = 2;
  std::vector<int> hidden{256, 256};  // actor and both critics
  bool critic_layer_norm = false;     // not in the paper
  double lr_actor = 1e-4, lr_critic = 8e-4;
  double gamma = 0.99, tau = 0.005;
  int n_step = 1;  // the longest transition the buffers take (1: one-step TD3, as the paper)
  int policy_delay = 2;
  double target_noise = 0.05, target_noise_clip = 0.1;
  double exploration_noise = 0.2;
  double lambda_rl = 30.0 / 4.0, lambda_bc = 10.0 / 4.0;
  bool q_filter = false;  // BC only where Q1(s, a_demo) > Q1(s, pi(s))
  int batch_experience = 64, batch_demo = 64;
  int batch_collision = 0;  // 0: the collision buffer is neither filled, sampled nor saved
  size_t replay_capacity = 200000;  // of the experience and of the collision buffer
  size_t demo_capacity = 200000;
  uint64_t seed = 1;  // network init and the update stream (sampling, target noise)
  // The actor's and critics' products (learn/nn.h, learn/kernels.h): the
  // fixed-order kernels, the same bits with AVX2 and AVX-512 (Eigen's are
  // other bits). Not a checkpoint record (the weights' shapes do not depend
  // on it), but it changes the results' bits.
  DenseKernel dense_kernel = DenseKernel::FixedOrder;
};

struct Td3UpdateStats {
  double critic_loss = 0;   // mean over both critics
  double q_mean = 0;        // mean Q1(s, a) over the batch
  bool actor_updated = false;
  double actor_loss = 0;    // -lambda_RL * J + lambda_BC * L_BC (when updated)
  double bc_loss = 0;       // L_BC summed over the (filtered) demo rows
  double q_filter_pass = 0; // fraction of demo rows the Q-filter kept
};

class Td3Agent {
 public:
  explicit Td3Agent(const Td3Config& config);
  Td3Agent(const Td3Agent&) = delete;  // the optimizers point into the networks
  Td3Agent& operator=(const Td3Agent&) = delete;

  // pi(s) in [-1, 1]^A; with `exploration`, adds N(0, exploration_noise) per
  // component and clips back to [-1, 1].
  std::vector<float> act(std::span<const float> state, common::Rng* exploration = nullptr);
  MatF act_batch(const MatF& states);  // no noise, one column per state
  // Uniform in [-1, 1]^A: the warm-up steps before training.
  std::vector<float> random_action(common::Rng& rng) const;

  // A collision transition also goes to the collision buffer when
  // batch_collision > 0.
  void add_experience(const Transition& t, bool is_collision = false);
  void add_demonstration(const Transition& t) { demos_.add(t); }
  // One TD3 update (critics every call, actor and targets every policy_delay
  // calls). Needs a non-empty replay buffer; the demo batch is drawn only
  // when batch_demo > 0 and the demonstration buffer is not empty, the
  // collision rows likewise. Batch columns: experience, collisions, demos.
  Td3UpdateStats update();

  // Everything that determines the future: networks, targets, optimizers,
  // update count, update RNG, replay and demonstration buffers.
  void save(const std::filesystem::path& path) const;
  void load(const std::filesystem::path& path);  // config must match
  // The actor alone (its shape record and weights): a policy to evaluate,
  // e.g. the best validation's, not a training to resume.
  void save_actor(const std::filesystem::path& path) const;
  void load_actor(const std::filesystem::path& path);  // config must match
  uint64_t weight_hash();  // actor, critics and their targets
  uint64_t state_hash();   // weight_hash + optimizer moments + buffers + RNG

  const Td3Config& config() const { return config_; }
  const TransitionBuffer& replay() const { return replay_; }
  const TransitionBuffer& demonstrations() const { return demos_; }
  const TransitionBuffer& collisions() const { return collisions_; }
  int64_t updates() const { return updates_; }
  // Q1 and Q2 of (state, action) columns, for analysis and tests.
  std::pair<MatF, MatF> q_values(const MatF& states, const MatF& actions);

 private:
  ParamList<float> all_params();
  Td3Config config_;
  common::Rng init_rng_;
  Mlp<float> actor_, critic1_, critic2_;
  Mlp<float> actor_target_, critic1_target_, critic2_target_;
  Adam<float> actor_opt_, critic1_opt_, critic2_opt_;
  TransitionBuffer replay_, demos_, collisions_;
  std::vector<float> discounts_;  // [k]: gamma^k, the target's weight on a k-step transition's bootstrap
  common::Rng update_rng_;
  int64_t updates_ = 0;
  TransitionBatch batch_;
};

}  // namespace learn
