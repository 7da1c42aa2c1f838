// Convolutions: im2col / col2im, Conv2d and ConvTranspose2d.
#include "learn/nn.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <type_traits>

#include "learn/kernels.h"
#include "learn/profile.h"

#include "nn_internal.h"

namespace learn {

using detail::make_param;
using detail::shape_error;

// ---------------------------------------------------------- im2col, conv
namespace {
// A copy; short ones (a few channels) inline rather than through memcpy.
template <class S>
inline void copy_values(S* dst, const S* src, int n) {
  if (n >= 32)
    std::memcpy(dst, src, sizeof(S) * size_t(n));
  else
    for (int i = 0; i < n; ++i) dst[i] = src[i];
}
}  // namespace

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
        const int ix0 = ox * g.stride - g.padding;
        const bool row_inside = ix0 >= 0 && ix0 + k <= g.in_width;
        for (int ky = 0; ky < k; ++ky) {
          const int iy = oy * g.stride - g.padding + ky;
          S* dst = col + ky * k * c;
          if (iy < 0 || iy >= g.in_height) {
            std::fill(dst, dst + k * c, S(0));
          } else if (row_inside) {  // the k taps of this row are k * c contiguous values on both sides
            copy_values(dst, img + (Eigen::Index(iy) * g.in_width + ix0) * c, k * c);
          } else {
            for (int kx = 0; kx < k; ++kx) {
              const int ix = ix0 + kx;
              if (ix < 0 || ix >= g.in_width)
                std::fill(dst + kx * c, dst + (kx + 1) * c, S(0));
              else
                copy_values(dst + kx * c, img + (Eigen::Index(iy) * g.in_width + ix) * c, c);
            }
          }
        }
      }
  }
}

namespace {
// col2im's adds for the columns first .. first + count - 1 (of the whole
// batch's), read from cols (ld values a column): whole or in blocks, every
// image value gets the same adds in the same order, columns ascending.
template <class S>
void col2im_columns(const ConvGeometry& g, const S* cols, long ld, long first, long count, S* x) {
  const int oh = g.out_height(), ow = g.out_width(), c = g.in_channels, k = g.kernel;
  const long positions = long(oh) * ow, in_size = g.in_size();
  for (long q = first; q < first + count; ++q) {
    const long n = q / positions, pos = q % positions;
    const int oy = int(pos / ow), ox = int(pos % ow);
    S* img = x + n * in_size;
    const S* col = cols + (q - first) * ld;
    const int ix0 = ox * g.stride - g.padding;
    const bool row_inside = ix0 >= 0 && ix0 + k <= g.in_width;
    for (int ky = 0; ky < k; ++ky) {
      const int iy = oy * g.stride - g.padding + ky;
      if (iy < 0 || iy >= g.in_height) continue;
      if (row_inside) {  // k * c contiguous values on both sides; each still gets one add, in the same order
        const S* src = col + ky * k * c;
        S* dst = img + (long(iy) * g.in_width + ix0) * c;
        for (int i = 0; i < k * c; ++i) dst[i] += src[i];
        continue;
      }
      for (int kx = 0; kx < k; ++kx) {
        const int ix = ix0 + kx;
        if (ix < 0 || ix >= g.in_width) continue;
        const S* src = col + (ky * k + kx) * c;
        S* dst = img + (long(iy) * g.in_width + ix) * c;
        for (int ch = 0; ch < c; ++ch) dst[ch] += src[ch];
      }
    }
  }
}

struct Col2imBlocks {
  const ConvGeometry* g;
  float* x;
};

void col2im_block(void* ctx, const float* block, int n0, int ncols) {
  const auto* c = static_cast<const Col2imBlocks*>(ctx);
  col2im_columns<float>(*c->g, block, c->g->patch_size(), n0, ncols, c->x);
}

// x (g.in_size() x batch) = col2im(W^T dy) with the patch matrix never
// formed: the fixed-order dX product in blocks, each scattered while in cache.
void dx_col2im_fixed(const ConvGeometry& g, int out, const float* w, const float* dy, int batch, Mat<float>& wt,
                     std::vector<float>& block, Mat<float>& x) {
  const int p = g.patch_size(), n = g.out_height() * g.out_width() * batch;
  wt.resize(p, out);
  block.resize(size_t(p) * kernels::kBlockColumns);
  x.setZero(g.in_size(), batch);
  Col2imBlocks ctx{&g, x.data()};
  kernels::dense_backward_input_blocks(kernels::active_isa(), out, p, n, w, dy, wt.data(), block.data(), col2im_block,
                                       &ctx);
}
}  // namespace

