// The small neural-network core: layers with hand-written forward and
// backward passes (no autograd), losses, Adam, seeded initializers.
//
// Layout: a batch is a matrix with one sample per COLUMN (features x batch).
// Images are stored per column in HWC order (channel fastest, then x, then
// y), so a convolution is one GEMM over all positions of the whole batch.
//
// Every layer is a template on the scalar type: production uses float, the
// tests check every gradient against finite differences in double.
// Backward passes ACCUMULATE into Param::grad; call zero_grad first.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "common/rng.h"

namespace learn {

template <class S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
using MatF = Mat<float>;

// Fixes Eigen's GEMM blocking (which otherwise follows the CPU's cache sizes
// and so changes results between machines). Every layer constructor calls it;
// it is idempotent and cheap. Values: L1 32 KiB, L2 512 KiB, L3 8 MiB.
void fix_eigen_cache_sizes();

template <class S>
struct Param {
  std::string name;
  Mat<S> value;
  Mat<S> grad;  // same shape as value
};

template <class S>
using ParamList = std::vector<Param<S>*>;

template <class S>
void zero_grad(const ParamList<S>& params);
// xxh64 chained over every parameter's name, shape and values (the golden
// weight hash of the tests).
template <class S>
uint64_t hash_params(const ParamList<S>& params, uint64_t seed = 0);
// target <- tau * source + (1 - tau) * target, parameter by parameter.
template <class S>
void polyak_update(const ParamList<S>& target, const ParamList<S>& source, S tau);
template <class S>
void copy_params(const ParamList<S>& target, const ParamList<S>& source);

enum class Init {
  He,      // N(0, 2 / fan_in): layers followed by ReLU
  Xavier,  // U(+-sqrt(6 / (fan_in + fan_out))): tanh, sigmoid, linear outputs
};
template <class S>
void init_weights(Mat<S>& w, int fan_in, int fan_out, Init init, common::Rng& rng);
// Rows-by-cols matrix with orthonormal rows or columns (modified Gram-Schmidt
// in double on Gaussian draws, so it does not depend on Eigen's blocking).
template <class S>
void init_orthogonal(Mat<S>& w, common::Rng& rng);

// ---- Activations: y = f(x); the backward takes y (not x). ----
enum class Activation { Identity, Relu, Tanh, Sigmoid };
template <class S>
void activate(Activation a, Mat<S>& x);  // in place
// y = f(x) in one pass over memory (x and y may be the same matrix): a layer's
// output buffer copied and activated at once. The same bits as activate.
template <class S>
void activate_into(Activation a, const Mat<S>& x, Mat<S>& y);
template <class S>
Mat<S> activation_backward(Activation a, const Mat<S>& y, const Mat<S>& dy);
// The same, overwriting dy (no allocation: the VAE's large gradients).
template <class S>
void activation_backward_inplace(Activation a, const Mat<S>& y, Mat<S>& dy);
// dx = the backward of dy, in one pass (dy and dx may be the same matrix).
template <class S>
void activation_backward_into(Activation a, const Mat<S>& y, const Mat<S>& dy, Mat<S>& dx);

// ---- Linear: y = W x + b ----
// The products' kernels: Eigen's GEMM, or the fixed-order kernels of
// learn/kernels.h (float only; a double layer always uses Eigen), which give
// the same bits with AVX2 and with AVX-512, and for a batch of one as for a
// batch of many, but not Eigen's bits. Conv2d and ConvTranspose2d take the
// same choice for their products (im2col, col2im and the bias are the same
// code either way).
enum class DenseKernel { Eigen, FixedOrder };

template <class S>
class Linear {
 public:
  Linear(int in, int out, Init init, common::Rng& rng, const std::string& name,
         DenseKernel kernel = DenseKernel::Eigen);
  const Mat<S>& forward(const Mat<S>& x);  // keeps x for the backward
  Mat<S> infer(const Mat<S>& x) const;     // no cache
  // Returns dL/dx (empty when !need_dx); adds dL/dW, dL/db unless !param_grads.
  Mat<S> backward(const Mat<S>& dy, bool need_dx = true, bool param_grads = true);
  ParamList<S> params() { return {&weight, &bias}; }
  int in() const { return int(weight.value.cols()); }
  int out() const { return int(weight.value.rows()); }
  DenseKernel kernel() const { return kernel_; }

  Param<S> weight;  // out x in
  Param<S> bias;    // out x 1

