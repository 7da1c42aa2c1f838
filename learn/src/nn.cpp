// Parameters (initialisation, copies, hashes) and activations; the layer
// families live beside it: nn_dense, nn_conv, nn_lstm, nn_losses, nn_adam.
#include "learn/nn.h"

#include <algorithm>
#include <cmath>
#include <mutex>

#include "common/hash.h"

#include "nn_internal.h"

namespace learn {

using detail::make_param;
using detail::shape_error;

void fix_eigen_cache_sizes() {
  static std::once_flag once;
  std::call_once(once, [] { Eigen::setCpuCacheSizes(32 * 1024, 512 * 1024, 8 * 1024 * 1024); });
}

// ---------------------------------------------------------------- params
template <class S>
void zero_grad(const ParamList<S>& params) {
  for (Param<S>* p : params) p->grad.setZero();
}

template <class S>
uint64_t hash_params(const ParamList<S>& params, uint64_t seed) {
  uint64_t h = seed;
  for (const Param<S>* p : params) {
    h = common::xxh64(p->name, h);
    const int64_t shape[2] = {int64_t(p->value.rows()), int64_t(p->value.cols())};
    h = common::xxh64(shape, sizeof shape, h);
    h = common::xxh64(p->value.data(), sizeof(S) * size_t(p->value.size()), h);
  }
  return h;
}

template <class S>
void polyak_update(const ParamList<S>& target, const ParamList<S>& source, S tau) {
  if (target.size() != source.size()) throw std::invalid_argument("polyak_update: lists differ");
  for (size_t i = 0; i < target.size(); ++i)
    target[i]->value = tau * source[i]->value + (S(1) - tau) * target[i]->value;
}

template <class S>
void copy_params(const ParamList<S>& target, const ParamList<S>& source) {
  if (target.size() != source.size()) throw std::invalid_argument("copy_params: lists differ");
  for (size_t i = 0; i < target.size(); ++i) target[i]->value = source[i]->value;
}

template <class S>
void init_weights(Mat<S>& w, int fan_in, int fan_out, Init init, common::Rng& rng) {
  if (init == Init::He) {
    const double sd = std::sqrt(2.0 / fan_in);
    for (Eigen::Index j = 0; j < w.cols(); ++j)
      for (Eigen::Index i = 0; i < w.rows(); ++i) w(i, j) = S(rng.normal(0.0, sd));
  } else {
    const double a = std::sqrt(6.0 / (fan_in + fan_out));
    for (Eigen::Index j = 0; j < w.cols(); ++j)
      for (Eigen::Index i = 0; i < w.rows(); ++i) w(i, j) = S(rng.uniform(-a, a));
  }
}

template <class S>
void init_orthogonal(Mat<S>& w, common::Rng& rng) {
  // Orthonormalize the vectors along the shorter side.
  const bool by_rows = w.rows() <= w.cols();
  const Eigen::Index n = by_rows ? w.rows() : w.cols();
  const Eigen::Index len = by_rows ? w.cols() : w.rows();
  std::vector<std::vector<double>> v(static_cast<size_t>(n), std::vector<double>(static_cast<size_t>(len)));
  for (auto& row : v)
    for (double& x : row) x = rng.normal();
  for (size_t i = 0; i < v.size(); ++i) {
    for (size_t j = 0; j < i; ++j) {
      double dot = 0;
      for (Eigen::Index k = 0; k < len; ++k) dot += v[i][size_t(k)] * v[j][size_t(k)];
      for (Eigen::Index k = 0; k < len; ++k) v[i][size_t(k)] -= dot * v[j][size_t(k)];
    }
    double norm = 0;
    for (double x : v[i]) norm += x * x;
    norm = std::sqrt(norm);
    for (double& x : v[i]) x /= norm;
  }
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index k = 0; k < len; ++k) {
      if (by_rows)
        w(i, k) = S(v[size_t(i)][size_t(k)]);
      else
        w(k, i) = S(v[size_t(i)][size_t(k)]);
    }
}

// ----------------------------------------------------------- activations
template <class S>
void activate_into(Activation a, const Mat<S>& x, Mat<S>& y) {
  switch (a) {
    case Activation::Identity:
      if (&y != &x) y = x;
      break;
    case Activation::Relu:
      y = x.cwiseMax(S(0));
      break;
    case Activation::Tanh:
      y = x.array().tanh().matrix();
      break;
    case Activation::Sigmoid:
      // Written with one exp so that float and double agree in form.
      y = (S(1) / (S(1) + (-x.array()).exp())).matrix();
      break;
  }
}

template <class S>
void activate(Activation a, Mat<S>& x) {
  activate_into(a, x, x);
}

template <class S>
Mat<S> activation_backward(Activation a, const Mat<S>& y, const Mat<S>& dy) {
  switch (a) {
    case Activation::Identity:
      return dy;
    case Activation::Relu:
      return (y.array() > S(0)).select(dy, S(0));
    case Activation::Tanh:
      return (dy.array() * (S(1) - y.array().square())).matrix();
    case Activation::Sigmoid:
      return (dy.array() * y.array() * (S(1) - y.array())).matrix();
  }
  return dy;
}

template <class S>
void activation_backward_into(Activation a, const Mat<S>& y, const Mat<S>& dy, Mat<S>& dx) {
  switch (a) {
    case Activation::Identity:
      if (&dx != &dy) dx = dy;
      return;
    case Activation::Relu:
      dx = (y.array() > S(0)).select(dy, S(0));
      return;
    case Activation::Tanh:
      dx = (dy.array() * (S(1) - y.array().square())).matrix();
      return;
    case Activation::Sigmoid:
      dx = (dy.array() * (y.array() * (S(1) - y.array()))).matrix();
      return;
  }
}

template <class S>
void activation_backward_inplace(Activation a, const Mat<S>& y, Mat<S>& dy) {
  activation_backward_into(a, y, dy, dy);
}

#define LEARN_INSTANTIATE(S) \
  template void zero_grad<S>(const ParamList<S>&); \
  template uint64_t hash_params<S>(const ParamList<S>&, uint64_t); \
  template void polyak_update<S>(const ParamList<S>&, const ParamList<S>&, S); \
  template void copy_params<S>(const ParamList<S>&, const ParamList<S>&); \
  template void init_weights<S>(Mat<S>&, int, int, Init, common::Rng&); \
  template void init_orthogonal<S>(Mat<S>&, common::Rng&); \
  template void activate<S>(Activation, Mat<S>&); \
  template void activate_into<S>(Activation, const Mat<S>&, Mat<S>&); \
  template void activation_backward_into<S>(Activation, const Mat<S>&, const Mat<S>&, Mat<S>&); \
  template Mat<S> activation_backward<S>(Activation, const Mat<S>&, const Mat<S>&); \
  template void activation_backward_inplace<S>(Activation, const Mat<S>&, Mat<S>&);

LEARN_INSTANTIATE(float)
LEARN_INSTANTIATE(double)
#undef LEARN_INSTANTIATE

}  // namespace learn