template <class S>
void col2im(const ConvGeometry& g, const Mat<S>& cols, int batch, Mat<S>& x) {
  x.setZero(g.in_size(), batch);
  col2im_columns<S>(g, cols.data(), cols.rows(), 0, long(g.out_height()) * g.out_width() * batch, x.data());
}

namespace {
// The zero-padded images and the offsets of their patches: what im2col
// copies out (rows (ky*k + kx)*c + ch, columns n*P + oy*ow + ox), read in
// place by the fixed-order kernels. The padded image holds exactly the rows
// and columns the taps reach, so it is smaller than the input times k^2/s^2
// that im2col writes.
kernels::Patches padded_patches(const ConvGeometry& g, const float* x, int batch, std::vector<float>& pad,
                                std::vector<int>& rows, std::vector<int>& cols) {
  const int oh = g.out_height(), ow = g.out_width(), c = g.in_channels, k = g.kernel, s = g.stride, p = g.padding;
  const int hp = (oh - 1) * s + k, wp = (ow - 1) * s + k;
  const long plane = long(hp) * wp * c, in_plane = long(g.in_height) * g.in_width * c;
  pad.resize(size_t(plane) * size_t(batch));
  const int copy_w = std::max(0, std::min(g.in_width, wp - p));  // image columns the taps reach
  for (int n = 0; n < batch; ++n) {
    const float* img = x + n * in_plane;
    float* dst = pad.data() + n * plane;
    for (int y = 0; y < hp; ++y) {
      float* row = dst + long(y) * wp * c;
      const int iy = y - p;
      if (iy < 0 || iy >= g.in_height) {
        std::fill(row, row + long(wp) * c, 0.0f);
        continue;
      }
      std::fill(row, row + long(p) * c, 0.0f);
      std::memcpy(row + long(p) * c, img + long(iy) * g.in_width * c, sizeof(float) * size_t(copy_w) * size_t(c));
      std::fill(row + long(p + copy_w) * c, row + long(wp) * c, 0.0f);
    }
  }
  const int positions = oh * ow;
  if (rows.size() != size_t(g.patch_size())) {
    rows.resize(size_t(g.patch_size()));
    for (int ky = 0; ky < k; ++ky)
      for (int kx = 0; kx < k; ++kx)
        for (int ch = 0; ch < c; ++ch) rows[size_t((ky * k + kx) * c + ch)] = (ky * wp + kx) * c + ch;
  }
  if (cols.size() != size_t(positions) * size_t(batch)) {
    cols.resize(size_t(positions) * size_t(batch));
    for (int n = 0; n < batch; ++n)
      for (int oy = 0; oy < oh; ++oy)
        for (int ox = 0; ox < ow; ++ox)
          cols[size_t(n) * positions + size_t(oy) * ow + ox] = int(n * plane + (long(oy) * s * wp + long(ox) * s) * c);
  }
  kernels::Patches out;
  out.image = pad.data();
  out.rows = g.patch_size();
  out.cols = positions * batch;
  out.row_offset = rows.data();
  out.col_offset = cols.data();
  return out;
}

std::atomic<bool> g_im2col{false};
}  // namespace

void set_fixed_order_im2col(bool on) { g_im2col.store(on, std::memory_order_relaxed); }
bool fixed_order_im2col() { return g_im2col.load(std::memory_order_relaxed); }

namespace {
// The offsets are ints: a batch whose padded images pass 2^31 floats takes the im2col path (the same bits).
bool patches_fit(const ConvGeometry& g, int batch) {
  const long hp = long(g.out_height() - 1) * g.stride + g.kernel, wp = long(g.out_width() - 1) * g.stride + g.kernel;
  return !fixed_order_im2col() && hp * wp * g.in_channels * batch < 2147483647L;
}

void check_geometry(const ConvGeometry& g, const std::string& name) {
  if (g.kernel < 1 || g.stride < 1 || g.padding < 0 || g.in_channels < 1 || g.out_channels < 1 ||
      g.out_height() < 1 || g.out_width() < 1)
    throw std::invalid_argument(name + ": invalid convolution geometry");
}
}  // namespace

template <class S>
Conv2d<S>::Conv2d(const ConvGeometry& g, Init init, common::Rng& rng, const std::string& name, DenseKernel kernel)
    : weight(make_param<S>(name + ".weight", g.out_channels, g.patch_size())),
      bias(make_param<S>(name + ".bias", g.out_channels, 1)),
      g_(g),
      kernel_(kernel) {
  fix_eigen_cache_sizes();
  check_geometry(g, name);
  init_weights(weight.value, g.patch_size(), g.out_channels * g.kernel * g.kernel, init, rng);
}

template <class S>
bool Conv2d<S>::fixed_order() const {
  return std::is_same_v<S, float> && kernel_ == DenseKernel::FixedOrder;
}

