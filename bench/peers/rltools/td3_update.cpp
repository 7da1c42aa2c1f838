// Peer benchmark (issue 35): the TD3 update of RLtools (a header-only C++ RL
// library, not a dependency of pernav) at the shapes of our TD3+BC update
// (learn/src/td3.cpp, `learn_bench td3isa`), on OpenBLAS through RLtools's
// BLAS backend (RL_TOOLS_BACKEND_ENABLE_OPENBLAS), so that OPENBLAS_CORETYPE
// picks OpenBLAS's AVX2 (Haswell) or AVX-512 (SkylakeX) sgemm kernels.
// Built and run by run.sh beside this file; not part of the CMake build.
//
// Shapes as ours: state 37, action 2, actor and both critics 37(+2)-256-256-out
// (ReLU hidden, tanh actor output, identity critic output), batch 128 rows
// (ours: 64 experience + 64 demonstration rows), float32, Adam, polyak 0.995
// (tau 0.005), policy delay 2.
//
// Two updates are timed, interleaved in the same process:
//
//  "eq"  (equal work; the one to compare with ours): per call, one batch of
//        128 rows, the target actions and both target Q's evaluated ONCE,
//        then each critic trained (forward, MSE gradient, backward without
//        the input layer's dX, Adam); every 2nd call the actor trained
//        (RLtools's train_actor: actor forward, Q1 forward, Q1 dX down to its
//        input, actor backward, Adam) and then the three targets updated.
//        That is what our Td3Agent::update does per call. Built from
//        RLtools's own operations (evaluate, forward, backward, step,
//        train_actor, the target updates), only arranged as ours.
//  "lib" (RLtools's TD3 step as its loop does it, rl/algorithms/td3/loop/core
//        without the environment step): train_critic for each critic, which
//        re-evaluates the target actor and both target critics per critic,
//        so the target part is done twice per call (RLtools recomputes it;
//        ours computes it once); critic targets every 2nd call; actor and its
//        target every 2nd call. More dense work than ours: see the FLOP count
//        printed and in README.md; its updates/s can be compared per FLOP.
//
// Differences that remain in "eq" (none is a dense product):
//  - ours adds the behaviour-cloning term to the actor's gradient on the 64
//    demonstration rows (64 x 2 values) and reports losses; RLtools's
//    train_actor has no BC term.
//  - the batch here is gathered by this driver from two RLtools replay
//    buffers (64 + 64 rows, as ours) filled with random data: RLtools's own
//    gather_batch needs a full off-policy runner with an environment.
//  - RLtools's loop puts a td3_sampling layer (exploration noise, clamping)
//    after the actor; ours has none in the update, so it is left out here.
//  - this driver is built with -O3 -march=native (RLtools's own loops,
//    Adam, activations); the dense products are OpenBLAS's whatever the
//    flags. pernav is built by its CMake (Release).
//
// Output: one line per variant, parsed by run.sh:
//   rltools <variant> updates/s wall <median> cpu <median> mflop <x> gflops_cpu <y>
#include <rl_tools/operations/cpu_mux.h>
#include <rl_tools/nn/optimizers/adam/instance/operations_generic.h>
#include <rl_tools/nn/operations_cpu_mux.h>
#include <rl_tools/nn_models/mlp/operations_generic.h>
#include <rl_tools/nn_models/sequential/operations_generic.h>
#include <rl_tools/nn/optimizers/adam/operations_generic.h>
#include <rl_tools/rl/components/replay_buffer/operations_generic.h>
#include <rl_tools/rl/components/off_policy_runner/off_policy_runner.h>
#include <rl_tools/rl/components/off_policy_runner/operations_generic.h>
#include <rl_tools/rl/algorithms/td3/operations_generic.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

extern "C" char* openblas_get_corename(void);
extern "C" char* openblas_get_config(void);

namespace rlt = rl_tools;

