// Transition buffers for TD3+BC: the experience replay buffer (a ring that
// overwrites its oldest transition once full) and the static demonstration
// buffer (filled once, never overwritten). Both are TransitionBuffer; the
// demonstration one is simply never filled past its capacity.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/rng.h"
#include "learn/nn.h"

namespace learn {

class CheckpointWriter;
class CheckpointReader;

// (s, a, r, s', done). done is a true terminal: collision, goal AND timeout
// (the paper's reward ends the episode and penalizes timeout, so the value
// after a timeout is not bootstrapped).
struct Transition {
  std::span<const float> state;
  std::span<const float> action;
  float reward = 0;
  std::span<const float> next_state;
  bool done = false;
  // Environment steps from state to next_state (an n-step return's n, or
  // fewer where the episode ended first); the TD3 target discounts the
  // bootstrap by gamma^steps. reward is already the discounted sum.
  int steps = 1;
};

// A sampled batch, one transition per column.
struct TransitionBatch {
  MatF states, actions, rewards, next_states, dones, steps;  // rewards, dones, steps: 1 x N
};

class TransitionBuffer {
 public:
  enum class WhenFull { Overwrite, Reject };
  // max_steps > 1 holds multi-step transitions (Transition::steps up to it);
  // only then are their steps saved and hashed, so a one-step buffer's
  // checkpoint and hash are what they were before multi-step ones existed.
  TransitionBuffer(int state_dim, int action_dim, size_t capacity, WhenFull when_full, int max_steps = 1);
  // Throws std::invalid_argument on a wrong dimension or steps, or when a
  // Reject buffer is full.
  void add(const Transition& t);
  // `count` indices drawn uniformly with replacement from rng.
  TransitionBatch sample(size_t count, common::Rng& rng) const;
  // Appends `count` sampled transitions into columns [first, first+count) of `into`.
  void sample_into(size_t count, common::Rng& rng, TransitionBatch& into, Eigen::Index first) const;
  size_t size() const { return size_; }
  size_t capacity() const { return capacity_; }
  int state_dim() const { return state_dim_; }
  int action_dim() const { return action_dim_; }
  // Content hash in insertion order (independent of where the ring starts).
  uint64_t hash() const;
  void save(CheckpointWriter& w, const std::string& prefix) const;
  void load(const CheckpointReader& r, const std::string& prefix);

 private:
  int state_dim_, action_dim_;
  size_t capacity_;
  WhenFull when_full_;
  int max_steps_;
  size_t size_ = 0, head_ = 0;  // head_: the slot the next add writes
  // Row-major by transition: one transition is contiguous.
  std::vector<float> states_, actions_, rewards_, next_states_;
  std::vector<uint8_t> dones_, steps_;
};

}  // namespace learn
