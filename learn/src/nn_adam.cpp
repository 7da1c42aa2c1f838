// Adam, with its state saved in checkpoints.
#include "learn/nn.h"

#include <cmath>

#include "common/hash.h"
#include "learn/checkpoint.h"

#include "nn_internal.h"

namespace learn {

using detail::make_param;
using detail::shape_error;

// ------------------------------------------------------------------ Adam
template <class S>
Adam<S>::Adam(ParamList<S> params, Options options) : params_(std::move(params)), options_(options) {
  for (const Param<S>* p : params_) {
    m_.push_back(Mat<S>::Zero(p->value.rows(), p->value.cols()));
    v_.push_back(Mat<S>::Zero(p->value.rows(), p->value.cols()));
  }
}

template <class S>
void Adam<S>::step() {
  ++t_;
  beta1_pow_ *= options_.beta1;
  beta2_pow_ *= options_.beta2;
  const S b1 = S(options_.beta1), b2 = S(options_.beta2);
  const S c1 = S(1.0 / (1.0 - beta1_pow_)), c2 = S(1.0 / (1.0 - beta2_pow_));
  const S lr = S(options_.lr), eps = S(options_.eps);
  for (size_t k = 0; k < params_.size(); ++k) {
    Param<S>& p = *params_[k];
    auto m = m_[k].array();
    auto v = v_[k].array();
    const auto g = p.grad.array();
    m = b1 * m + (S(1) - b1) * g;
    v = b2 * v + (S(1) - b2) * g.square();
    p.value.array() -= lr * (m * c1) / ((v * c2).sqrt() + eps);
  }
}

template <class S>
void Adam<S>::save(CheckpointWriter& w, const std::string& prefix) const {
  for (size_t k = 0; k < params_.size(); ++k) {
    w.put(prefix + ".m." + params_[k]->name, m_[k]);
    w.put(prefix + ".v." + params_[k]->name, v_[k]);
  }
  uint64_t state[3];
  state[0] = uint64_t(t_);
  std::memcpy(&state[1], &beta1_pow_, 8);
  std::memcpy(&state[2], &beta2_pow_, 8);
  w.put_u64(prefix + ".state", state);
}

template <class S>
void Adam<S>::load(const CheckpointReader& r, const std::string& prefix) {
  for (size_t k = 0; k < params_.size(); ++k) {
    r.get(prefix + ".m." + params_[k]->name, m_[k]);
    r.get(prefix + ".v." + params_[k]->name, v_[k]);
  }
  const std::vector<uint64_t> state = r.get_u64(prefix + ".state");
  if (state.size() != 3)
    throw CheckpointError(r.path().string() + ": record '" + prefix + ".state' has " +
                          std::to_string(state.size()) + " values, expected 3");
  t_ = int64_t(state[0]);
  std::memcpy(&beta1_pow_, &state[1], 8);
  std::memcpy(&beta2_pow_, &state[2], 8);
}

template <class S>
uint64_t Adam<S>::hash(uint64_t seed) const {
  uint64_t h = seed;
  for (size_t k = 0; k < m_.size(); ++k) {
    h = common::xxh64(m_[k].data(), sizeof(S) * size_t(m_[k].size()), h);
    h = common::xxh64(v_[k].data(), sizeof(S) * size_t(v_[k].size()), h);
  }
  h = common::xxh64(&t_, sizeof t_, h);
  h = common::xxh64(&beta1_pow_, sizeof beta1_pow_, h);
  return common::xxh64(&beta2_pow_, sizeof beta2_pow_, h);
}

#define LEARN_INSTANTIATE(S) \
  template class Adam<S>;

LEARN_INSTANTIATE(float)
LEARN_INSTANTIATE(double)
#undef LEARN_INSTANTIATE

}  // namespace learn