namespace peer {

using DEVICE = rlt::devices::DEVICE_FACTORY<>;
using RNG = DEVICE::SPEC::RANDOM::ENGINE<>;
using T = float;
using TYPE_POLICY = rlt::numeric_types::Policy<T>;
using TI = typename DEVICE::index_t;

constexpr TI STATE_DIM = 37, ACTION_DIM = 2, HIDDEN = 256, NUM_LAYERS = 3;  // 3 dense layers: 2 hidden of 256
constexpr TI BATCH = 128, BATCH_EXPERIENCE = 64;
constexpr TI REPLAY_CAPACITY = 5000, DEMO_CAPACITY = 2000;  // as learn_bench's fill_td3

// Only the types the TD3 code reads from an environment; no environment runs.
struct Env {
  struct Observation {
    static constexpr TI DIM = STATE_DIM;
  };
  using ObservationPrivileged = Observation;
  static constexpr TI ACTION_DIM = peer::ACTION_DIM;
  static constexpr TI EPISODE_STEP_LIMIT = 1000;
};

struct Td3Parameters : rlt::rl::algorithms::td3::DefaultParameters<TYPE_POLICY, TI> {
  static constexpr TI ACTOR_BATCH_SIZE = BATCH;
  static constexpr TI CRITIC_BATCH_SIZE = BATCH;
  static constexpr TI CRITIC_TRAINING_INTERVAL = 1;
  static constexpr TI ACTOR_TRAINING_INTERVAL = 2;        // policy delay 2
  static constexpr TI CRITIC_TARGET_UPDATE_INTERVAL = 2;  // ours: all targets on the actor's calls
  static constexpr TI ACTOR_TARGET_UPDATE_INTERVAL = 2;
  static constexpr T ACTOR_POLYAK = 1.0 - 0.005;
  static constexpr T CRITIC_POLYAK = 1.0 - 0.005;
  static constexpr T TARGET_NEXT_ACTION_NOISE_STD = 0.05;  // ours: target_noise
  static constexpr T TARGET_NEXT_ACTION_NOISE_CLIP = 0.1;
};

using INPUT_SHAPE_ACTOR = rlt::tensor::Shape<TI, 1, BATCH, STATE_DIM>;
using INPUT_SHAPE_CRITIC = rlt::tensor::Shape<TI, 1, BATCH, STATE_DIM + ACTION_DIM>;
using ACTOR_MLP = rlt::nn_models::mlp::BindConfiguration<rlt::nn_models::mlp::Configuration<
    TYPE_POLICY, TI, ACTION_DIM, NUM_LAYERS, HIDDEN, rlt::nn::activation_functions::ActivationFunction::RELU,
    rlt::nn::activation_functions::ActivationFunction::TANH>>;
using CRITIC_MLP = rlt::nn_models::mlp::BindConfiguration<rlt::nn_models::mlp::Configuration<
    TYPE_POLICY, TI, 1, NUM_LAYERS, HIDDEN, rlt::nn::activation_functions::ActivationFunction::RELU,
    rlt::nn::activation_functions::ActivationFunction::IDENTITY>>;
template <typename CONTENT>
using Module = rlt::nn_models::sequential::Module<CONTENT>;
template <typename CAPABILITY>
using Actor = rlt::nn_models::sequential::Build<CAPABILITY, Module<ACTOR_MLP>, INPUT_SHAPE_ACTOR>;
template <typename CAPABILITY>
using Critic = rlt::nn_models::sequential::Build<CAPABILITY, Module<CRITIC_MLP>, INPUT_SHAPE_CRITIC>;
using GRADIENT = rlt::nn::capability::Gradient<rlt::nn::parameters::Adam, true>;
using FORWARD = rlt::nn::capability::Forward<true>;
using ACTOR_TYPE = Actor<GRADIENT>;
using ACTOR_TARGET_TYPE = Actor<FORWARD>;
using CRITIC_TYPE = Critic<GRADIENT>;
using CRITIC_TARGET_TYPE = Critic<FORWARD>;
using OPTIMIZER = rlt::nn::optimizers::Adam<rlt::nn::optimizers::adam::Specification<TYPE_POLICY, TI>>;
using TD3_SPEC = rlt::rl::algorithms::td3::Specification<TYPE_POLICY, TI, Env, ACTOR_TYPE, ACTOR_TARGET_TYPE,
                                                         CRITIC_TYPE, CRITIC_TARGET_TYPE, OPTIMIZER, Td3Parameters>;
using ACTOR_CRITIC = rlt::rl::algorithms::td3::ActorCritic<TD3_SPEC>;

// The batch type of RLtools's TD3 (a sequence of length 1, padded to 2: the
// next observation sits in the second step). The runner specification is
// only read for its types.
struct NoPolicies {};
struct RunnerParameters : rlt::rl::components::off_policy_runner::ParametersDefault<TYPE_POLICY, TI> {};
using RUNNER_SPEC =
    rlt::rl::components::off_policy_runner::Specification<TYPE_POLICY, TI, Env, NoPolicies, RunnerParameters>;
using BATCH_SPEC = rlt::rl::components::off_policy_runner::SequentialBatchSpecification<RUNNER_SPEC, 1, BATCH>;
using BATCH_TYPE = rlt::rl::components::off_policy_runner::SequentialBatch<BATCH_SPEC>;
template <TI CAPACITY>
using Replay = rlt::rl::components::ReplayBuffer<rlt::rl::components::replay_buffer::Specification<
    TYPE_POLICY, TI, STATE_DIM, STATE_DIM, false, ACTION_DIM, CAPACITY, true>>;

// Multiply-adds of the dense products, counted as learn_bench's
// td3_update_flops counts ours: per layer in x out x rows.
struct Flops {
  double ours_eq, lib;  // FLOP (2 per multiply-add) per update, averaged over the policy delay
};
Flops flops() {
  const double n = BATCH;
  const std::vector<double> actor{STATE_DIM, HIDDEN, HIDDEN, ACTION_DIM}, critic{STATE_DIM + ACTION_DIM, HIDDEN, HIDDEN, 1};
  auto sum = [&](const std::vector<double>& w, size_t from) {
    double s = 0;
    for (size_t i = from; i + 1 < w.size(); ++i) s += w[i] * w[i + 1] * n;
    return s;
  };
  const double fa = sum(actor, 0), fc = sum(critic, 0), dx_a = sum(actor, 1), dx_c = sum(critic, 1);
  const double targets = fa + 2 * fc;               // target actor, both target critics
  const double critics = 2 * (fc + fc + dx_c);      // each critic: forward, dW, dX above the input layer
  const double actor_phase = fa + fc + fc + fa + dx_a;  // actor fwd, Q1 fwd, Q1 dX (all layers), actor dW + dX
  return {2.0 * (targets + critics + actor_phase / 2), 2.0 * (2 * targets + critics + actor_phase / 2)};
}

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t k = v.size();
  return k % 2 ? v[k / 2] : 0.5 * (v[k / 2 - 1] + v[k / 2]);
}

