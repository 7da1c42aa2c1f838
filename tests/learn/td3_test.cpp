// TD3 and TD3+BC must learn: a point robot reaching a goal, a scripted policy
// cloned from demonstrations, and an exact resume from a checkpoint.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "common/hash.h"
#include "learn/checkpoint.h"
#include "learn/td3.h"

namespace {

// A point robot in the plane; the goal is the origin. Actions are velocities
// (0.1 m per step per unit action); reward -|p'| every step; episodes last 30
// steps and the last one is a terminal (timeout as a true terminal, as in
// the paper's reward).
struct PointEnv {
  static constexpr int kHorizon = 30;
  float x = 0, y = 0;
  int t = 0;
  void reset(common::Rng& rng) {
    x = float(rng.uniform(-1, 1));
    y = float(rng.uniform(-1, 1));
    t = 0;
  }
  std::vector<float> state() const { return {x, y}; }
  // Returns (reward, done).
  std::pair<float, bool> step(std::span<const float> a) {
    x = std::clamp(x + 0.1f * std::clamp(a[0], -1.0f, 1.0f), -1.5f, 1.5f);
    y = std::clamp(y + 0.1f * std::clamp(a[1], -1.0f, 1.0f), -1.5f, 1.5f);
    ++t;
    return {-std::sqrt(x * x + y * y), t >= kHorizon};
  }
};

learn::Td3Config point_config() {
  learn::Td3Config c;
  c.state_dim = 2;
  c.hidden = {64, 64};
  c.lr_actor = 1e-3;
  c.lr_critic = 1e-3;
  c.gamma = 0.9;
  c.batch_demo = 0;
  c.lambda_bc = 0;  // plain TD3 (the VAE-ND configuration)
  c.replay_capacity = 20000;
  c.seed = 11;
  return c;
}

// Runs `steps` environment steps with one update per step after `warmup`
// random steps; env and exploration stream are the caller's. An episode's
// end counts as a collision (it reaches the collision buffer only when
// batch_collision > 0).
void train(learn::Td3Agent& agent, PointEnv& env, common::Rng& rng, int steps, int warmup, int64_t& step_count) {
  for (int k = 0; k < steps; ++k, ++step_count) {
    const std::vector<float> s = env.state();
    const std::vector<float> a = step_count < warmup ? agent.random_action(rng) : agent.act(s, &rng);
    const auto [r, done] = env.step(a);
    const std::vector<float> s2 = env.state();
    agent.add_experience({s, a, r, s2, done}, done);
    if (done) env.reset(rng);
    if (step_count >= warmup) agent.update();
  }
}

double evaluate(learn::Td3Agent& agent, int episodes) {
  common::Rng rng(99, "test.td3.eval");
  double total = 0;
  for (int e = 0; e < episodes; ++e) {
    PointEnv env;
    env.reset(rng);
    bool done = false;
    while (!done) {
      const auto [r, d] = env.step(agent.act(env.state()));
      total += r;
      done = d;
    }
  }
  return total / episodes;
}

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("pernav_learn_" + std::to_string(::getpid()) + "_" + name);
}

// 4000 steps of the point task (500 warm-up), then the mean return of 20 episodes.
double return_after_point_training(learn::Td3Agent& agent) {
  common::Rng rng(11, "test.td3.env");
  PointEnv env;
  env.reset(rng);
  int64_t steps = 0;
  train(agent, env, rng, 4000, 500, steps);
  return evaluate(agent, 20);
}

TEST(Td3, SolvesPointReaching) {
  learn::Td3Agent agent(point_config());
  const double before = evaluate(agent, 20);
  const double after = return_after_point_training(agent);
  // Standing still returns about -23; driving straight to the goal about -3.
  std::printf("point reaching mean return: before %.2f, after %.2f\n", before, after);
  EXPECT_GT(after, -5.0);
}