 private:
  bool fixed_order() const;
  DenseKernel kernel_;
  Mat<S> x_, y_;
  Mat<S> wt_;  // FixedOrder: W transposed, packed for the input gradient
};

// ---- MLP: Linear layers with ReLU between and a chosen output activation ----
// HiddenNorm::Layer normalizes every hidden layer's pre-activation per sample
// to mean 0 and variance 1 before its ReLU (layer normalization, Ba et al.
// 2016) without a gain or bias: the next layer's weights scale each unit, and
// the parameters, and so a checkpoint's records, are those of the plain MLP.
enum class HiddenNorm { None, Layer };

template <class S>
class Mlp {
 public:
  Mlp(int in, const std::vector<int>& hidden, int out, Activation output, common::Rng& rng,
      const std::string& name, HiddenNorm norm = HiddenNorm::None, DenseKernel kernel = DenseKernel::Eigen);
  const Mat<S>& forward(const Mat<S>& x);
  Mat<S> infer(const Mat<S>& x) const;
  // dy is dL/d(output after the output activation).
  Mat<S> backward(const Mat<S>& dy, bool need_dx = true, bool param_grads = true);
  ParamList<S> params();
  int in() const { return layers_.front().in(); }
  int out() const { return layers_.back().out(); }

 private:
  std::vector<Linear<S>> layers_;
  std::vector<Mat<S>> outputs_;  // post-activation output of every layer
  Activation output_;
  HiddenNorm norm_;
  std::vector<Mat<S>> normalized_;  // HiddenNorm::Layer: each hidden layer's normalized pre-activation
  std::vector<Mat<S>> inv_std_;     // and its 1 / standard deviation per sample (1 x N)
};

// FixedOrder convolutions read their patches in place from a zero-padded
// copy of the image (kernels::Patches); with this set they go through an
// im2col matrix instead, as before. The same bits either way: tests and
// profiles compare the two. Process-wide; not thread-safe against running layers.
void set_fixed_order_im2col(bool on);
bool fixed_order_im2col();

// ---- Convolution geometry (of the forward, "big to small" direction) ----
struct ConvGeometry {
  int in_channels = 1, in_height = 1, in_width = 1;
  int out_channels = 1;
  int kernel = 3, stride = 1, padding = 0;
  int out_height() const { return (in_height + 2 * padding - kernel) / stride + 1; }
  int out_width() const { return (in_width + 2 * padding - kernel) / stride + 1; }
  int in_size() const { return in_channels * in_height * in_width; }
  int out_size() const { return out_channels * out_height() * out_width(); }
  int patch_size() const { return in_channels * kernel * kernel; }
};

// cols: patch_size x (out_h * out_w * batch); column n*P + oy*out_w + ox, row
// (ky*kernel + kx)*in_channels + c. Out-of-image taps are 0.
template <class S>
void im2col(const ConvGeometry& g, const Mat<S>& x, Mat<S>& cols);
// The adjoint: adds every column entry back onto the pixel it came from.
template <class S>
void col2im(const ConvGeometry& g, const Mat<S>& cols, int batch, Mat<S>& x);

// Conv2d: x (in_size x N) -> y (out_size x N), im2col + one GEMM.
template <class S>
class Conv2d {
 public:
  Conv2d(const ConvGeometry& g, Init init, common::Rng& rng, const std::string& name,
         DenseKernel kernel = DenseKernel::Eigen);
  const Mat<S>& forward(const Mat<S>& x);
  // The returned dL/dx lives in the layer until its next backward.
  const Mat<S>& backward(const Mat<S>& dy, bool need_dx = true);
  ParamList<S> params() { return {&weight, &bias}; }
  const ConvGeometry& geometry() const { return g_; }

  Param<S> weight;  // out_channels x patch_size
  Param<S> bias;    // out_channels x 1

 private:
  bool fixed_order() const;
  ConvGeometry g_;
  DenseKernel kernel_;
  Mat<S> cols_, dcols_, y_, dx_;  // kept: large, and the same size every step
  Mat<S> wt_;                     // FixedOrder: W transposed
  // FixedOrder: the input zero-padded and its patches' offsets (no im2col);
  // a block of the input gradient's patch columns (no dcols matrix).
  std::vector<float> pad_, block_;
  std::vector<int> patch_rows_, patch_cols_;
  int batch_ = 0;
};

// ConvTranspose2d: the adjoint of the convolution `g` (small to big), used by
// the decoder. Input: g.out_size() x N (g.out_channels channels); output:
// g.in_size() x N (g.in_channels channels). Sizing it from the big side avoids
// output-padding arithmetic: the decoder mirrors the encoder's geometries.
template <class S>
class ConvTranspose2d {
 public:
  ConvTranspose2d(const ConvGeometry& g, Init init, common::Rng& rng, const std::string& name,
                  DenseKernel kernel = DenseKernel::Eigen);
  const Mat<S>& forward(const Mat<S>& x);
  // The returned dL/dx lives in the layer until its next backward.
  const Mat<S>& backward(const Mat<S>& dy, bool need_dx = true);
  ParamList<S> params() { return {&weight, &bias}; }
  const ConvGeometry& geometry() const { return g_; }