template <class S>
const Mat<S>& Conv2d<S>::forward(const Mat<S>& x) {
  if (x.rows() != g_.in_size()) shape_error(weight.name, "input rows", x.rows(), g_.in_size());
  batch_ = int(x.cols());
  y_.resize(g_.out_size(), batch_);
  if constexpr (std::is_same_v<S, float>) {
    if (fixed_order() && patches_fit(g_, batch_)) {
      profile::Scope s(weight.name, "pad");
      const kernels::Patches p = padded_patches(g_, x.data(), batch_, pad_, patch_rows_, patch_cols_);
      s.stop();
      profile::Scope f(weight.name, "fwd");
      kernels::patches_forward(g_.out_channels, p, weight.value.data(), bias.value.data(), y_.data());
      return y_;
    }
  }
  {
    profile::Scope s(weight.name, "im2col");
    im2col(g_, x, cols_);
  }
  profile::Scope s(weight.name, "fwd");
  Eigen::Map<Mat<S>> y(y_.data(), g_.out_channels, cols_.cols());
  if constexpr (std::is_same_v<S, float>) {
    if (fixed_order()) {  // too large a batch for the patches' offsets
      pad_.clear();       // tells backward to use cols_
      kernels::dense_forward(g_.out_channels, g_.patch_size(), int(cols_.cols()), weight.value.data(),
                             bias.value.data(), cols_.data(), y.data());
      return y_;
    }
  }
  y.noalias() = weight.value * cols_;
  y.colwise() += bias.value.col(0);
  return y_;
}

template <class S>
const Mat<S>& Conv2d<S>::backward(const Mat<S>& dy, bool need_dx) {
  if (dy.rows() != g_.out_size() || dy.cols() != batch_)
    shape_error(weight.name, "gradient columns", dy.cols(), batch_);
  const Eigen::Index positions = Eigen::Index(g_.out_height()) * g_.out_width() * batch_;
  Eigen::Map<const Mat<S>> d(dy.data(), g_.out_channels, positions);
  bool done = false;
  if constexpr (std::is_same_v<S, float>) {
    if (fixed_order()) {
      const int o = g_.out_channels, p = g_.patch_size(), n = int(positions);
      {
        profile::Scope s(weight.name, "dW");
        if (!pad_.empty()) {
          kernels::Patches pp;  // the forward's padded input, still in pad_
          pp.image = pad_.data(), pp.rows = p, pp.cols = n;
          pp.row_offset = patch_rows_.data(), pp.col_offset = patch_cols_.data();
          kernels::patches_backward_weight(o, pp, d.data(), weight.grad.data(), bias.grad.data());
        } else {
          kernels::dense_backward_weight(o, p, n, d.data(), cols_.data(), weight.grad.data(), bias.grad.data());
        }
      }
      if (need_dx && !fixed_order_im2col()) {
        profile::Scope s(weight.name, "dX+col2im");
        dx_col2im_fixed(g_, o, weight.value.data(), d.data(), batch_, wt_, block_, dx_);
        return dx_;
      }
      if (need_dx) {
        profile::Scope s(weight.name, "dX");
        dcols_.resize(p, n);
        wt_.resize(p, o);
        kernels::dense_backward_input(o, p, n, weight.value.data(), d.data(), dcols_.data(), wt_.data());
      }
      done = true;
    }
  }
  if (!done) {
    {
      profile::Scope s(weight.name, "dW");
      weight.grad.noalias() += d * cols_.transpose();
      bias.grad += d.rowwise().sum();
    }
    if (need_dx) {
      profile::Scope s(weight.name, "dX");
      dcols_.resize(cols_.rows(), cols_.cols());
      dcols_.noalias() = weight.value.transpose() * d;
    }
  }
  profile::Scope s(weight.name, "col2im");
  if (need_dx)
    col2im(g_, dcols_, batch_, dx_);
  else
    dx_.resize(0, 0);
  return dx_;
}