TEST(Td3, SolvesPointReachingWithLayerNormalizedCritics) {
  learn::Td3Config c = point_config();
  c.critic_layer_norm = true;
  learn::Td3Agent agent(c);
  const double after = return_after_point_training(agent);
  std::printf("point reaching mean return with layer-normalized critics: %.2f\n", after);
  EXPECT_GT(after, -5.0);
  // Untrained, the two share every weight (the normalization has none) and
  // the actor, but not the critics' values.
  learn::Td3Agent fresh_normalized(c), fresh_plain(point_config());
  EXPECT_EQ(fresh_normalized.weight_hash(), fresh_plain.weight_hash());
  const learn::MatF state = learn::MatF::Constant(2, 1, 0.5f), action = learn::MatF::Constant(2, 1, 0.1f);
  EXPECT_EQ(fresh_normalized.act_batch(state), fresh_plain.act_batch(state));
  EXPECT_NE(fresh_normalized.q_values(state, action).first(0, 0), fresh_plain.q_values(state, action).first(0, 0));
}

TEST(Td3, ACheckpointNamesACriticNormalizationThatDiffers) {
  learn::Td3Config c = point_config();
  c.critic_layer_norm = true;
  const std::filesystem::path path = temp_path("td3-norm.ckpt");
  learn::Td3Agent(c).save(path);
  learn::Td3Agent plain(point_config());
  try {
    plain.load(path);
    ADD_FAILURE() << "a checkpoint with layer-normalized critics loaded into plain critics";
  } catch (const learn::CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("config.critic_layer_norm"), std::string::npos) << e.what();
  }
  learn::Td3Agent(point_config()).save(path);
  learn::Td3Agent normalized(c);
  EXPECT_THROW(normalized.load(path), learn::CheckpointError);
  std::filesystem::remove(path);
}

// A state that leads back to itself with reward 1 is worth 1 / (1 - gamma^k)
// when each transition spans k steps: the target bootstraps with gamma^k.
TEST(Td3, MultiStepTransitionsBootstrapWithGammaToTheirSteps) {
  learn::Td3Config c = point_config();
  c.gamma = 0.5;
  c.n_step = 2;
  learn::Td3Agent agent(c);
  common::Rng rng(3, "test.td3.nstep");
  for (int k = 0; k < 2000; ++k) {
    const std::vector<float> s{float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1))};
    agent.add_experience({s, agent.random_action(rng), 1.0f, s, false, s[0] > 0 ? 2 : 1});
  }
  for (int k = 0; k < 4000; ++k) agent.update();
  const learn::MatF states = (learn::MatF(2, 2) << 0.7f, -0.7f, 0.3f, 0.3f).finished();
  const learn::MatF q = agent.q_values(states, agent.act_batch(states)).first;
  std::printf("Q of a two-step self-loop %.3f (1/(1-0.25) = 1.333), of a one-step one %.3f (2)\n", q(0, 0), q(0, 1));
  EXPECT_NEAR(q(0, 0), 4.0 / 3.0, 0.15);
  EXPECT_NEAR(q(0, 1), 2.0, 0.15);
}

TEST(Td3, MultiStepBuffersAreCheckpointedAndBounded) {
  learn::Td3Config c = point_config();
  c.n_step = 3;
  learn::Td3Agent agent(c);
  const std::vector<float> s{0.1f, 0.2f}, a{0.5f, -0.5f};
  for (int steps = 1; steps <= 3; ++steps) agent.add_experience({s, a, 0.5f, s, false, steps});
  EXPECT_THROW(agent.add_experience({s, a, 0.5f, s, false, 4}), std::invalid_argument);
  EXPECT_THROW(agent.add_experience({s, a, 0.5f, s, false, 0}), std::invalid_argument);
  const std::filesystem::path path = temp_path("td3-nstep.ckpt");
  agent.save(path);
  learn::Td3Agent restored(c);
  restored.load(path);
  EXPECT_EQ(restored.state_hash(), agent.state_hash());
  learn::Td3Agent one_step(point_config());
  try {
    one_step.load(path);
    ADD_FAILURE() << "a checkpoint of 3-step transitions loaded into a one-step agent";
  } catch (const learn::CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("config.n_step"), std::string::npos) << e.what();
  }
  // The steps are part of the content: the same transitions as one-step ones hash differently.
  learn::Td3Agent flat(c);
  for (int k = 0; k < 3; ++k) flat.add_experience({s, a, 0.5f, s, false, 1});
  EXPECT_NE(flat.state_hash(), agent.state_hash());
  std::filesystem::remove(path);
}

