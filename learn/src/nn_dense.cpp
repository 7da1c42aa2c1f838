// Dense layers: Linear and the MLP.
#include "learn/nn.h"

#include <algorithm>
#include <type_traits>

#include "learn/kernels.h"
#include "learn/profile.h"

#include "nn_internal.h"

namespace learn {

using detail::make_param;
using detail::shape_error;

// ---------------------------------------------------------------- Linear
template <class S>
Linear<S>::Linear(int in, int out, Init init, common::Rng& rng, const std::string& name, DenseKernel kernel)
    : weight(make_param<S>(name + ".weight", out, in)),
      bias(make_param<S>(name + ".bias", out, 1)),
      kernel_(kernel) {
  fix_eigen_cache_sizes();
  init_weights(weight.value, in, out, init, rng);
}

template <class S>
bool Linear<S>::fixed_order() const {
  return std::is_same_v<S, float> && kernel_ == DenseKernel::FixedOrder;
}

namespace {
// y = W x + b on the fixed-order kernels (float) or Eigen.
template <class S>
void linear_product(bool fixed_order, const Mat<S>& w, const Mat<S>& b, const Mat<S>& x, Mat<S>& y) {
  y.resize(w.rows(), x.cols());
  if constexpr (std::is_same_v<S, float>) {
    if (fixed_order) {
      kernels::dense_forward(int(w.rows()), int(w.cols()), int(x.cols()), w.data(), b.data(), x.data(), y.data());
      return;
    }
  }
  y.noalias() = w * x;
  y.colwise() += b.col(0);
}
}  // namespace

template <class S>
const Mat<S>& Linear<S>::forward(const Mat<S>& x) {
  if (x.rows() != in()) shape_error(weight.name, "input rows", x.rows(), in());
  profile::Scope s(weight.name, "fwd");
  x_ = x;
  linear_product(fixed_order(), weight.value, bias.value, x, y_);
  return y_;
}

template <class S>
Mat<S> Linear<S>::infer(const Mat<S>& x) const {
  if (x.rows() != in()) shape_error(weight.name, "input rows", x.rows(), in());
  Mat<S> y;
  linear_product(fixed_order(), weight.value, bias.value, x, y);
  return y;
}

template <class S>
Mat<S> Linear<S>::backward(const Mat<S>& dy, bool need_dx, bool param_grads) {
  if (dy.rows() != out() || dy.cols() != x_.cols())
    shape_error(weight.name, "gradient columns", dy.cols(), x_.cols());
  Mat<S> dx;
  if constexpr (std::is_same_v<S, float>) {
    if (fixed_order()) {
      const int n = int(dy.cols());
      if (param_grads) {
        profile::Scope s(weight.name, "dW");
        kernels::dense_backward_weight(out(), in(), n, dy.data(), x_.data(), weight.grad.data(), bias.grad.data());
      }
      profile::Scope s(weight.name, "dX");
      if (need_dx) {
        dx.resize(in(), n);
        wt_.resize(in(), out());
        kernels::dense_backward_input(out(), in(), n, weight.value.data(), dy.data(), dx.data(), wt_.data());
      }
      return dx;
    }
  }
  if (param_grads) {
    profile::Scope s(weight.name, "dW");
    weight.grad.noalias() += dy * x_.transpose();
    bias.grad += dy.rowwise().sum();
  }
  profile::Scope s(weight.name, "dX");
  if (need_dx) {
    dx.resize(in(), dy.cols());
    dx.noalias() = weight.value.transpose() * dy;
  }
  return dx;
}

// ------------------------------------------------------------------- MLP
namespace {
// z <- (z - mean) / sqrt(var + eps) per column; returns 1 / sqrt(var + eps) (1 x N).
template <class S>
Mat<S> normalize_columns(Mat<S>& z) {
  constexpr S kEps = S(1e-5);
  z.rowwise() -= z.colwise().mean();
  const Mat<S> inv_std = (z.array().square().colwise().mean() + kEps).rsqrt().matrix();
  z.array().rowwise() *= inv_std.row(0).array();
  return inv_std;
}

// dL/dz from dL/d(normalized): inv_std * (g - mean(g) - normalized * mean(g * normalized)), per column.
template <class S>
void normalize_columns_backward(const Mat<S>& normalized, const Mat<S>& inv_std, Mat<S>& g) {
  const Mat<S> projection = g.cwiseProduct(normalized).colwise().mean();
  g.rowwise() -= g.colwise().mean();
  g.array() -= normalized.array().rowwise() * projection.row(0).array();
  g.array().rowwise() *= inv_std.row(0).array();
}
}  // namespace

template <class S>
Mlp<S>::Mlp(int in, const std::vector<int>& hidden, int out, Activation output, common::Rng& rng,
            const std::string& name, HiddenNorm norm, DenseKernel kernel)
    : output_(output), norm_(norm) {
  int prev = in;
  for (size_t i = 0; i <= hidden.size(); ++i) {
    const bool last = i == hidden.size();
    const int width = last ? out : hidden[i];
    const Init init = last ? Init::Xavier : Init::He;
    layers_.emplace_back(prev, width, init, rng, name + "." + std::to_string(i), kernel);
    prev = width;
  }
  outputs_.resize(layers_.size());
  if (norm_ == HiddenNorm::Layer) {
    normalized_.resize(hidden.size());
    inv_std_.resize(hidden.size());
  }
}

template <class S>
const Mat<S>& Mlp<S>::forward(const Mat<S>& x) {
  const Mat<S>* input = &x;
  for (size_t i = 0; i < layers_.size(); ++i) {
    const bool last = i + 1 == layers_.size();
    outputs_[i] = layers_[i].forward(*input);
    if (!last && norm_ == HiddenNorm::Layer) {
      inv_std_[i] = normalize_columns(outputs_[i]);
      normalized_[i] = outputs_[i];
    }
    activate(last ? output_ : Activation::Relu, outputs_[i]);
    input = &outputs_[i];
  }
  return outputs_.back();
}

template <class S>
Mat<S> Mlp<S>::infer(const Mat<S>& x) const {
  Mat<S> h = x;
  for (size_t i = 0; i < layers_.size(); ++i) {
    const bool last = i + 1 == layers_.size();
    h = layers_[i].infer(h);
    if (!last && norm_ == HiddenNorm::Layer) normalize_columns(h);
    activate(last ? output_ : Activation::Relu, h);
  }
  return h;
}

template <class S>
Mat<S> Mlp<S>::backward(const Mat<S>& dy, bool need_dx, bool param_grads) {
  Mat<S> g = activation_backward(output_, outputs_.back(), dy);
  for (size_t k = layers_.size(); k-- > 0;) {
    const bool first = k == 0;
    g = layers_[k].backward(g, !first || need_dx, param_grads);
    if (first) break;
    g = activation_backward(Activation::Relu, outputs_[k - 1], g);
    if (norm_ == HiddenNorm::Layer) normalize_columns_backward(normalized_[k - 1], inv_std_[k - 1], g);
  }
  return g;
}

template <class S>
ParamList<S> Mlp<S>::params() {
  ParamList<S> out;
  for (auto& l : layers_) {
    out.push_back(&l.weight);
    out.push_back(&l.bias);
  }
  return out;
}

#define LEARN_INSTANTIATE(S) \
  template class Linear<S>; \
  template class Mlp<S>;

LEARN_INSTANTIATE(float)
LEARN_INSTANTIATE(double)
#undef LEARN_INSTANTIATE

}  // namespace learn