struct Bench {
  DEVICE device;
  RNG rng;
  ACTOR_CRITIC ac;
  BATCH_TYPE batch;
  Replay<REPLAY_CAPACITY> replay;
  Replay<DEMO_CAPACITY> demos;
  rlt::rl::algorithms::td3::CriticTrainingBuffers<rlt::rl::algorithms::td3::CriticTrainingBuffersSpecification<TD3_SPEC>>
      critic_training;
  rlt::rl::algorithms::td3::ActorTrainingBuffers<rlt::rl::algorithms::td3::ActorTrainingBuffersSpecification<TD3_SPEC>>
      actor_training;
  CRITIC_TYPE::Buffer<true> critic_buffers[2];
  CRITIC_TARGET_TYPE::Buffer<true> critic_target_buffers[2];
  ACTOR_TYPE::Buffer<true> actor_buffers[2];
  ACTOR_TYPE::Buffer<true> actor_target_buffers[2];
  long calls = 0;

  explicit Bench(TI seed) {
    rlt::init(device);
    rlt::malloc(device, rng);
    rlt::init(device, rng, seed);
    rlt::malloc(device, ac);
    rlt::init(device, ac, rng);
    rlt::malloc(device, batch);
    rlt::malloc(device, replay);
    rlt::init(device, replay);
    rlt::malloc(device, demos);
    rlt::init(device, demos);
    rlt::malloc(device, critic_training);
    rlt::malloc(device, actor_training);
    for (int i = 0; i < 2; ++i) {
      rlt::malloc(device, critic_buffers[i]);
      rlt::malloc(device, critic_target_buffers[i]);
      rlt::malloc(device, actor_buffers[i]);
      rlt::malloc(device, actor_target_buffers[i]);
    }
    fill(replay);
    fill(demos);
    // Every row is one whole transition: the masks are the same each batch.
    for (TI i = 0; i < BATCH; ++i) {
      rlt::set(device, batch.final_step_mask, true, 0, i, 0);
      rlt::set(device, batch.reset, true, 0, i, 0);
      rlt::set(device, batch.next_final_step_mask_base, false, 0, i, 0);
      rlt::set(device, batch.next_final_step_mask_base, true, 1, i, 0);
      rlt::set(device, batch.next_reset_base, true, 0, i, 0);
      rlt::set(device, batch.next_reset_base, true, 1, i, 0);
    }
  }