template <class S>
ConvTranspose2d<S>::ConvTranspose2d(const ConvGeometry& g, Init init, common::Rng& rng,
                                    const std::string& name, DenseKernel kernel)
    : weight(make_param<S>(name + ".weight", g.out_channels, g.patch_size())),
      bias(make_param<S>(name + ".bias", g.in_channels, 1)),
      g_(g),
      kernel_(kernel) {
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
  {
    profile::Scope s(weight.name, "copy");
    x_ = x;
  }
  profile::Scope s(weight.name, "fwd");
  Eigen::Map<const Mat<S>> xm(x_.data(), g_.out_channels,
                              Eigen::Index(g_.out_height()) * g_.out_width() * batch_);
  bool scattered = false;
  if constexpr (std::is_same_v<S, float>) {
    if (fixed_order() && !fixed_order_im2col()) {
      s.stop();
      profile::Scope f(weight.name, "fwd+col2im");
      dx_col2im_fixed(g_, g_.out_channels, weight.value.data(), xm.data(), batch_, wt_, block_, y_);
      scattered = true;
    }
  }
  if (!scattered) cols_.resize(g_.patch_size(), xm.cols());
  if (scattered) {
  } else if (fixed_order()) {
    if constexpr (std::is_same_v<S, float>) {
      wt_.resize(g_.patch_size(), g_.out_channels);
      kernels::dense_backward_input(g_.out_channels, g_.patch_size(), int(xm.cols()), weight.value.data(), xm.data(),
                                    cols_.data(), wt_.data());
    }
  } else {
    cols_.noalias() = weight.value.transpose() * xm;
  }
  s.stop();
  profile::Scope s2(weight.name, "col2im");
  if (!scattered) col2im(g_, cols_, batch_, y_);
  s2.stop();
  profile::Scope s3(weight.name, "bias");
  Eigen::Map<Mat<S>> y(y_.data(), g_.in_channels, Eigen::Index(g_.in_height) * g_.in_width * batch_);
  y.colwise() += bias.value.col(0);
  return y_;
}

template <class S>
const Mat<S>& ConvTranspose2d<S>::backward(const Mat<S>& dy, bool need_dx) {
  if (dy.rows() != g_.in_size() || dy.cols() != batch_)
    shape_error(weight.name, "gradient columns", dy.cols(), batch_);
  Eigen::Map<const Mat<S>> d(dy.data(), g_.in_channels, Eigen::Index(g_.in_height) * g_.in_width * batch_);
  {
    profile::Scope s(weight.name, "bias");
    bias.grad += d.rowwise().sum();
  }
  if (fixed_order() && patches_fit(g_, batch_)) {
    if constexpr (std::is_same_v<S, float>) {
      profile::Scope ps(weight.name, "pad");
      const kernels::Patches pp = padded_patches(g_, dy.data(), batch_, pad_, patch_rows_, patch_cols_);
      ps.stop();
      const int o = g_.out_channels;
      {
        profile::Scope s(weight.name, "dW");
        kernels::patches_backward_weight(o, pp, x_.data(), weight.grad.data(), nullptr);
      }
      profile::Scope s(weight.name, "dX");
      if (need_dx) {
        dx_.resize(g_.out_size(), batch_);
        kernels::patches_forward(o, pp, weight.value.data(), nullptr, dx_.data());
      } else {
        dx_.resize(0, 0);
      }
    }
    return dx_;
  }
  {
    profile::Scope s(weight.name, "im2col");
    im2col(g_, dy, cols_);  // reuse the buffer: the forward's cols are not needed any more
  }
  Eigen::Map<const Mat<S>> xm(x_.data(), g_.out_channels, cols_.cols());
  if (fixed_order()) {
    if constexpr (std::is_same_v<S, float>) {
      const int o = g_.out_channels, p = g_.patch_size(), n = int(cols_.cols());
      {
        profile::Scope s(weight.name, "dW");
        kernels::dense_backward_weight(o, p, n, xm.data(), cols_.data(), weight.grad.data(), nullptr);
      }
      profile::Scope s(weight.name, "dX");
      if (need_dx) {
        dx_.resize(g_.out_size(), batch_);
        kernels::dense_forward(o, p, n, weight.value.data(), nullptr, cols_.data(), dx_.data());
      } else {
        dx_.resize(0, 0);
      }
    }
    return dx_;
  }
  {
    profile::Scope s(weight.name, "dW");
    weight.grad.noalias() += xm * cols_.transpose();
  }
  profile::Scope s(weight.name, "dX");
  if (need_dx) {
    dx_.resize(g_.out_size(), batch_);
    Eigen::Map<Mat<S>> dxm(dx_.data(), g_.out_channels, cols_.cols());
    dxm.noalias() = weight.value * cols_;
  } else {
    dx_.resize(0, 0);
  }
  return dx_;
}

template <class S>
bool ConvTranspose2d<S>::fixed_order() const {
  return std::is_same_v<S, float> && kernel_ == DenseKernel::FixedOrder;
}

#define LEARN_INSTANTIATE(S) \
  template void im2col<S>(const ConvGeometry&, const Mat<S>&, Mat<S>&); \
  template void col2im<S>(const ConvGeometry&, const Mat<S>&, int, Mat<S>&); \
  template class Conv2d<S>; \
  template class ConvTranspose2d<S>;

LEARN_INSTANTIATE(float)
LEARN_INSTANTIATE(double)
#undef LEARN_INSTANTIATE

}  // namespace learn