  Param<S> weight;  // g.out_channels x g.patch_size()
  Param<S> bias;    // g.in_channels x 1

 private:
  bool fixed_order() const;
  ConvGeometry g_;
  DenseKernel kernel_;
  Mat<S> x_, y_, cols_, dx_;
  Mat<S> wt_;  // FixedOrder: W transposed
  // FixedOrder backward: dy zero-padded and its patches' offsets (no im2col);
  // forward: a block of the patch columns (no cols matrix).
  std::vector<float> pad_, block_;
  std::vector<int> patch_rows_, patch_cols_;
  int batch_ = 0;
};

// ---- LSTM: multi-layer, zero initial state, backpropagation through time ----
// Gates stacked as (input, forget, cell, output); forget bias starts at 1.
template <class S>
class Lstm {
 public:
  // kernel: the gate products (z = b + W_x x + W_h h, one chain per gate
  // value on FixedOrder) and their gradients; the gates' pointwise math is
  // the same code either way.
  Lstm(int input, int hidden, int layers, common::Rng& rng, const std::string& name,
       DenseKernel kernel = DenseKernel::Eigen);
  // xs[t]: input x N. Returns the last layer's hidden state per step (hidden x N).
  const std::vector<Mat<S>>& forward(const std::vector<Mat<S>>& xs);
  std::vector<Mat<S>> infer(const std::vector<Mat<S>>& xs) const;
  // dhs[t]: dL/dh of the last layer at step t (an empty matrix means zero).
  // Returns dL/dx per step (empty when !need_dx).
  std::vector<Mat<S>> backward(const std::vector<Mat<S>>& dhs, bool need_dx = true);
  ParamList<S> params();
  int hidden() const { return hidden_; }

 private:
  struct Layer {
    Param<S> w_input, w_hidden, bias;  // 4H x in, 4H x H, 4H x 1
    std::vector<Mat<S>> x, h, c, gates;  // per step: x[t], h[t], c[t], activated gates
  };
  bool fixed_order() const;
  int hidden_;
  DenseKernel kernel_;
  std::vector<Layer> layers_;
  Mat<S> wt_x_, wt_h_;  // FixedOrder backward: W_x and W_h transposed, once per layer
};

// ---- Losses: return the loss, write dL/d(inputs) when the pointers are set ----
// Mean over all elements of (pred - target)^2.
template <class S>
S mse_loss(const Mat<S>& pred, const Mat<S>& target, Mat<S>* dpred);
// Sum over features of (pred - target)^2, mean over the batch (columns).
template <class S>
S sse_loss(const Mat<S>& pred, const Mat<S>& target, Mat<S>* dpred);
// KL(N(mu, exp(logvar)) || N(0, 1)): sum over latents, mean over the batch.
template <class S>
S gaussian_kl(const Mat<S>& mu, const Mat<S>& logvar, Mat<S>* dmu, Mat<S>* dlogvar);
// -log N(target; mu, exp(logvar)): sum over dimensions, mean over the batch.
// logvar is clamped to [-8, 8] (no gradient past the clamp) for stability.
template <class S>
S gaussian_nll(const Mat<S>& mu, const Mat<S>& logvar, const Mat<S>& target, Mat<S>* dmu,
               Mat<S>* dlogvar);
// The reparameterization trick: z = mu + exp(logvar / 2) * eps.
template <class S>
Mat<S> reparameterize(const Mat<S>& mu, const Mat<S>& logvar, const Mat<S>& eps);
template <class S>
void reparameterize_backward(const Mat<S>& logvar, const Mat<S>& eps, const Mat<S>& dz,
                             Mat<S>& dmu, Mat<S>& dlogvar);
// Standard normal draws from a seeded stream, column by column.
template <class S>
Mat<S> normal_matrix(int rows, int cols, common::Rng& rng);

// ---- Adam with bias correction (Kingma & Ba) ----
class CheckpointWriter;
class CheckpointReader;

template <class S>
class Adam {
 public:
  struct Options {
    double lr = 1e-3, beta1 = 0.9, beta2 = 0.999, eps = 1e-8;
  };
  Adam(ParamList<S> params, Options options);
  // p -= lr * m_hat / (sqrt(v_hat) + eps), with m_hat = m / (1 - beta1^t).
  void step();
  int64_t steps() const { return t_; }
  const Options& options() const { return options_; }
  // Moments, step count and beta powers under `prefix`.
  void save(CheckpointWriter& w, const std::string& prefix) const;
  void load(const CheckpointReader& r, const std::string& prefix);
  uint64_t hash(uint64_t seed = 0) const;  // moments, step count, beta powers

 private:
  ParamList<S> params_;
  Options options_;
  std::vector<Mat<S>> m_, v_;
  int64_t t_ = 0;
  double beta1_pow_ = 1.0, beta2_pow_ = 1.0;  // running products: no pow()
};

}  // namespace learn
