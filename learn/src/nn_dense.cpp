// Dense layers: Linear and the MLP.
#include "learn/nn.h"

#include <algorithm>

#include "nn_internal.h"

namespace learn {

using detail::make_param;
using detail::shape_error;

// ---------------------------------------------------------------- Linear
template <class S>
Linear<S>::Linear(int in, int out, Init init, common::Rng& rng, const std::string& name)
    : weight(make_param<S>(name + ".weight", out, in)), bias(make_param<S>(name + ".bias", out, 1)) {
  fix_eigen_cache_sizes();
  init_weights(weight.value, in, out, init, rng);
}

template <class S>
const Mat<S>& Linear<S>::forward(const Mat<S>& x) {
  if (x.rows() != in()) shape_error(weight.name, "input rows", x.rows(), in());
  x_ = x;
  y_.resize(out(), x.cols());
  y_.noalias() = weight.value * x;
  y_.colwise() += bias.value.col(0);
  return y_;
}

template <class S>
Mat<S> Linear<S>::infer(const Mat<S>& x) const {
  if (x.rows() != in()) shape_error(weight.name, "input rows", x.rows(), in());
  Mat<S> y(out(), x.cols());
  y.noalias() = weight.value * x;
  y.colwise() += bias.value.col(0);
  return y;
}

template <class S>
Mat<S> Linear<S>::backward(const Mat<S>& dy, bool need_dx, bool param_grads) {
  if (dy.rows() != out() || dy.cols() != x_.cols())
    shape_error(weight.name, "gradient columns", dy.cols(), x_.cols());
  if (param_grads) {
    weight.grad.noalias() += dy * x_.transpose();
    bias.grad += dy.rowwise().sum();
  }
  Mat<S> dx;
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
            const std::string& name, HiddenNorm norm)
    : output_(output), norm_(norm) {
  int prev = in;
  for (size_t i = 0; i <= hidden.size(); ++i) {
    const bool last = i == hidden.size();
    const int width = last ? out : hidden[i];
    const Init init = last ? Init::Xavier : Init::He;
    layers_.emplace_back(prev, width, init, rng, name + "." + std::to_string(i));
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