TEST(Td3, AnActorCheckpointCarriesThePolicyAlone) {
  learn::Td3Config c = point_config();
  learn::Td3Agent trained(c);
  common::Rng rng(11, "test.td3.env");
  PointEnv env;
  env.reset(rng);
  int64_t steps = 0;
  train(trained, env, rng, 600, 200, steps);
  const std::filesystem::path path = temp_path("td3-actor.ckpt");
  trained.save_actor(path);
  learn::Td3Agent fresh(c);
  const std::vector<float> probe{0.3f, -0.7f};
  ASSERT_NE(fresh.act(probe), trained.act(probe));
  fresh.load_actor(path);
  EXPECT_EQ(fresh.act(probe), trained.act(probe));
  learn::Td3Config wider = c;
  wider.hidden = {64, 32};
  learn::Td3Agent other(wider);
  EXPECT_THROW(other.load_actor(path), learn::CheckpointError);
  EXPECT_THROW(other.load(path), learn::CheckpointError);  // not a whole agent
  std::filesystem::remove(path);
}

TEST(Td3, BehaviourCloningAloneReproducesAScriptedPolicy) {
  learn::Td3Config c = point_config();
  c.lambda_rl = 0;
  c.lambda_bc = 2.5;
  c.batch_demo = 64;
  learn::Td3Agent agent(c);
  auto scripted = [](float x, float y) {
    return std::vector<float>{std::clamp(-3 * x + 0.5f * y, -1.0f, 1.0f), std::clamp(-2 * y, -1.0f, 1.0f)};
  };
  common::Rng rng(5, "test.td3.bc");
  for (int k = 0; k < 2000; ++k) {
    const std::vector<float> s{float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1))};
    const std::vector<float> a = scripted(s[0], s[1]);
    const std::vector<float> s2{s[0] + 0.1f * a[0], s[1] + 0.1f * a[1]};
    agent.add_demonstration({s, a, 0.1f, s2, false});
    // Experience from a random policy: it must not matter with lambda_RL = 0.
    const std::vector<float> ar = agent.random_action(rng);
    agent.add_experience({s, ar, -1.0f, s2, false});
  }
  learn::Td3UpdateStats st;
  for (int k = 0; k < 3000; ++k) st = agent.update();
  EXPECT_TRUE(st.actor_updated);
  double err = 0;
  common::Rng test_rng(6, "test.td3.bc.eval");
  const int n = 200;
  for (int k = 0; k < n; ++k) {
    const float x = float(test_rng.uniform(-1, 1)), y = float(test_rng.uniform(-1, 1));
    const std::vector<float> a = agent.act(std::vector<float>{x, y});
    const std::vector<float> want = scripted(x, y);
    err += std::abs(a[0] - want[0]) + std::abs(a[1] - want[1]);
  }
  err /= 2 * n;
  std::printf("BC mean absolute action error: %.4f (final L_BC %.3f over 64 rows)\n", err, st.bc_loss);
  EXPECT_LT(err, 0.05);
}

TEST(Td3, BehaviourCloningWithTableOneWeightsLearnsFromGoodDemonstrations) {
  // The paper's combination (lambda_RL 30/4, lambda_BC 10/4, lr 1e-4 / 8e-4,
  // batches 64 + 64) with a good demonstrator solves the task in 1,000 updates.
  learn::Td3Config c = point_config();
  c.lambda_rl = 30.0 / 4.0;
  c.lambda_bc = 10.0 / 4.0;
  c.lr_actor = 1e-4;
  c.lr_critic = 8e-4;
  c.batch_demo = 64;
  learn::Td3Agent agent(c);
  common::Rng rng(21, "test.td3.tableone");
  for (int k = 0; k < 1000; ++k) {
    const std::vector<float> s{float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1))};
    const std::vector<float> a{std::clamp(-10 * s[0], -1.0f, 1.0f), std::clamp(-10 * s[1], -1.0f, 1.0f)};
    const std::vector<float> s2{s[0] + 0.1f * a[0], s[1] + 0.1f * a[1]};
    agent.add_demonstration({s, a, -std::sqrt(s2[0] * s2[0] + s2[1] * s2[1]), s2, false});
  }
  PointEnv env;
  env.reset(rng);
  int64_t steps = 0;
  train(agent, env, rng, 1500, 500, steps);
  const double after = evaluate(agent, 20);
  std::printf("TD3+BC (Table I weights), 1000 updates: return %.2f\n", after);
  EXPECT_GT(after, -5.0);
}

