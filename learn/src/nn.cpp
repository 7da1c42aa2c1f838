#include "learn/nn.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <stdexcept>

#include "common/hash.h"
#include "learn/checkpoint.h"

namespace learn {

void fix_eigen_cache_sizes() {
  static std::once_flag once;
  std::call_once(once, [] { Eigen::setCpuCacheSizes(32 * 1024, 512 * 1024, 8 * 1024 * 1024); });
}

namespace {
[[noreturn]] void shape_error(const std::string& who, const std::string& what, Eigen::Index got,
                              Eigen::Index want) {
  throw std::invalid_argument(who + ": " + what + " is " + std::to_string(got) + ", expected " +
                              std::to_string(want));
}
template <class S>
Param<S> make_param(const std::string& name, int rows, int cols) {
  return Param<S>{name, Mat<S>::Zero(rows, cols), Mat<S>::Zero(rows, cols)};
}
}  // namespace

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
void activate(Activation a, Mat<S>& x) {
  switch (a) {
    case Activation::Identity:
      break;
    case Activation::Relu:
      x = x.cwiseMax(S(0));
      break;
    case Activation::Tanh:
      x = x.array().tanh().matrix();
      break;
    case Activation::Sigmoid:
      // Written with one exp so that float and double agree in form.
      x = (S(1) / (S(1) + (-x.array()).exp())).matrix();
      break;
  }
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
void activation_backward_inplace(Activation a, const Mat<S>& y, Mat<S>& dy) {
  switch (a) {
    case Activation::Identity:
      return;
    case Activation::Relu:
      dy = (y.array() > S(0)).select(dy, S(0));
      return;
    case Activation::Tanh:
      dy.array() *= S(1) - y.array().square();
      return;
    case Activation::Sigmoid:
      dy.array() *= y.array() * (S(1) - y.array());
      return;
  }
}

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
template <class S>
Mlp<S>::Mlp(int in, const std::vector<int>& hidden, int out, Activation output, common::Rng& rng,
            const std::string& name)
    : output_(output) {
  int prev = in;
  for (size_t i = 0; i <= hidden.size(); ++i) {
    const bool last = i == hidden.size();
    const int width = last ? out : hidden[i];
    const Init init = last ? Init::Xavier : Init::He;
    layers_.emplace_back(prev, width, init, rng, name + "." + std::to_string(i));
    prev = width;
  }
  outputs_.resize(layers_.size());
}

template <class S>
const Mat<S>& Mlp<S>::forward(const Mat<S>& x) {
  const Mat<S>* input = &x;
  for (size_t i = 0; i < layers_.size(); ++i) {
    outputs_[i] = layers_[i].forward(*input);
    activate(i + 1 == layers_.size() ? output_ : Activation::Relu, outputs_[i]);
    input = &outputs_[i];
  }
  return outputs_.back();
}

template <class S>
Mat<S> Mlp<S>::infer(const Mat<S>& x) const {
  Mat<S> h = x;
  for (size_t i = 0; i < layers_.size(); ++i) {
    h = layers_[i].infer(h);
    activate(i + 1 == layers_.size() ? output_ : Activation::Relu, h);
  }
  return h;
}

template <class S>
Mat<S> Mlp<S>::backward(const Mat<S>& dy, bool need_dx, bool param_grads) {
  Mat<S> g = activation_backward(output_, outputs_.back(), dy);
  for (size_t k = layers_.size(); k-- > 0;) {
    const bool first = k == 0;
    g = layers_[k].backward(g, !first || need_dx, param_grads);
    if (!first) g = activation_backward(Activation::Relu, outputs_[k - 1], g);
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

// ---------------------------------------------------------- im2col, conv
template <class S>
void im2col(const ConvGeometry& g, const Mat<S>& x, Mat<S>& cols) {
  const int oh = g.out_height(), ow = g.out_width(), c = g.in_channels, k = g.kernel;
  const Eigen::Index batch = x.cols();
  const Eigen::Index positions = Eigen::Index(oh) * ow;
  cols.resize(g.patch_size(), positions * batch);
  for (Eigen::Index n = 0; n < batch; ++n) {
    const S* img = x.data() + n * x.rows();
    for (int oy = 0; oy < oh; ++oy)
      for (int ox = 0; ox < ow; ++ox) {
        S* col = cols.data() + (n * positions + Eigen::Index(oy) * ow + ox) * cols.rows();
        for (int ky = 0; ky < k; ++ky) {
          const int iy = oy * g.stride - g.padding + ky;
          for (int kx = 0; kx < k; ++kx) {
            const int ix = ox * g.stride - g.padding + kx;
            S* dst = col + (ky * k + kx) * c;
            if (iy < 0 || iy >= g.in_height || ix < 0 || ix >= g.in_width)
              std::fill(dst, dst + c, S(0));
            else
              std::memcpy(dst, img + (Eigen::Index(iy) * g.in_width + ix) * c, sizeof(S) * size_t(c));
          }
        }
      }
  }
}

template <class S>
void col2im(const ConvGeometry& g, const Mat<S>& cols, int batch, Mat<S>& x) {
  const int oh = g.out_height(), ow = g.out_width(), c = g.in_channels, k = g.kernel;
  const Eigen::Index positions = Eigen::Index(oh) * ow;
  x.setZero(g.in_size(), batch);
  for (Eigen::Index n = 0; n < batch; ++n) {
    S* img = x.data() + n * x.rows();
    for (int oy = 0; oy < oh; ++oy)
      for (int ox = 0; ox < ow; ++ox) {
        const S* col = cols.data() + (n * positions + Eigen::Index(oy) * ow + ox) * cols.rows();
        for (int ky = 0; ky < k; ++ky) {
          const int iy = oy * g.stride - g.padding + ky;
          if (iy < 0 || iy >= g.in_height) continue;
          for (int kx = 0; kx < k; ++kx) {
            const int ix = ox * g.stride - g.padding + kx;
            if (ix < 0 || ix >= g.in_width) continue;
            const S* src = col + (ky * k + kx) * c;
            S* dst = img + (Eigen::Index(iy) * g.in_width + ix) * c;
            for (int ch = 0; ch < c; ++ch) dst[ch] += src[ch];
          }
        }
      }
  }
}

namespace {
void check_geometry(const ConvGeometry& g, const std::string& name) {
  if (g.kernel < 1 || g.stride < 1 || g.padding < 0 || g.in_channels < 1 || g.out_channels < 1 ||
      g.out_height() < 1 || g.out_width() < 1)
    throw std::invalid_argument(name + ": invalid convolution geometry");
}
}  // namespace

template <class S>
Conv2d<S>::Conv2d(const ConvGeometry& g, Init init, common::Rng& rng, const std::string& name)
    : weight(make_param<S>(name + ".weight", g.out_channels, g.patch_size())),
      bias(make_param<S>(name + ".bias", g.out_channels, 1)),
      g_(g) {
  fix_eigen_cache_sizes();
  check_geometry(g, name);
  init_weights(weight.value, g.patch_size(), g.out_channels * g.kernel * g.kernel, init, rng);
}

template <class S>
const Mat<S>& Conv2d<S>::forward(const Mat<S>& x) {
  if (x.rows() != g_.in_size()) shape_error(weight.name, "input rows", x.rows(), g_.in_size());
  batch_ = int(x.cols());
  im2col(g_, x, cols_);
  y_.resize(g_.out_size(), batch_);
  Eigen::Map<Mat<S>> y(y_.data(), g_.out_channels, cols_.cols());
  y.noalias() = weight.value * cols_;
  y.colwise() += bias.value.col(0);
  return y_;
}

template <class S>
const Mat<S>& Conv2d<S>::backward(const Mat<S>& dy, bool need_dx) {
  if (dy.rows() != g_.out_size() || dy.cols() != batch_)
    shape_error(weight.name, "gradient columns", dy.cols(), batch_);
  Eigen::Map<const Mat<S>> d(dy.data(), g_.out_channels, cols_.cols());
  weight.grad.noalias() += d * cols_.transpose();
  bias.grad += d.rowwise().sum();
  if (need_dx) {
    dcols_.resize(cols_.rows(), cols_.cols());
    dcols_.noalias() = weight.value.transpose() * d;
    col2im(g_, dcols_, batch_, dx_);
  } else {
    dx_.resize(0, 0);
  }
  return dx_;
}

template <class S>
ConvTranspose2d<S>::ConvTranspose2d(const ConvGeometry& g, Init init, common::Rng& rng,
                                    const std::string& name)
    : weight(make_param<S>(name + ".weight", g.out_channels, g.patch_size())),
      bias(make_param<S>(name + ".bias", g.in_channels, 1)),
      g_(g) {
  fix_eigen_cache_sizes();
  check_geometry(g, name);
  // Fan-in of an output pixel: the small-side channels times the taps that
  // reach it, about kernel^2 / stride^2 of them.
  const int taps = std::max(1, (g.kernel * g.kernel) / (g.stride * g.stride));
  init_weights(weight.value, g.out_channels * taps, g.in_channels * taps, init, rng);
}

template <class S>
const Mat<S>& ConvTranspose2d<S>::forward(const Mat<S>& x) {
  if (x.rows() != g_.out_size()) shape_error(weight.name, "input rows", x.rows(), g_.out_size());
  batch_ = int(x.cols());
  x_ = x;
  Eigen::Map<const Mat<S>> xm(x_.data(), g_.out_channels,
                              Eigen::Index(g_.out_height()) * g_.out_width() * batch_);
  cols_.resize(g_.patch_size(), xm.cols());
  cols_.noalias() = weight.value.transpose() * xm;
  col2im(g_, cols_, batch_, y_);
  Eigen::Map<Mat<S>> y(y_.data(), g_.in_channels, Eigen::Index(g_.in_height) * g_.in_width * batch_);
  y.colwise() += bias.value.col(0);
  return y_;
}

template <class S>
const Mat<S>& ConvTranspose2d<S>::backward(const Mat<S>& dy, bool need_dx) {
  if (dy.rows() != g_.in_size() || dy.cols() != batch_)
    shape_error(weight.name, "gradient columns", dy.cols(), batch_);
  Eigen::Map<const Mat<S>> d(dy.data(), g_.in_channels, Eigen::Index(g_.in_height) * g_.in_width * batch_);
  bias.grad += d.rowwise().sum();
  im2col(g_, dy, cols_);  // reuse the buffer: the forward's cols are not needed any more
  Eigen::Map<const Mat<S>> xm(x_.data(), g_.out_channels, cols_.cols());
  weight.grad.noalias() += xm * cols_.transpose();
  if (need_dx) {
    dx_.resize(g_.out_size(), batch_);
    Eigen::Map<Mat<S>> dxm(dx_.data(), g_.out_channels, cols_.cols());
    dxm.noalias() = weight.value * cols_;
  } else {
    dx_.resize(0, 0);
  }
  return dx_;
}

// ------------------------------------------------------------------ LSTM
namespace {
template <class S>
void sigmoid_inplace(Eigen::Block<Mat<S>> x) {
  x = (S(1) / (S(1) + (-x.array()).exp())).matrix();
}
}  // namespace

template <class S>
Lstm<S>::Lstm(int input, int hidden, int layers, common::Rng& rng, const std::string& name)
    : hidden_(hidden) {
  fix_eigen_cache_sizes();
  if (layers < 1 || hidden < 1 || input < 1) throw std::invalid_argument(name + ": invalid sizes");
  for (int l = 0; l < layers; ++l) {
    const int in = l == 0 ? input : hidden;
    const std::string p = name + "." + std::to_string(l);
    Layer layer{make_param<S>(p + ".w_input", 4 * hidden, in),
                make_param<S>(p + ".w_hidden", 4 * hidden, hidden),
                make_param<S>(p + ".bias", 4 * hidden, 1),
                {}, {}, {}, {}};
    init_weights(layer.w_input.value, in, hidden, Init::Xavier, rng);
    // One orthogonal block per gate keeps the recurrence well conditioned.
    for (int gate = 0; gate < 4; ++gate) {
      Mat<S> block(hidden, hidden);
      init_orthogonal(block, rng);
      layer.w_hidden.value.middleRows(gate * hidden, hidden) = block;
    }
    layer.bias.value.middleRows(hidden, hidden).setConstant(S(1));
    layers_.push_back(std::move(layer));
  }
}

template <class S>
const std::vector<Mat<S>>& Lstm<S>::forward(const std::vector<Mat<S>>& xs) {
  const int H = hidden_;
  const std::vector<Mat<S>>* input = &xs;
  for (Layer& L : layers_) {
    const size_t T = input->size();
    L.x = *input;
    L.h.assign(T, Mat<S>());
    L.c.assign(T, Mat<S>());
    L.gates.assign(T, Mat<S>());
    for (size_t t = 0; t < T; ++t) {
      const Mat<S>& x = (*input)[t];
      if (x.rows() != L.w_input.value.cols())
        shape_error(L.w_input.name, "input rows", x.rows(), L.w_input.value.cols());
      const Eigen::Index N = x.cols();
      Mat<S>& z = L.gates[t];
      z.resize(4 * H, N);
      z.noalias() = L.w_input.value * x;
      if (t > 0) z.noalias() += L.w_hidden.value * L.h[t - 1];
      z.colwise() += L.bias.value.col(0);
      sigmoid_inplace<S>(z.middleRows(0, 2 * H));
      z.middleRows(2 * H, H) = z.middleRows(2 * H, H).array().tanh().matrix();
      sigmoid_inplace<S>(z.middleRows(3 * H, H));
      const auto i = z.middleRows(0, H).array();
      const auto f = z.middleRows(H, H).array();
      const auto g = z.middleRows(2 * H, H).array();
      const auto o = z.middleRows(3 * H, H).array();
      if (t > 0)
        L.c[t] = (f * L.c[t - 1].array() + i * g).matrix();
      else
        L.c[t] = (i * g).matrix();
      L.h[t] = (o * L.c[t].array().tanh()).matrix();
    }
    input = &L.h;
  }
  return layers_.back().h;
}

template <class S>
std::vector<Mat<S>> Lstm<S>::infer(const std::vector<Mat<S>>& xs) const {
  const int H = hidden_;
  std::vector<Mat<S>> seq = xs;
  for (const Layer& L : layers_) {
    Mat<S> h, c, z;
    for (size_t t = 0; t < seq.size(); ++t) {
      if (seq[t].rows() != L.w_input.value.cols())
        shape_error(L.w_input.name, "input rows", seq[t].rows(), L.w_input.value.cols());
      z.resize(4 * H, seq[t].cols());
      z.noalias() = L.w_input.value * seq[t];
      if (t > 0) z.noalias() += L.w_hidden.value * h;
      z.colwise() += L.bias.value.col(0);
      sigmoid_inplace<S>(z.middleRows(0, 2 * H));
      z.middleRows(2 * H, H) = z.middleRows(2 * H, H).array().tanh().matrix();
      sigmoid_inplace<S>(z.middleRows(3 * H, H));
      if (t > 0)
        c = (z.middleRows(H, H).array() * c.array() +
             z.middleRows(0, H).array() * z.middleRows(2 * H, H).array())
                .matrix();
      else
        c = (z.middleRows(0, H).array() * z.middleRows(2 * H, H).array()).matrix();
      h = (z.middleRows(3 * H, H).array() * c.array().tanh()).matrix();
      seq[t] = h;
    }
  }
  return seq;
}

template <class S>
std::vector<Mat<S>> Lstm<S>::backward(const std::vector<Mat<S>>& dhs, bool need_dx) {
  const int H = hidden_;
  std::vector<Mat<S>> dh_out = dhs;  // dL/dh of the current layer, per step
  for (size_t li = layers_.size(); li-- > 0;) {
    Layer& L = layers_[li];
    const size_t T = L.h.size();
    if (dh_out.size() != T) shape_error(L.w_input.name, "gradient steps", Eigen::Index(dh_out.size()), Eigen::Index(T));
    const Eigen::Index N = L.h[0].cols();
    const bool want_dx = li > 0 || need_dx;
    std::vector<Mat<S>> dx(T);
    Mat<S> dh_next = Mat<S>::Zero(H, N), dc_next = Mat<S>::Zero(H, N);
    Mat<S> dz(4 * H, N);
    for (size_t t = T; t-- > 0;) {
      Mat<S> dh = dh_next;
      if (dh_out[t].size() != 0) dh += dh_out[t];
      const Mat<S>& z = L.gates[t];
      const auto i = z.middleRows(0, H).array();
      const auto f = z.middleRows(H, H).array();
      const auto g = z.middleRows(2 * H, H).array();
      const auto o = z.middleRows(3 * H, H).array();
      const Mat<S> tc = L.c[t].array().tanh().matrix();
      Mat<S> dc = (dc_next.array() + dh.array() * o * (S(1) - tc.array().square())).matrix();
      dz.middleRows(0, H) = (dc.array() * g * i * (S(1) - i)).matrix();
      if (t > 0)
        dz.middleRows(H, H) = (dc.array() * L.c[t - 1].array() * f * (S(1) - f)).matrix();
      else
        dz.middleRows(H, H).setZero();
      dz.middleRows(2 * H, H) = (dc.array() * i * (S(1) - g.square())).matrix();
      dz.middleRows(3 * H, H) = (dh.array() * tc.array() * o * (S(1) - o)).matrix();
      L.w_input.grad.noalias() += dz * L.x[t].transpose();
      L.bias.grad += dz.rowwise().sum();
      if (t > 0) {
        L.w_hidden.grad.noalias() += dz * L.h[t - 1].transpose();
        dh_next.noalias() = L.w_hidden.value.transpose() * dz;
        dc_next = (dc.array() * f).matrix();
      }
      if (want_dx) {
        dx[t].resize(L.w_input.value.cols(), N);
        dx[t].noalias() = L.w_input.value.transpose() * dz;
      }
    }
    dh_out = std::move(dx);
  }
  if (!need_dx) dh_out.clear();
  return dh_out;
}

template <class S>
ParamList<S> Lstm<S>::params() {
  ParamList<S> out;
  for (Layer& L : layers_) {
    out.push_back(&L.w_input);
    out.push_back(&L.w_hidden);
    out.push_back(&L.bias);
  }
  return out;
}

// ---------------------------------------------------------------- losses
template <class S>
S mse_loss(const Mat<S>& pred, const Mat<S>& target, Mat<S>* dpred) {
  const S n = S(pred.size());
  const Mat<S> diff = pred - target;
  if (dpred) *dpred = diff * (S(2) / n);
  return diff.squaredNorm() / n;
}

template <class S>
S sse_loss(const Mat<S>& pred, const Mat<S>& target, Mat<S>* dpred) {
  const S n = S(pred.cols());
  const Mat<S> diff = pred - target;
  if (dpred) *dpred = diff * (S(2) / n);
  return diff.squaredNorm() / n;
}

template <class S>
S gaussian_kl(const Mat<S>& mu, const Mat<S>& logvar, Mat<S>* dmu, Mat<S>* dlogvar) {
  const S n = S(mu.cols());
  const auto var = logvar.array().exp();
  const S kl = S(0.5) * (mu.array().square() + var - S(1) - logvar.array()).sum() / n;
  if (dmu) *dmu = mu / n;
  if (dlogvar) *dlogvar = (S(0.5) * (var - S(1)) / n).matrix();
  return kl;
}

template <class S>
S gaussian_nll(const Mat<S>& mu, const Mat<S>& logvar, const Mat<S>& target, Mat<S>* dmu,
               Mat<S>* dlogvar) {
  const S n = S(mu.cols());
  const S lo = S(-8), hi = S(8);
  const Mat<S> lv = logvar.cwiseMax(lo).cwiseMin(hi);
  const auto inv_var = (-lv.array()).exp();
  const auto diff = (mu - target).array();
  const S half_log_2pi = S(0.91893853320467274178);
  const S loss = (S(0.5) * (lv.array() + diff.square() * inv_var) + half_log_2pi).sum() / n;
  if (dmu) *dmu = (diff * inv_var / n).matrix();
  if (dlogvar) {
    *dlogvar = (S(0.5) * (S(1) - diff.square() * inv_var) / n).matrix();
    *dlogvar = (logvar.array() < lo || logvar.array() > hi).select(S(0), *dlogvar);
  }
  return loss;
}

template <class S>
Mat<S> reparameterize(const Mat<S>& mu, const Mat<S>& logvar, const Mat<S>& eps) {
  return (mu.array() + (S(0.5) * logvar.array()).exp() * eps.array()).matrix();
}

template <class S>
void reparameterize_backward(const Mat<S>& logvar, const Mat<S>& eps, const Mat<S>& dz,
                             Mat<S>& dmu, Mat<S>& dlogvar) {
  dmu = dz;
  dlogvar = (dz.array() * S(0.5) * (S(0.5) * logvar.array()).exp() * eps.array()).matrix();
}

template <class S>
Mat<S> normal_matrix(int rows, int cols, common::Rng& rng) {
  Mat<S> m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = S(rng.normal());
  return m;
}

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

// --------------------------------------------------------- instantiation
#define LEARN_INSTANTIATE(S)                                                                  \
  template void zero_grad<S>(const ParamList<S>&);                                            \
  template uint64_t hash_params<S>(const ParamList<S>&, uint64_t);                            \
  template void polyak_update<S>(const ParamList<S>&, const ParamList<S>&, S);                \
  template void copy_params<S>(const ParamList<S>&, const ParamList<S>&);                     \
  template void init_weights<S>(Mat<S>&, int, int, Init, common::Rng&);                       \
  template void init_orthogonal<S>(Mat<S>&, common::Rng&);                                    \
  template void activate<S>(Activation, Mat<S>&);                                             \
  template Mat<S> activation_backward<S>(Activation, const Mat<S>&, const Mat<S>&);           \
  template void activation_backward_inplace<S>(Activation, const Mat<S>&, Mat<S>&);           \
  template class Linear<S>;                                                                   \
  template class Mlp<S>;                                                                      \
  template void im2col<S>(const ConvGeometry&, const Mat<S>&, Mat<S>&);                       \
  template void col2im<S>(const ConvGeometry&, const Mat<S>&, int, Mat<S>&);                  \
  template class Conv2d<S>;                                                                   \
  template class ConvTranspose2d<S>;                                                          \
  template class Lstm<S>;                                                                     \
  template S mse_loss<S>(const Mat<S>&, const Mat<S>&, Mat<S>*);                              \
  template S sse_loss<S>(const Mat<S>&, const Mat<S>&, Mat<S>*);                              \
  template S gaussian_kl<S>(const Mat<S>&, const Mat<S>&, Mat<S>*, Mat<S>*);                  \
  template S gaussian_nll<S>(const Mat<S>&, const Mat<S>&, const Mat<S>&, Mat<S>*, Mat<S>*);  \
  template Mat<S> reparameterize<S>(const Mat<S>&, const Mat<S>&, const Mat<S>&);             \
  template void reparameterize_backward<S>(const Mat<S>&, const Mat<S>&, const Mat<S>&,       \
                                           Mat<S>&, Mat<S>&);                                 \
  template Mat<S> normal_matrix<S>(int, int, common::Rng&);                                   \
  template class Adam<S>;

LEARN_INSTANTIATE(float)
LEARN_INSTANTIATE(double)

}  // namespace learn
