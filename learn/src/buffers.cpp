#include "learn/buffers.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "common/hash.h"
#include "learn/checkpoint.h"

namespace learn {

TransitionBuffer::TransitionBuffer(int state_dim, int action_dim, size_t capacity, WhenFull when_full,
                                   int max_steps)
    : state_dim_(state_dim), action_dim_(action_dim), capacity_(capacity), when_full_(when_full),
      max_steps_(max_steps) {
  if (state_dim < 1 || action_dim < 1 || capacity < 1 || max_steps < 1 || max_steps > 255)
    throw std::invalid_argument("TransitionBuffer: dimensions and capacity must be positive, max_steps in [1, 255]");
  // Storage grows with use: a 2e5 buffer that holds 1e4 transitions costs 1e4.
}

void TransitionBuffer::add(const Transition& t) {
  if (int(t.state.size()) != state_dim_ || int(t.next_state.size()) != state_dim_)
    throw std::invalid_argument("TransitionBuffer::add: state has " + std::to_string(t.state.size()) +
                                " values, next_state " + std::to_string(t.next_state.size()) +
                                ", expected " + std::to_string(state_dim_));
  if (int(t.action.size()) != action_dim_)
    throw std::invalid_argument("TransitionBuffer::add: action has " + std::to_string(t.action.size()) +
                                " values, expected " + std::to_string(action_dim_));
  if (t.steps < 1 || t.steps > max_steps_)
    throw std::invalid_argument("TransitionBuffer::add: a transition of " + std::to_string(t.steps) +
                                " steps, this buffer holds 1 to " + std::to_string(max_steps_));
  if (size_ == capacity_ && when_full_ == WhenFull::Reject)
    throw std::invalid_argument("TransitionBuffer::add: demonstration buffer is full (capacity " +
                                std::to_string(capacity_) + ")");
  if (head_ == size_) {  // growing
    states_.insert(states_.end(), t.state.begin(), t.state.end());
    actions_.insert(actions_.end(), t.action.begin(), t.action.end());
    rewards_.push_back(t.reward);
    next_states_.insert(next_states_.end(), t.next_state.begin(), t.next_state.end());
    dones_.push_back(t.done ? 1 : 0);
    steps_.push_back(uint8_t(t.steps));
    ++size_;
  } else {
    std::copy(t.state.begin(), t.state.end(), states_.begin() + ptrdiff_t(head_) * state_dim_);
    std::copy(t.action.begin(), t.action.end(), actions_.begin() + ptrdiff_t(head_) * action_dim_);
    rewards_[head_] = t.reward;
    std::copy(t.next_state.begin(), t.next_state.end(), next_states_.begin() + ptrdiff_t(head_) * state_dim_);
    dones_[head_] = t.done ? 1 : 0;
    steps_[head_] = uint8_t(t.steps);
  }
  head_ = (head_ + 1) % capacity_;
}

void TransitionBuffer::sample_into(size_t count, common::Rng& rng, TransitionBatch& b, Eigen::Index first) const {
  if (size_ == 0) throw std::invalid_argument("TransitionBuffer::sample: buffer is empty");
  for (size_t k = 0; k < count; ++k) {
    const size_t i = size_t(rng.below(size_));
    const Eigen::Index col = first + Eigen::Index(k);
    std::memcpy(b.states.col(col).data(), &states_[i * size_t(state_dim_)], sizeof(float) * size_t(state_dim_));
    std::memcpy(b.actions.col(col).data(), &actions_[i * size_t(action_dim_)], sizeof(float) * size_t(action_dim_));
    b.rewards(0, col) = rewards_[i];
    std::memcpy(b.next_states.col(col).data(), &next_states_[i * size_t(state_dim_)],
                sizeof(float) * size_t(state_dim_));
    b.dones(0, col) = float(dones_[i]);
    b.steps(0, col) = float(steps_[i]);
  }
}

TransitionBatch TransitionBuffer::sample(size_t count, common::Rng& rng) const {
  TransitionBatch b;
  const Eigen::Index n = Eigen::Index(count);
  b.states.resize(state_dim_, n);
  b.actions.resize(action_dim_, n);
  b.rewards.resize(1, n);
  b.next_states.resize(state_dim_, n);
  b.dones.resize(1, n);
  b.steps.resize(1, n);
  sample_into(count, rng, b, 0);
  return b;
}

uint64_t TransitionBuffer::hash() const {
  uint64_t h = common::xxh64(&size_, sizeof size_, 0);
  const size_t start = size_ < capacity_ ? 0 : head_;
  for (size_t k = 0; k < size_; ++k) {
    const size_t i = (start + k) % capacity_;
    h = common::xxh64(&states_[i * size_t(state_dim_)], sizeof(float) * size_t(state_dim_), h);
    h = common::xxh64(&actions_[i * size_t(action_dim_)], sizeof(float) * size_t(action_dim_), h);
    h = common::xxh64(&rewards_[i], sizeof(float), h);
    h = common::xxh64(&next_states_[i * size_t(state_dim_)], sizeof(float) * size_t(state_dim_), h);
    h = common::xxh64(&dones_[i], 1, h);
    if (max_steps_ > 1) h = common::xxh64(&steps_[i], 1, h);
  }
  return h;
}

void TransitionBuffer::save(CheckpointWriter& w, const std::string& prefix) const {
  const uint64_t meta[5] = {uint64_t(state_dim_), uint64_t(action_dim_), uint64_t(capacity_), uint64_t(size_),
                            uint64_t(head_)};
  w.put_u64(prefix + ".meta", meta);
  const Eigen::Index n = Eigen::Index(size_);
  w.put(prefix + ".states", MatF(Eigen::Map<const MatF>(states_.data(), state_dim_, n)));
  w.put(prefix + ".actions", MatF(Eigen::Map<const MatF>(actions_.data(), action_dim_, n)));
  w.put(prefix + ".rewards", MatF(Eigen::Map<const MatF>(rewards_.data(), 1, n)));
  w.put(prefix + ".next_states", MatF(Eigen::Map<const MatF>(next_states_.data(), state_dim_, n)));
  w.put_bytes(prefix + ".dones", dones_);
  if (max_steps_ > 1) w.put_bytes(prefix + ".steps", steps_);
}

void TransitionBuffer::load(const CheckpointReader& r, const std::string& prefix) {
  const std::vector<uint64_t> meta = r.get_u64(prefix + ".meta");
  if (meta.size() != 5 || meta[0] != uint64_t(state_dim_) || meta[1] != uint64_t(action_dim_) ||
      meta[2] != uint64_t(capacity_) || meta[3] > meta[2] || meta[4] >= meta[2])
    throw CheckpointError(r.path().string() + ": record '" + prefix +
                          ".meta' does not match this buffer (state/action dims, capacity)");
  const Eigen::Index n = Eigen::Index(meta[3]);
  MatF s(state_dim_, n), a(action_dim_, n), rw(1, n), ns(state_dim_, n);
  r.get(prefix + ".states", s);
  r.get(prefix + ".actions", a);
  r.get(prefix + ".rewards", rw);
  r.get(prefix + ".next_states", ns);
  std::vector<uint8_t> d = r.get_bytes(prefix + ".dones");
  if (d.size() != size_t(n))
    throw CheckpointError(r.path().string() + ": record '" + prefix + ".dones' has the wrong length");
  std::vector<uint8_t> steps(size_t(n), 1);
  if (max_steps_ > 1) {
    steps = r.get_bytes(prefix + ".steps");
    const bool in_range = std::all_of(steps.begin(), steps.end(), [&](uint8_t k) { return k >= 1 && k <= max_steps_; });
    if (steps.size() != size_t(n) || !in_range)
      throw CheckpointError(r.path().string() + ": record '" + prefix + ".steps' must hold " + std::to_string(n) +
                            " values in [1, " + std::to_string(max_steps_) + "]");
  }
  size_ = size_t(meta[3]);
  head_ = size_t(meta[4]);
  states_.assign(s.data(), s.data() + s.size());
  actions_.assign(a.data(), a.data() + a.size());
  rewards_.assign(rw.data(), rw.data() + rw.size());
  next_states_.assign(ns.data(), ns.data() + ns.size());
  dones_ = std::move(d);
  steps_ = std::move(steps);
}

}  // namespace learn