// Demonstrations that drive AWAY from the goal. Without the Q-filter the
// agent clones them; with it, the critic's judgement drops them and the agent
// still solves the task. (lambda_BC = 0.25 here: L_BC is a sum over 64 rows,
// so at 2.5 the early, unfiltered cloning outweighs the RL term for long.)
double run_with_bad_demos(bool q_filter, double* pass_rate) {
  learn::Td3Config c = point_config();
  c.lambda_bc = 0.25;
  c.batch_demo = 64;
  c.q_filter = q_filter;
  learn::Td3Agent agent(c);
  common::Rng rng(12, "test.td3.qfilter");
  for (int k = 0; k < 1000; ++k) {
    const std::vector<float> s{float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1))};
    const std::vector<float> a{s[0] > 0 ? 1.0f : -1.0f, s[1] > 0 ? 1.0f : -1.0f};
    const std::vector<float> s2{s[0] + 0.1f * a[0], s[1] + 0.1f * a[1]};
    agent.add_demonstration({s, a, -std::sqrt(s2[0] * s2[0] + s2[1] * s2[1]), s2, false});
  }
  PointEnv env;
  env.reset(rng);
  int64_t steps = 0;
  train(agent, env, rng, 4000, 500, steps);
  double pass = 0;
  for (int k = 0; k < 20; ++k) {
    const learn::Td3UpdateStats st = agent.update();
    if (st.actor_updated) pass += st.q_filter_pass / 10;
  }
  *pass_rate = pass;
  return evaluate(agent, 20);
}

TEST(Td3, QFilterRejectsDemonstrationsWorseThanThePolicy) {
  double pass_filtered = 0, pass_plain = 0;
  const double filtered = run_with_bad_demos(true, &pass_filtered);
  const double plain = run_with_bad_demos(false, &pass_plain);
  std::printf("bad demos: with Q-filter return %.2f (pass rate %.3f); without %.2f\n", filtered, pass_filtered, plain);
  EXPECT_LT(pass_filtered, 0.2);
  EXPECT_GT(filtered, -5.0);
  EXPECT_LT(plain, -20.0);  // the filter is what saves it
}

// A replay of 2000 safe terminal transitions (target 0) and 20 collisions
// (target -5) near one corner. Q1 at the collisions after 400 critic updates.
double q_at_rare_collisions(int batch_collision, size_t* collisions_kept) {
  learn::Td3Config c = point_config();
  c.batch_collision = batch_collision;
  learn::Td3Agent agent(c);
  common::Rng rng(5, "test.td3.collisions");
  learn::MatF s(2, 20), a(2, 20);
  for (int k = 0; k < 2000; ++k) {
    const std::vector<float> state{float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1))};
    const std::vector<float> action = agent.random_action(rng);
    agent.add_experience({state, action, 0.0f, state, true});
    if (k % 100 != 0) continue;
    const std::vector<float> near{float(rng.uniform(0.8, 1.0)), float(rng.uniform(0.8, 1.0))};
    s.col(k / 100) << near[0], near[1];
    a.col(k / 100) << action[0], action[1];
    agent.add_experience({near, action, -5.0f, near, true}, true);
  }
  for (int k = 0; k < 400; ++k) agent.update();
  *collisions_kept = agent.collisions().size();
  return double(agent.q_values(s, a).first.mean());
}

