// The stacked LSTM.
#include "learn/nn.h"

#include <cmath>
#include <type_traits>

#include "learn/kernels.h"

#include "nn_internal.h"

namespace learn {

using detail::make_param;
using detail::shape_error;

// ------------------------------------------------------------------ LSTM
namespace {
template <class S>
void sigmoid_inplace(Eigen::Block<Mat<S>> x) {
  x = (S(1) / (S(1) + (-x.array()).exp())).matrix();
}

// z = b (+) W_x x (+) W_h h_prev on the fixed-order kernels: one chain per
// element, bias first (Eigen's path adds the bias last).
template <class S>
bool gate_products_fixed(const Mat<S>& w_x, const Mat<S>& w_h, const Mat<S>& b, const Mat<S>& x,
                         const Mat<S>* h_prev, Mat<S>& z) {
  if constexpr (std::is_same_v<S, float>) {
    const int rows = int(w_x.rows()), n = int(x.cols());
    kernels::dense_forward(rows, int(w_x.cols()), n, w_x.data(), b.data(), x.data(), z.data());
    if (h_prev) kernels::dense_forward_accumulate(rows, int(w_h.cols()), n, w_h.data(), h_prev->data(), z.data());
    return true;
  }
  return false;
}
}  // namespace

template <class S>
bool Lstm<S>::fixed_order() const {
  return std::is_same_v<S, float> && kernel_ == DenseKernel::FixedOrder;
}

template <class S>
Lstm<S>::Lstm(int input, int hidden, int layers, common::Rng& rng, const std::string& name, DenseKernel kernel)
    : hidden_(hidden), kernel_(kernel) {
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
      if (!fixed_order() || !gate_products_fixed(L.w_input.value, L.w_hidden.value, L.bias.value, x,
                                                 t > 0 ? &L.h[t - 1] : nullptr, z)) {
        z.noalias() = L.w_input.value * x;
        if (t > 0) z.noalias() += L.w_hidden.value * L.h[t - 1];
        z.colwise() += L.bias.value.col(0);
      }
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
      if (!fixed_order() ||
          !gate_products_fixed(L.w_input.value, L.w_hidden.value, L.bias.value, seq[t], t > 0 ? &h : nullptr, z)) {
        z.noalias() = L.w_input.value * seq[t];
        if (t > 0) z.noalias() += L.w_hidden.value * h;
        z.colwise() += L.bias.value.col(0);
      }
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
    const int in = int(L.w_input.value.cols());
    if constexpr (std::is_same_v<S, float>) {
      if (fixed_order()) {
        wt_h_.resize(H, 4 * H);
        kernels::transpose(4 * H, H, L.w_hidden.value.data(), wt_h_.data());
        if (want_dx) {
          wt_x_.resize(in, 4 * H);
          kernels::transpose(4 * H, in, L.w_input.value.data(), wt_x_.data());
        }
      }
    }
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
      if constexpr (std::is_same_v<S, float>) {
        if (fixed_order()) {
          // W^T dz as the forward product of the transposed W: dense_backward_input's chain.
          kernels::dense_backward_weight(4 * H, in, int(N), dz.data(), L.x[t].data(), L.w_input.grad.data(),
                                         L.bias.grad.data());
          if (t > 0) {
            kernels::dense_backward_weight(4 * H, H, int(N), dz.data(), L.h[t - 1].data(), L.w_hidden.grad.data(),
                                           nullptr);
            kernels::dense_forward(H, 4 * H, int(N), wt_h_.data(), nullptr, dz.data(), dh_next.data());
            dc_next = (dc.array() * f).matrix();
          }
          if (want_dx) {
            dx[t].resize(in, N);
            kernels::dense_forward(in, 4 * H, int(N), wt_x_.data(), nullptr, dz.data(), dx[t].data());
          }
          continue;
        }
      }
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

#define LEARN_INSTANTIATE(S) \
  template class Lstm<S>;

LEARN_INSTANTIATE(float)
LEARN_INSTANTIATE(double)
#undef LEARN_INSTANTIATE

}  // namespace learn
