// Hindsight relabelling (train.hindsight_goals): the relabelled copies of a
// training episode's steps keep the sparse reward's meaning.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "nav.h"

namespace {

using runner::LearnedStep;
using world2d::Termination;

const runner::StateSpec kSpec{.latent = 2};  // latent, d_G, delta-alpha_G, k_H, d_H, delta-alpha_H

// A robot driving along +x, `step_m` per step, from the origin; the episode's
// own goal is far away, so it ends as `last`.
std::vector<LearnedStep> straight_episode(int steps, double step_m, Termination last) {
  std::vector<LearnedStep> out;
  for (int t = 0; t < steps; ++t) {
    LearnedStep s;
    s.state = {0.25f * float(t), -0.5f, 0.9f, 0.1f, 1.0f, 0.3f, 0.2f};
    s.next_state = {0.25f * float(t + 1), -0.5f, 0.8f, 0.1f, 1.0f, 0.3f, 0.2f};
    s.action = {1.0f, 0.0f};
    s.pose = {step_m * t, 0.0, 0.0};
    s.next_pose = {step_m * (t + 1), 0.0, 0.0};
    s.termination = t + 1 == steps ? last : Termination::none;
    s.done = s.termination != Termination::none;
    s.reward = last == Termination::collision && s.done ? -5.0f : (s.done ? -2.5f : 0.0f);
    out.push_back(s);
  }
  return out;
}

world2d::EpisodeSpec sparse_spec() {
  world2d::EpisodeSpec spec;
  spec.reward = world2d::RewardParams::training();
  return spec;
}

runner::GoalWriter writer() {
  return [](const world2d::Polar& goal, std::span<float> state) { runner::write_goal(kSpec, goal, state); };
}

// The goal a relabelled state points at, back in the world frame.
world2d::Vec2 goal_of(const std::vector<float>& state, const world2d::Pose2& pose) {
  const double d = state[2] * kSpec.distance_scale_m, bearing = state[3] * std::numbers::pi + pose.yaw;
  return {pose.x + d * std::cos(bearing), pose.y + d * std::sin(bearing)};
}

// The index of the original step a relabelled copy came from (its latent says it).
size_t origin(const LearnedStep& h) { return size_t(std::lround(h.state[0] / 0.25f)); }

TEST(Hindsight, RelabelledGoalsAreLaterPositionsAndTheRewardStaysSparse) {
  const auto episode = straight_episode(12, 0.2, Termination::timeout);
  const world2d::EpisodeSpec spec = sparse_spec();
  common::Rng rng(7, "test.hindsight");
  const std::vector<LearnedStep> relabelled = runner::hindsight_steps(episode, 4, spec, writer(), rng, 1, 0.99);
  ASSERT_GT(relabelled.size(), 12u);
  ASSERT_LE(relabelled.size(), 48u);
  int reached = 0;
  for (const LearnedStep& h : relabelled) {
    const size_t t = origin(h);
    ASSERT_LT(t, episode.size());
    const LearnedStep& s = episode[t];
    const world2d::Vec2 goal = goal_of(h.state, s.pose);
    // The same goal seen from the next pose, and it is where the robot stood after step t or later.
    const world2d::Vec2 goal_next = goal_of(h.next_state, s.next_pose);
    EXPECT_NEAR(goal.x, goal_next.x, 1e-5);
    EXPECT_NEAR(goal.y, goal_next.y, 1e-5);
    bool later = false;
    for (size_t u = t; u < episode.size(); ++u)
      later |= std::abs(episode[u].next_pose.x - goal.x) < 1e-5 && std::abs(goal.y) < 1e-5;
    EXPECT_TRUE(later) << "step " << t << " relabelled with goal x " << goal.x;
    EXPECT_GT(std::hypot(goal.x - s.pose.x, goal.y - s.pose.y), spec.goal_tolerance_m);
    // Everything but the goal is the step's own.
    EXPECT_EQ(h.action, s.action);
    EXPECT_EQ(h.state[1], s.state[1]);
    EXPECT_EQ(std::vector<float>(h.state.begin() + 4, h.state.end()),
              std::vector<float>(s.state.begin() + 4, s.state.end()));
    const bool at_goal = std::hypot(goal.x - s.next_pose.x, goal.y - s.next_pose.y) <= spec.goal_tolerance_m;
    if (at_goal) {
      ++reached;
      EXPECT_EQ(h.reward, 5.0f);
      EXPECT_TRUE(h.done);
    } else if (t + 1 == episode.size()) {
      ADD_FAILURE() << "the last step can only be relabelled with its own end as the goal";
    } else {
      EXPECT_EQ(h.reward, 0.0f);
      EXPECT_FALSE(h.done);
    }
  }
  EXPECT_GT(reached, 0);
  EXPECT_LT(reached, int(relabelled.size()));

  common::Rng again(7, "test.hindsight");
  const std::vector<LearnedStep> repeated = runner::hindsight_steps(episode, 4, spec, writer(), again, 1, 0.99);
  ASSERT_EQ(repeated.size(), relabelled.size());
  for (size_t i = 0; i < repeated.size(); ++i) EXPECT_EQ(repeated[i].state, relabelled[i].state);
}

TEST(Hindsight, ACollisionStaysACollisionAndATimeoutBecomesAGoalReached) {
  const world2d::EpisodeSpec spec = sparse_spec();
  common::Rng rng(3, "test.hindsight");
  for (const Termination last : {Termination::collision, Termination::timeout}) {
    const auto episode = straight_episode(6, 0.5, last);
    int last_copies = 0;
    for (const LearnedStep& h : runner::hindsight_steps(episode, 8, spec, writer(), rng, 1, 0.99)) {
      if (origin(h) + 1 != episode.size()) continue;
      // The last step's only later position is its own end: reached, unless it collided.
      ++last_copies;
      EXPECT_TRUE(h.done);
      EXPECT_EQ(h.reward, last == Termination::collision ? -5.0f : 5.0f);
    }
    EXPECT_EQ(last_copies, 8);
  }
}

TEST(Hindsight, NoGoalsPerStepMeansNoCopies) {
  common::Rng rng(1, "test.hindsight");
  EXPECT_TRUE(runner::hindsight_steps(straight_episode(5, 0.2, Termination::timeout), 0, sparse_spec(), writer(), rng, 1, 0.99)
                  .empty());
}

// train.n_step: a transition spans n steps, or fewer where the episode ends.
TEST(NStep, ATransitionSumsItsStepsDiscountedRewardsUpToTheEpisodesEnd) {
  const auto episode = straight_episode(5, 0.2, Termination::collision);  // rewards 0, 0, 0, 0, -5
  const LearnedStep first = runner::n_step_transition(episode, 0, 3, 0.5);
  EXPECT_EQ(first.steps, 3);
  EXPECT_EQ(first.reward, 0.0f);
  EXPECT_FALSE(first.done);
  EXPECT_EQ(first.state, episode[0].state);
  EXPECT_EQ(first.action, episode[0].action);
  EXPECT_EQ(first.next_state, episode[2].next_state);
  const LearnedStep cut = runner::n_step_transition(episode, 3, 3, 0.5);
  EXPECT_EQ(cut.steps, 2);
  EXPECT_EQ(cut.reward, -2.5f);  // 0 + 0.5 * -5
  EXPECT_TRUE(cut.done);
  EXPECT_EQ(cut.termination, Termination::collision);
  EXPECT_EQ(cut.next_state, episode[4].next_state);
  for (size_t t = 0; t < episode.size(); ++t) {
    const LearnedStep one = runner::n_step_transition(episode, t, 1, 0.5);
    EXPECT_EQ(one.steps, 1);
    EXPECT_EQ(one.reward, episode[t].reward);
    EXPECT_EQ(one.next_state, episode[t].next_state);
    EXPECT_EQ(one.done, episode[t].done);
  }
}

// A relabelled n-step copy ends where its goal is reached, with the goal
// reward discounted by the steps before it; one that does not reach it spans n.
TEST(NStep, HindsightCopiesEndWhereTheRelabelledGoalIsReached) {
  const auto episode = straight_episode(12, 0.2, Termination::timeout);
  const world2d::EpisodeSpec spec = sparse_spec();
  common::Rng rng(7, "test.hindsight");
  const double gamma = 0.5;
  const std::vector<LearnedStep> relabelled = runner::hindsight_steps(episode, 4, spec, writer(), rng, 3, gamma);
  ASSERT_FALSE(relabelled.empty());
  int reached = 0, spanning = 0;
  for (const LearnedStep& h : relabelled) {
    const size_t t = origin(h), last = t + size_t(h.steps) - 1;
    ASSERT_LT(last, episode.size());
    EXPECT_EQ(h.next_pose.x, episode[last].next_pose.x);
    const world2d::Vec2 goal = goal_of(h.state, episode[t].pose), goal_next = goal_of(h.next_state, h.next_pose);
    EXPECT_NEAR(goal.x, goal_next.x, 1e-5);
    if (h.done) {
      ++reached;
      EXPECT_LE(std::hypot(goal.x - h.next_pose.x, goal.y - h.next_pose.y), spec.goal_tolerance_m);
      EXPECT_FLOAT_EQ(h.reward, 5.0f * float(std::pow(gamma, h.steps - 1)));
    } else {
      ++spanning;
      EXPECT_EQ(h.steps, 3);
      EXPECT_EQ(h.reward, 0.0f);
    }
    for (size_t j = t; j < last; ++j)  // not reached before the window's end
      EXPECT_GT(std::hypot(goal.x - episode[j].next_pose.x, goal.y), spec.goal_tolerance_m);
  }
  EXPECT_GT(reached, 0);
  EXPECT_GT(spanning, 0);
}

// One demonstration transition of a 1-value state, appended to `b`.
void add_row(runner::DemoBuffer& b, float s, float r, float next, bool done) {
  b.states.push_back(s);
  b.actions.insert(b.actions.end(), {0.5f, -0.5f});
  b.rewards.push_back(r);
  b.next_states.push_back(next);
  b.dones.push_back(done ? 1 : 0);
}

// A demonstration's n-step window ends at its done transition, and where the
// next transition does not start from this one's next state.
TEST(NStep, DemonstrationWindowsStayInsideTheirDemonstration) {
  runner::DemoBuffer demos;
  demos.state_dim = 1;
  add_row(demos, 0, 1, 1, false);  // demonstration A: 0 -> 1 -> 2 -> 3, done
  add_row(demos, 1, 2, 2, false);
  add_row(demos, 2, 4, 3, true);
  add_row(demos, 10, 1, 11, false);  // B: 10 -> 11, cut (the next starts elsewhere)
  add_row(demos, 20, 8, 21, true);   // C: 20 -> 21, done
  learn::Td3Config c;
  c.state_dim = 1;
  c.hidden = {4};
  c.n_step = 2;
  learn::Td3Agent formed(c), expected(c);
  runner::add_demo_buffer(formed, demos, 2, 0.5);
  const std::vector<float> a{0.5f, -0.5f};
  const auto add = [&](float s, float r, float next, bool done, int steps) {
    expected.add_demonstration({std::vector<float>{s}, a, r, std::vector<float>{next}, done, steps});
  };
  add(0, 1 + 0.5f * 2, 2, false, 2);
  add(1, 2 + 0.5f * 4, 3, true, 2);
  add(2, 4, 3, true, 1);
  add(10, 1, 11, false, 1);
  add(20, 8, 21, true, 1);
  EXPECT_EQ(formed.demonstrations().size(), 5u);
  EXPECT_EQ(formed.demonstrations().hash(), expected.demonstrations().hash());
}

}  // namespace