TEST(Td3, OversampledCollisionsTeachTheCriticTheirPenalty) {
  size_t kept_plain = 0, kept_oversampled = 0;
  const double plain = q_at_rare_collisions(0, &kept_plain);
  const double oversampled = q_at_rare_collisions(16, &kept_oversampled);
  std::printf("Q1 at 20 collisions among 2020 transitions (target -5): %.2f uniform, %.2f with 16 collision rows\n",
              plain, oversampled);
  EXPECT_EQ(kept_plain, 0u);  // batch_collision = 0 keeps no second buffer
  EXPECT_EQ(kept_oversampled, 20u);
  EXPECT_LT(oversampled, -3.0);
  EXPECT_LT(oversampled, plain - 1.0);
}

TEST(Td3, ResumeFromCheckpointIsBitIdentical) {
  learn::Td3Config c = point_config();
  c.batch_demo = 16;
  c.lambda_bc = 1.0;
  c.q_filter = true;
  c.batch_collision = 8;
  auto add_demos = [](learn::Td3Agent& agent) {
    common::Rng rng(3, "test.td3.resume.demos");
    for (int k = 0; k < 300; ++k) {
      const std::vector<float> s{float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1))};
      const std::vector<float> a{-s[0], -s[1]};
      agent.add_demonstration({s, a, 0.1f, s, k % 30 == 29});
    }
  };
  const int n = 700, m = 300, warmup = 200;
  // Uninterrupted.
  learn::Td3Agent full(c);
  add_demos(full);
  common::Rng rng_full(4, "test.td3.resume.env");
  PointEnv env_full;
  env_full.reset(rng_full);
  int64_t steps_full = 0;
  train(full, env_full, rng_full, n + m, warmup, steps_full);

  // Interrupted after n steps; the runner keeps its own env and stream.
  const std::filesystem::path path = temp_path("td3.ckpt");
  common::Rng rng_part(4, "test.td3.resume.env");
  PointEnv env_part;
  env_part.reset(rng_part);
  int64_t steps_part = 0;
  {
    learn::Td3Agent first(c);
    add_demos(first);
    train(first, env_part, rng_part, n, warmup, steps_part);
    first.save(path);
  }
  learn::Td3Agent resumed(c);  // fresh, empty buffers
  resumed.load(path);
  train(resumed, env_part, rng_part, m, warmup, steps_part);
  std::filesystem::remove(path);

  EXPECT_EQ(resumed.updates(), full.updates());
  EXPECT_EQ(resumed.replay().hash(), full.replay().hash());
  EXPECT_GT(full.collisions().size(), 0u);
  EXPECT_EQ(resumed.collisions().hash(), full.collisions().hash());
  EXPECT_EQ(resumed.weight_hash(), full.weight_hash());
  EXPECT_EQ(resumed.state_hash(), full.state_hash());
  // and the actions agree bit for bit
  const std::vector<float> probe{0.3f, -0.7f};
  EXPECT_EQ(resumed.act(probe), full.act(probe));
}

TEST(Td3, GoldenWeightHash) {
  // A short seeded run at the paper's sizes (256-256, 64 + 64). Update the
  // constant on purpose only: PERNAV_PRINT_GOLDEN=1 prints the current value.
  learn::Td3Config c;
  c.state_dim = 6;
  c.seed = 2023;
  learn::Td3Agent agent(c);
  common::Rng rng(2023, "test.td3.golden");
  for (int k = 0; k < 300; ++k) {
    std::vector<float> s(6), s2(6);
    for (float& x : s) x = float(rng.uniform(-1, 1));
    for (float& x : s2) x = float(rng.uniform(-1, 1));
    const std::vector<float> a = agent.random_action(rng);
    agent.add_experience({s, a, float(rng.normal()), s2, rng.bernoulli(0.1)});
    if (k < 100) agent.add_demonstration({s, a, 1.0f, s2, false});
  }
  for (int k = 0; k < 20; ++k) agent.update();
  const uint64_t h = agent.state_hash();
  if (std::getenv("PERNAV_PRINT_GOLDEN")) std::printf("GOLDEN td3 state hash: %s\n", common::to_hex(h).c_str());
  EXPECT_EQ(common::to_hex(h), "7093bc5255976b0f");  // the fixed-order kernels (was 64275910b81756d1 on Eigen)
}

}  // namespace