  // Random transitions: states N(0, 1), actions U(-1, 1), rewards N(0, 1),
  // 5 % terminal, as learn_bench fills ours.
  template <typename RB>
  void fill(RB& rb) {
    for (TI r = 0; r < RB::CAPACITY; ++r) {
      for (TI d = 0; d < STATE_DIM; ++d) {
        rlt::set(rb.observations, r, d, rlt::random::normal_distribution::sample(device.random, T(0), T(1), rng));
        rlt::set(rb.next_observations, r, d, rlt::random::normal_distribution::sample(device.random, T(0), T(1), rng));
      }
      for (TI a = 0; a < ACTION_DIM; ++a)
        rlt::set(rb.actions, r, a, rlt::random::uniform_real_distribution(device.random, T(-1), T(1), rng));
      rlt::set(rb.rewards, r, 0, rlt::random::normal_distribution::sample(device.random, T(0), T(1), rng));
      rlt::set(rb.terminated, r, 0, T(rlt::random::uniform_real_distribution(device.random, T(0), T(1), rng) < T(0.05)));
      rlt::set(rb.truncated, r, 0, T(1));
    }
    rb.position = 0;
    rb.full = true;
  }

  // Rows [from, to) of the batch drawn uniformly from rb (our sample_into).
  template <typename RB>
  void gather(RB& rb, TI from, TI to) {
    for (TI i = from; i < to; ++i) {
      const TI k = rlt::random::uniform_int_distribution(device.random, TI(0), TI(RB::CAPACITY - 1), rng);
      for (TI d = 0; d < STATE_DIM; ++d) {
        rlt::set(device, batch.observations_base, rlt::get(rb.observations, k, d), 0, i, d);
        rlt::set(device, batch.observations_base, rlt::get(rb.next_observations, k, d), 1, i, d);
      }
      for (TI a = 0; a < ACTION_DIM; ++a) {
        rlt::set(device, batch.actions_base, rlt::get(rb.actions, k, a), 0, i, a);
        rlt::set(device, batch.actions_base, T(0), 1, i, a);
      }
      rlt::set(device, batch.rewards, rlt::get(rb.rewards, k, 0), 0, i, 0);
      rlt::set(device, batch.terminated, rlt::get(rb.terminated, k, 0) != T(0), 0, i, 0);
    }
  }

  void new_batch() {
    gather(replay, 0, BATCH_EXPERIENCE);
    gather(demos, BATCH_EXPERIENCE, BATCH);
    auto noise = rlt::matrix_view(device, critic_training.target_next_action_noise);
    rlt::target_action_noise(device, ac, noise, rng);
  }

  // RLtools's TD3 step (its loop, less the environment): targets per critic.
  void update_lib() {
    const bool actor_call = calls % 2 == 0;
    new_batch();
    for (int c = 0; c < 2; ++c)
      rlt::train_critic(device, ac, ac.critics[c], batch, ac.critic_optimizers[c], actor_buffers[c],
                        actor_target_buffers[c], critic_buffers[c], critic_target_buffers[c], critic_training, rng);
    if (actor_call) {
      rlt::update_critic_targets(device, ac);
      rlt::train_actor(device, ac, batch, ac.actor_optimizer, actor_buffers[0], critic_buffers[0], actor_training,
                       rng);
      rlt::update_actor_target(device, ac);
    }
    ++calls;
  }

  // The same work as our Td3Agent::update: targets once per call.
  void update_eq() {
    const bool actor_call = calls % 2 == 0;
    new_batch();
    auto& tb = critic_training;
    rlt::evaluate(device, ac.actor_target, batch.observations_next, tb.next_actions, actor_target_buffers[0], rng);
    rlt::noisy_next_actions(device, tb);
    rlt::mask_actions(device, batch.actions_next, tb.next_actions, batch.next_final_step_mask, true);
    rlt::copy(device, device, batch.observations_privileged_next, tb.next_observations);
    rlt::evaluate(device, ac.critics_target[0], tb.next_state_action_value_input, tb.next_state_action_value_critic_1,
                  critic_target_buffers[0], rng);
    rlt::evaluate(device, ac.critics_target[1], tb.next_state_action_value_input, tb.next_state_action_value_critic_2,
                  critic_target_buffers[1], rng);
    rlt::target_action_values(device, ac, batch, tb);
    for (int c = 0; c < 2; ++c) {
      auto& critic = ac.critics[c];
      rlt::zero_gradient(device, critic);
      rlt::forward(device, critic, batch.observations_and_actions_current, critic_buffers[c], rng);
      auto q = rlt::output(device, critic);
      auto q_m = rlt::matrix_view(device, q);
      auto y_m = rlt::matrix_view(device, tb.target_action_value);
      auto dq_m = rlt::matrix_view(device, tb.d_output);
      rlt::nn::loss_functions::mse::gradient(device, q_m, y_m, dq_m, T(1));
      rlt::backward(device, critic, batch.observations_and_actions_current, tb.d_output, critic_buffers[c]);
      rlt::step(device, ac.critic_optimizers[c], critic);
    }
    if (actor_call) {
      rlt::train_actor(device, ac, batch, ac.actor_optimizer, actor_buffers[0], critic_buffers[0], actor_training,
                       rng);
      rlt::update_actor_target(device, ac);
      rlt::update_critic_targets(device, ac);
    }
    ++calls;
  }

  T checksum() {
    auto q = rlt::output(device, ac.critics[0]);
    T s = 0;
    for (TI i = 0; i < BATCH; ++i) s += rlt::get(device, q, 0, i, 0);
    return s;
  }
};

}  // namespace peer

int main(int argc, char** argv) {
  // td3_update [rounds] [updates per block] [eq|lib|both]
  const int rounds = argc > 1 ? std::atoi(argv[1]) : 15;
  int per_block = argc > 2 ? std::atoi(argv[2]) : 40;
  const std::string which = argc > 3 ? argv[3] : "both";
  if (rounds < 1 || per_block < 2) {
    std::fprintf(stderr, "usage: td3_update [rounds>=1] [updates per block>=2, even] [eq|lib|both]\n");
    return 2;
  }
  per_block += per_block % 2;  // whole policy-delay periods in each block
  std::vector<std::string> variants;
  if (which == "eq" || which == "both") variants.push_back("eq");
  if (which == "lib" || which == "both") variants.push_back("lib");
  if (variants.empty()) {
    std::fprintf(stderr, "td3_update: unknown variant '%s'\n", which.c_str());
    return 2;
  }
  const char* ct = std::getenv("OPENBLAS_CORETYPE");
  std::printf("openblas core %s (OPENBLAS_CORETYPE=%s), config: %s\n", openblas_get_corename(), ct ? ct : "unset",
              openblas_get_config());
  const peer::Flops fl = peer::flops();
  std::printf("dense products per update: eq %.1f MFLOP, lib %.1f MFLOP (batch 128, 256-256, state 37, delay 2)\n",
              fl.ours_eq * 1e-6, fl.lib * 1e-6);

  std::vector<peer::Bench*> benches;
  for (size_t v = 0; v < variants.size(); ++v) {
    benches.push_back(new peer::Bench(peer::TI(1 + v)));
    for (int k = 0; k < 20; ++k) variants[v] == "eq" ? benches[v]->update_eq() : benches[v]->update_lib();  // warm-up
  }
  std::vector<std::vector<double>> wall(variants.size()), cpu(variants.size());
  using Clock = std::chrono::steady_clock;
  for (int r = 0; r < rounds; ++r)
    for (size_t v = 0; v < variants.size(); ++v) {
      peer::Bench& b = *benches[v];
      const bool eq = variants[v] == "eq";
      const auto t0 = Clock::now();
      const double c0 = peer::thread_cpu_s();
      for (int i = 0; i < per_block; ++i) eq ? b.update_eq() : b.update_lib();
      const double c = peer::thread_cpu_s() - c0;
      const double w = std::chrono::duration<double>(Clock::now() - t0).count();
      wall[v].push_back(per_block / w);
      cpu[v].push_back(per_block / c);
    }
  for (size_t v = 0; v < variants.size(); ++v) {
    const double mw = peer::median(wall[v]), mc = peer::median(cpu[v]);
    const double f = variants[v] == "eq" ? fl.ours_eq : fl.lib;
    std::printf("rltools %-3s updates/s wall %9.1f cpu %9.1f mflop %.1f gflops_cpu %.1f (median of %d blocks of %d; "
                "checksum %g)\n",
                variants[v].c_str(), mw, mc, f * 1e-6, mc * f * 1e-9, rounds, per_block,
                double(benches[v]->checksum()));
  }
  return 0;
}
