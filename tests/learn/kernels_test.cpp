// The fixed-order dense kernels (learn/kernels.h): the AVX2 and the AVX-512
// build give byte-identical outputs and gradients on random shapes (sizes that
// are not multiples of 8 or 16 included), and both are exactly the scalar
// fma chains the header defines. Where the CPU lacks AVX-512 the AVX-512 half
// says so and is skipped; PERNAV_REQUIRE_AVX512=1 makes that a failure.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "common/hash.h"
#include "common/rng.h"
#include "learn/kernels.h"
#include "learn/nn.h"
#include "learn/predictor.h"
#include "learn/td3.h"
#include "learn/vae.h"

namespace {

namespace k = learn::kernels;
using Vec = std::vector<float>;

bool require_avx512() {
  const char* v = std::getenv("PERNAV_REQUIRE_AVX512");
  return v && std::string(v) == "1";
}

// True when the AVX-512 path can run; otherwise reports why (and fails when
// PERNAV_REQUIRE_AVX512=1).
bool avx512_or_report() {
  if (k::cpu_has_avx512()) return true;
  std::printf("NOTE: this CPU has no AVX-512 (F, VL, BW, DQ): only the AVX2 path is checked%s\n",
              require_avx512() ? "; PERNAV_REQUIRE_AVX512=1: failing" : "");
  if (require_avx512()) ADD_FAILURE() << "PERNAV_REQUIRE_AVX512=1 but this CPU has no AVX-512";
  return false;
}

Vec random_vec(size_t n, common::Rng& rng) {
  Vec v(n);
  for (float& x : v) {
    const double u = rng.uniform();
    x = u < 0.05 ? 0.0f : float(rng.normal(0.0, u < 0.5 ? 1.0 : 1e-3));  // zeros and mixed magnitudes
  }
  return v;
}

// The chains of learn/kernels.h, one scalar std::fma at a time.
void ref_forward(int out, int in, int n, const Vec& w, const Vec& b, const Vec& x, Vec& y) {
  y.assign(size_t(out) * n, 0.0f);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < out; ++i) {
      float acc = b[i];
      for (int kk = 0; kk < in; ++kk) acc = std::fma(w[i + size_t(kk) * out], x[kk + size_t(j) * in], acc);
      y[i + size_t(j) * out] = acc;
    }
}
// y continued: y(i,j) (+) W2(i,0) x2(0,j) (+) ...
void ref_forward_accumulate(int out, int in, int n, const Vec& w, const Vec& x, Vec& y) {
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < out; ++i) {
      float acc = y[i + size_t(j) * out];
      for (int kk = 0; kk < in; ++kk) acc = std::fma(w[i + size_t(kk) * out], x[kk + size_t(j) * in], acc);
      y[i + size_t(j) * out] = acc;
    }
}
void ref_backward_weight(int out, int in, int n, const Vec& dy, const Vec& x, Vec& dw, Vec& db) {
  for (int kk = 0; kk < in; ++kk)
    for (int i = 0; i < out; ++i) {
      float acc = dw[i + size_t(kk) * out];
      for (int j = 0; j < n; ++j) acc = std::fma(dy[i + size_t(j) * out], x[kk + size_t(j) * in], acc);
      dw[i + size_t(kk) * out] = acc;
    }
  for (int i = 0; i < out; ++i) {
    float acc = db[i];
    for (int j = 0; j < n; ++j) acc = acc + dy[i + size_t(j) * out];
    db[i] = acc;
  }
}
void ref_backward_input(int out, int in, int n, const Vec& w, const Vec& dy, Vec& dx) {
  dx.assign(size_t(in) * n, 0.0f);
  for (int j = 0; j < n; ++j)
    for (int kk = 0; kk < in; ++kk) {
      float acc = 0.0f;
      for (int i = 0; i < out; ++i) acc = std::fma(w[i + size_t(kk) * out], dy[i + size_t(j) * out], acc);
      dx[kk + size_t(j) * in] = acc;
    }
}

// Every output of one ISA on one shape.
struct Outputs {
  Vec y, dw, db, dx, ya;  // ya: y continued by dense_forward_accumulate with W2, x2
};
Outputs run(k::Isa isa, int out, int in, int n, const Vec& w, const Vec& b, const Vec& x, const Vec& dy,
            const Vec& dw0, const Vec& db0, int in2, const Vec& w2, const Vec& x2) {
  Outputs o;
  o.y.assign(size_t(out) * n, -1.0f);
  k::dense_forward(isa, out, in, n, w.data(), b.data(), x.data(), o.y.data());
  o.ya = o.y;
  k::dense_forward_accumulate(isa, out, in2, n, w2.data(), x2.data(), o.ya.data());
  o.dw = dw0;
  o.db = db0;
  k::dense_backward_weight(isa, out, in, n, dy.data(), x.data(), o.dw.data(), o.db.data());
  o.dx.assign(size_t(in) * n, -1.0f);
  Vec scratch(size_t(out) * in);
  k::dense_backward_input(isa, out, in, n, w.data(), dy.data(), o.dx.data(), scratch.data());
  return o;
}

bool same_bytes(const Vec& a, const Vec& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

// The first element that differs, for the failure message.
std::string first_difference(const Vec& a, const Vec& b) {
  if (a.size() != b.size()) return "sizes " + std::to_string(a.size()) + " vs " + std::to_string(b.size());
  for (size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i], &b[i], sizeof(float)) != 0) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "element %zu: %.9g vs %.9g", i, double(a[i]), double(b[i]));
      return buf;
    }
  return "none";
}

struct Shape {
  int out, in, n;
};

// Fixed shapes (the TD3 layers, the VAE heads, edges, sizes off every
// multiple of 8 and 16, every path of the kernels) and seeded random ones.
std::vector<Shape> shapes() {
  std::vector<Shape> s = {{256, 37, 128}, {256, 256, 128}, {2, 256, 128}, {1, 256, 128}, {256, 39, 128},
                          {256, 256, 1},  {1, 1, 1},       {7, 5, 3},     {17, 33, 9},   {15, 16, 17},
                          {47, 49, 13},   {48, 48, 8},     {63, 65, 6},   {64, 1536, 32}, {1536, 32, 32},
                          {129, 3, 131},  {33, 257, 1},    {8, 8, 7},
                          // few rows, many columns (the packed-panel path), long reductions
                          {5, 600, 200},  {16, 300, 97},   {3, 2, 1000},  {1, 1000, 300}, {4, 100, 513}, {2, 70, 49}, {3, 9, 200},
                          {9, 17, 33},    {12, 257, 95},
                          // long reductions of the weight gradient, run in blocks of r (several blocks, a partial last one)
                          {300, 40, 700}, {64, 20, 2500}, {17, 9, 8000}, {33, 50, 4100}};
  common::Rng rng(35, "test.kernels.shapes");
  for (int t = 0; t < 40; ++t)
    s.push_back({1 + int(rng.below(300)), 1 + int(rng.below(300)), 1 + int(rng.below(150))});
  return s;
}

void check_shape(const Shape& sh, bool with_avx512, common::Rng& rng) {
  const auto [out, in, n] = sh;
  SCOPED_TRACE("out " + std::to_string(out) + " in " + std::to_string(in) + " n " + std::to_string(n));
  const Vec w = random_vec(size_t(out) * in, rng), b = random_vec(size_t(out), rng);
  const Vec x = random_vec(size_t(in) * n, rng), dy = random_vec(size_t(out) * n, rng);
  const Vec dw0 = random_vec(size_t(out) * in, rng), db0 = random_vec(size_t(out), rng);
  const int in2 = 1 + (in * 7) % 97;  // a second reduction of another length (an LSTM's W_h h after W_x x)
  const Vec w2 = random_vec(size_t(out) * in2, rng), x2 = random_vec(size_t(in2) * n, rng);

  Outputs ref;
  ref_forward(out, in, n, w, b, x, ref.y);
  ref.ya = ref.y;
  ref_forward_accumulate(out, in2, n, w2, x2, ref.ya);
  ref.dw = dw0;
  ref.db = db0;
  ref_backward_weight(out, in, n, dy, x, ref.dw, ref.db);
  ref_backward_input(out, in, n, w, dy, ref.dx);

  const Outputs a2 = run(k::Isa::Avx2, out, in, n, w, b, x, dy, dw0, db0, in2, w2, x2);
  EXPECT_TRUE(same_bytes(a2.y, ref.y)) << "avx2 forward vs the fma chains: " << first_difference(a2.y, ref.y);
  EXPECT_TRUE(same_bytes(a2.ya, ref.ya)) << "avx2 accumulate vs the fma chains: " << first_difference(a2.ya, ref.ya);
  EXPECT_TRUE(same_bytes(a2.dw, ref.dw)) << "avx2 dW vs the fma chains: " << first_difference(a2.dw, ref.dw);
  EXPECT_TRUE(same_bytes(a2.db, ref.db)) << "avx2 db vs the sums: " << first_difference(a2.db, ref.db);
  EXPECT_TRUE(same_bytes(a2.dx, ref.dx)) << "avx2 dX vs the fma chains: " << first_difference(a2.dx, ref.dx);
  if (!with_avx512) return;
  const Outputs a5 = run(k::Isa::Avx512, out, in, n, w, b, x, dy, dw0, db0, in2, w2, x2);
  EXPECT_TRUE(same_bytes(a5.y, a2.y)) << "forward avx512 vs avx2: " << first_difference(a5.y, a2.y);
  EXPECT_TRUE(same_bytes(a5.ya, a2.ya)) << "accumulate avx512 vs avx2: " << first_difference(a5.ya, a2.ya);
  EXPECT_TRUE(same_bytes(a5.dw, a2.dw)) << "dW avx512 vs avx2: " << first_difference(a5.dw, a2.dw);
  EXPECT_TRUE(same_bytes(a5.db, a2.db)) << "db avx512 vs avx2: " << first_difference(a5.db, a2.db);
  EXPECT_TRUE(same_bytes(a5.dx, a2.dx)) << "dX avx512 vs avx2: " << first_difference(a5.dx, a2.dx);
}

TEST(FixedOrderKernels, SameBitsOnBothIsasAndAsTheFmaChains) {
  const bool with_avx512 = avx512_or_report();
  std::printf("checking avx2%s against the scalar fma chains\n", with_avx512 ? " and avx512" : "");
  common::Rng rng(35, "test.kernels.values");
  for (const Shape& s : shapes()) check_shape(s, with_avx512, rng);
}

// The products are close to Eigen's (not equal: another order), so the
// layout and the chains' meaning are right.
TEST(FixedOrderKernels, CloseToEigen) {
  common::Rng rng(35, "test.kernels.eigen");
  const int out = 45, in = 70, n = 19;
  learn::MatF w = learn::MatF::Random(out, in), x = learn::MatF::Random(in, n), dy = learn::MatF::Random(out, n);
  const learn::MatF b = learn::MatF::Random(out, 1);
  learn::MatF y(out, n), dw = learn::MatF::Zero(out, in), db = learn::MatF::Zero(out, 1), dx(in, n);
  Vec scratch(size_t(out) * in);
  for (k::Isa isa : {k::Isa::Avx2, k::Isa::Avx512}) {
    if (isa == k::Isa::Avx512 && !k::cpu_has_avx512()) continue;
    dw.setZero();
    db.setZero();
    k::dense_forward(isa, out, in, n, w.data(), b.data(), x.data(), y.data());
    k::dense_backward_weight(isa, out, in, n, dy.data(), x.data(), dw.data(), db.data());
    k::dense_backward_input(isa, out, in, n, w.data(), dy.data(), dx.data(), scratch.data());
    learn::MatF ey = w * x;
    ey.colwise() += b.col(0);
    EXPECT_LT((y - ey).cwiseAbs().maxCoeff(), 1e-4f);
    EXPECT_LT((dw - dy * x.transpose()).cwiseAbs().maxCoeff(), 1e-4f);
    EXPECT_LT((db - dy.rowwise().sum()).cwiseAbs().maxCoeff(), 1e-4f);
    EXPECT_LT((dx - w.transpose() * dy).cwiseAbs().maxCoeff(), 1e-4f);
  }
}

// One column alone gives the bits it gives inside a batch (a property of the
// fixed order that Eigen's GEMM does not have).
TEST(FixedOrderKernels, OneColumnAsInABatch) {
  common::Rng rng(35, "test.kernels.column");
  const int out = 256, in = 37, n = 11;
  const Vec w = random_vec(size_t(out) * in, rng), b = random_vec(size_t(out), rng), x = random_vec(size_t(in) * n, rng);
  for (k::Isa isa : {k::Isa::Avx2, k::Isa::Avx512}) {
    if (isa == k::Isa::Avx512 && !k::cpu_has_avx512()) continue;
    Vec y(size_t(out) * n), y1(out);
    k::dense_forward(isa, out, in, n, w.data(), b.data(), x.data(), y.data());
    for (int j = 0; j < n; ++j) {
      k::dense_forward(isa, out, in, 1, w.data(), b.data(), x.data() + size_t(j) * in, y1.data());
      EXPECT_EQ(std::memcmp(y1.data(), y.data() + size_t(j) * out, sizeof(float) * out), 0) << "column " << j;
    }
  }
}

// A whole TD3+BC agent on the fixed-order kernels: the same state after 20
// updates on either path.
uint64_t td3_state_hash(k::Isa isa) {
  k::set_active_isa(isa);
  learn::Td3Config c;
  c.state_dim = 37;
  c.seed = 35;
  c.dense_kernel = learn::DenseKernel::FixedOrder;
  learn::Td3Agent agent(c);
  common::Rng rng(35, "test.kernels.td3");
  for (int t = 0; t < 300; ++t) {
    std::vector<float> s(37), s2(37);
    for (float& v : s) v = float(rng.uniform(-1, 1));
    for (float& v : s2) v = float(rng.uniform(-1, 1));
    const std::vector<float> a = agent.random_action(rng);
    agent.add_experience({s, a, float(rng.normal()), s2, rng.bernoulli(0.1)});
    if (t < 100) agent.add_demonstration({s, a, 1.0f, s2, false});
  }
  for (int t = 0; t < 20; ++t) agent.update();
  std::vector<float> probe(37, 0.25f);
  const std::vector<float> act = agent.act(probe);
  return common::xxh64(act.data(), act.size() * sizeof(float), agent.state_hash());
}

TEST(FixedOrderKernels, Td3AgentSameStateOnBothIsas) {
  const k::Isa before = k::active_isa();
  const uint64_t h2 = td3_state_hash(k::Isa::Avx2);
  if (avx512_or_report()) {
    EXPECT_EQ(td3_state_hash(k::Isa::Avx512), h2);
  }
  k::set_active_isa(before);
}

// Conv2d and ConvTranspose2d on the fixed-order kernels compute what they
// compute on Eigen (to rounding): the products are wired the right way round.
TEST(FixedOrderKernels, ConvolutionsCloseToEigen) {
  learn::ConvGeometry g;
  g.in_channels = 3, g.in_height = 11, g.in_width = 13, g.out_channels = 10, g.kernel = 3, g.stride = 2, g.padding = 1;
  common::Rng data(35, "test.kernels.conv");
  learn::MatF x(g.in_size(), 5), dy(g.out_size(), 5), dyt(g.in_size(), 5);
  for (learn::MatF* m : {&x, &dy, &dyt})
    for (Eigen::Index i = 0; i < m->size(); ++i) m->data()[i] = float(data.normal());
  auto diff = [](const learn::MatF& a, const learn::MatF& b) { return (a - b).cwiseAbs().maxCoeff(); };
  for (k::Isa isa : {k::Isa::Avx2, k::Isa::Avx512}) {
    if (isa == k::Isa::Avx512 && !k::cpu_has_avx512()) continue;
    k::set_active_isa(isa);
    common::Rng r1(1, "c"), r2(1, "c");
    learn::Conv2d<float> ce(g, learn::Init::He, r1, "c"), cf(g, learn::Init::He, r2, "c", learn::DenseKernel::FixedOrder);
    ce.bias.value.setConstant(0.3f), cf.bias.value.setConstant(0.3f);
    EXPECT_LT(diff(ce.forward(x), cf.forward(x)), 1e-4f);
    EXPECT_LT(diff(ce.backward(dy), cf.backward(dy)), 1e-4f);
    EXPECT_LT(diff(ce.weight.grad, cf.weight.grad), 1e-3f);
    EXPECT_LT(diff(ce.bias.grad, cf.bias.grad), 1e-3f);
    common::Rng r3(1, "t"), r4(1, "t");
    learn::ConvTranspose2d<float> te(g, learn::Init::He, r3, "t"),
        tf(g, learn::Init::He, r4, "t", learn::DenseKernel::FixedOrder);
    te.bias.value.setConstant(-0.2f), tf.bias.value.setConstant(-0.2f);
    EXPECT_LT(diff(te.forward(dy), tf.forward(dy)), 1e-4f);
    EXPECT_LT(diff(te.backward(dyt), tf.backward(dyt)), 1e-4f);
    EXPECT_LT(diff(te.weight.grad, tf.weight.grad), 1e-3f);
    EXPECT_LT(diff(te.bias.grad, tf.bias.grad), 1e-3f);
  }
  k::set_active_isa(k::default_isa());
}

// The VAE on the fixed-order kernels (its convolutions, transposed
// convolutions and linear layers): the same state after two steps on either path.
uint64_t vae_state_hash(k::Isa isa) {
  k::set_active_isa(isa);
  learn::VaeConfig c;
  c.width = 40;  // a small frame: the layers' geometries all still differ from multiples of 8 and 16
  c.height = 24;
  c.channels = {5, 8, 12, 16, 9, 20};
  c.dense_kernel = learn::DenseKernel::FixedOrder;
  learn::BetaVae vae(c);
  common::Rng rng(35, "test.kernels.vae");
  learn::MatF clean(vae.frame_size(), 7);
  for (Eigen::Index i = 0; i < clean.size(); ++i) clean.data()[i] = float(rng.uniform());
  const learn::MatF noisy = learn::add_dropout(clean, 0.05, rng);
  vae.train_step(noisy, clean);
  vae.train_step(noisy, clean);
  const learn::MatF mu = vae.encode(clean);
  return common::xxh64(mu.data(), sizeof(float) * size_t(mu.size()), vae.state_hash());
}

TEST(FixedOrderKernels, VaeSameStateOnBothIsas) {
  const k::Isa before = k::active_isa();
  const uint64_t h2 = vae_state_hash(k::Isa::Avx2);
  if (avx512_or_report()) {
    EXPECT_EQ(vae_state_hash(k::Isa::Avx512), h2);
  }
  k::set_active_isa(before);
}

// ------------------------------------------------------------ patches
// A convolution's patches read in place (kernels::Patches) against the same
// products on the explicit im2col matrix computed by the scalar chains: the
// test builds its own zero-padded image and offsets (with a margin of its own
// choosing, so the kernels may not rely on the layer's padding layout).
struct ConvCase {
  int c, h, w, k, s, p, out, batch;
};

std::vector<ConvCase> conv_cases() {
  // The VAE's first two geometries with batches whose weight gradients run in blocks of positions.
  std::vector<ConvCase> v = {{1, 80, 128, 4, 2, 1, 16, 5}, {16, 40, 64, 3, 2, 1, 32, 7}, {3, 11, 13, 3, 2, 1, 10, 3},
                             {5, 7, 9, 3, 1, 1, 3, 2},     {2, 5, 5, 5, 1, 2, 1, 1},     {17, 6, 4, 2, 2, 0, 33, 2},
                             {1, 3, 3, 3, 1, 0, 4, 1},     {9, 9, 10, 3, 3, 1, 47, 3}};
  common::Rng rng(35, "test.kernels.conv_cases");
  for (int t = 0; t < 25; ++t) {
    ConvCase c{1 + int(rng.below(20)), 0, 0, 1 + int(rng.below(4)), 1 + int(rng.below(3)), int(rng.below(2)),
               1 + int(rng.below(70)), 1 + int(rng.below(3))};
    c.h = c.k + int(rng.below(14));
    c.w = c.k + int(rng.below(14));
    v.push_back(c);
  }
  return v;
}

void check_patches(const ConvCase& cc, bool with_avx512, common::Rng& rng) {
  SCOPED_TRACE("c " + std::to_string(cc.c) + " " + std::to_string(cc.h) + "x" + std::to_string(cc.w) + " k" +
               std::to_string(cc.k) + " s" + std::to_string(cc.s) + " p" + std::to_string(cc.p) + " out " +
               std::to_string(cc.out) + " batch " + std::to_string(cc.batch));
  learn::ConvGeometry g;
  g.in_channels = cc.c, g.in_height = cc.h, g.in_width = cc.w, g.out_channels = cc.out;
  g.kernel = cc.k, g.stride = cc.s, g.padding = cc.p;
  const int oh = g.out_height(), ow = g.out_width(), patch = g.patch_size(), n = oh * ow * cc.batch;
  learn::MatF x(g.in_size(), cc.batch);
  const Vec xv = random_vec(size_t(x.size()), rng);
  std::memcpy(x.data(), xv.data(), sizeof(float) * xv.size());
  learn::MatF cols;
  learn::im2col(g, x, cols);
  const Vec colv(cols.data(), cols.data() + cols.size());
  // The padded image: a margin of 3 on every side beyond the padding, image at (p+3, p+3).
  const int m = 3, hp = cc.h + 2 * (cc.p + m) + cc.k, wp = cc.w + 2 * (cc.p + m) + cc.k;
  const long plane = long(hp) * wp * cc.c;
  Vec pad(size_t(plane) * cc.batch, 0.0f);
  for (int b = 0; b < cc.batch; ++b)
    for (int y = 0; y < cc.h; ++y)
      for (int xx = 0; xx < cc.w; ++xx)
        for (int ch = 0; ch < cc.c; ++ch)
          pad[size_t(b * plane + ((y + cc.p + m) * long(wp) + xx + cc.p + m) * cc.c + ch)] =
              xv[size_t(b) * g.in_size() + size_t((y * cc.w + xx) * cc.c + ch)];
  std::vector<int> rows(static_cast<size_t>(patch)), colo(static_cast<size_t>(n));
  for (int ky = 0; ky < cc.k; ++ky)
    for (int kx = 0; kx < cc.k; ++kx)
      for (int ch = 0; ch < cc.c; ++ch) rows[size_t((ky * cc.k + kx) * cc.c + ch)] = (ky * wp + kx) * cc.c + ch;
  for (int b = 0; b < cc.batch; ++b)
    for (int oy = 0; oy < oh; ++oy)
      for (int ox = 0; ox < ow; ++ox)
        colo[size_t((b * oh + oy) * ow + ox)] = int(b * plane + ((oy * cc.s + m) * long(wp) + ox * cc.s + m) * cc.c);
  k::Patches pp;
  pp.image = pad.data(), pp.rows = patch, pp.cols = n, pp.row_offset = rows.data(), pp.col_offset = colo.data();

  const Vec w = random_vec(size_t(cc.out) * patch, rng), b = random_vec(size_t(cc.out), rng);
  const Vec dy = random_vec(size_t(cc.out) * n, rng), dw0 = random_vec(size_t(cc.out) * patch, rng);
  const Vec db0 = random_vec(size_t(cc.out), rng);
  Vec ref_y, ref_dw = dw0, ref_db = db0;
  ref_forward(cc.out, patch, n, w, b, colv, ref_y);
  ref_backward_weight(cc.out, patch, n, dy, colv, ref_dw, ref_db);
  Vec ref_y0;  // no bias: the chains start from 0
  ref_forward(cc.out, patch, n, w, Vec(size_t(cc.out), 0.0f), colv, ref_y0);
  for (k::Isa isa : {k::Isa::Avx2, k::Isa::Avx512}) {
    if (isa == k::Isa::Avx512 && !with_avx512) continue;
    SCOPED_TRACE(k::isa_name(isa));
    Vec y(size_t(cc.out) * n, -1.0f), y0(size_t(cc.out) * n, -1.0f), dw = dw0, db = db0;
    k::patches_forward(isa, cc.out, pp, w.data(), b.data(), y.data());
    k::patches_forward(isa, cc.out, pp, w.data(), nullptr, y0.data());
    k::patches_backward_weight(isa, cc.out, pp, dy.data(), dw.data(), db.data());
    EXPECT_TRUE(same_bytes(y, ref_y)) << "patches forward vs the fma chains on im2col: " << first_difference(y, ref_y);
    EXPECT_TRUE(same_bytes(y0, ref_y0)) << "patches forward, no bias: " << first_difference(y0, ref_y0);
    EXPECT_TRUE(same_bytes(dw, ref_dw)) << "patches dW vs the fma chains on im2col: " << first_difference(dw, ref_dw);
    EXPECT_TRUE(same_bytes(db, ref_db)) << "patches db vs the sums: " << first_difference(db, ref_db);
  }
}

TEST(FixedOrderKernels, PatchesAreTheChainsOnIm2col) {
  const bool with_avx512 = avx512_or_report();
  common::Rng rng(35, "test.kernels.patches");
  for (const ConvCase& c : conv_cases()) check_patches(c, with_avx512, rng);
}

// The layers on the in-place patches give the bits they give through an
// im2col matrix (learn::set_fixed_order_im2col), on either ISA: outputs,
// input gradients, weight and bias gradients.
TEST(FixedOrderKernels, ConvolutionLayersPatchesAsIm2col) {
  const bool with_avx512 = avx512_or_report();
  common::Rng data(35, "test.kernels.conv_layers");
  auto bytes = [](const learn::MatF& m) { return Vec(m.data(), m.data() + m.size()); };
  for (const ConvCase& cc : conv_cases()) {
    learn::ConvGeometry g;
    g.in_channels = cc.c, g.in_height = cc.h, g.in_width = cc.w, g.out_channels = cc.out;
    g.kernel = cc.k, g.stride = cc.s, g.padding = cc.p;
    SCOPED_TRACE("case c " + std::to_string(cc.c) + " out " + std::to_string(cc.out) + " k" + std::to_string(cc.k) +
                 " s" + std::to_string(cc.s));
    learn::MatF x(g.in_size(), cc.batch), dy(g.out_size(), cc.batch);
    for (learn::MatF* mm : {&x, &dy})
      for (Eigen::Index i = 0; i < mm->size(); ++i) mm->data()[i] = float(data.normal());
    std::vector<std::vector<Vec>> results;  // per (isa, im2col): conv y, dx, dW, db; transposed y, dx, dW, db
    for (k::Isa isa : {k::Isa::Avx2, k::Isa::Avx512}) {
      if (isa == k::Isa::Avx512 && !with_avx512) continue;
      k::set_active_isa(isa);
      for (bool im2col : {true, false}) {
        learn::set_fixed_order_im2col(im2col);
        common::Rng r1(1, "c"), r2(1, "t");
        learn::Conv2d<float> conv(g, learn::Init::He, r1, "c", learn::DenseKernel::FixedOrder);
        learn::ConvTranspose2d<float> tconv(g, learn::Init::He, r2, "t", learn::DenseKernel::FixedOrder);
        conv.bias.value.setConstant(0.3f), tconv.bias.value.setConstant(-0.2f);
        std::vector<Vec> r;
        r.push_back(bytes(conv.forward(x)));
        r.push_back(bytes(conv.backward(dy)));
        r.push_back(bytes(conv.weight.grad)), r.push_back(bytes(conv.bias.grad));
        r.push_back(bytes(tconv.forward(dy)));
        r.push_back(bytes(tconv.backward(x)));
        r.push_back(bytes(tconv.weight.grad)), r.push_back(bytes(tconv.bias.grad));
        results.push_back(r);
      }
    }
    learn::set_fixed_order_im2col(false);
    for (size_t v = 1; v < results.size(); ++v)
      for (size_t q = 0; q < results[0].size(); ++q)
        EXPECT_TRUE(same_bytes(results[v][q], results[0][q]))
            << "variant " << v << " (isa, im2col), quantity " << q << ": " << first_difference(results[v][q], results[0][q]);
  }
  k::set_active_isa(k::default_isa());
}

// The VAE's whole step through the in-place patches gives today's bits (the
// im2col path's) on either ISA.
TEST(FixedOrderKernels, VaePatchesAsIm2col) {
  const k::Isa before = k::active_isa();
  learn::set_fixed_order_im2col(true);
  const uint64_t via_im2col = vae_state_hash(k::Isa::Avx2);
  learn::set_fixed_order_im2col(false);
  EXPECT_EQ(vae_state_hash(k::Isa::Avx2), via_im2col);
  if (avx512_or_report()) {
    EXPECT_EQ(vae_state_hash(k::Isa::Avx512), via_im2col);
  }
  k::set_active_isa(before);
}

// ------------------------------------------------------------ LSTM
// The LSTM on the fixed-order gate products: outputs, input gradients and
// every parameter gradient byte-identical between the ISAs, close to Eigen's.
struct LstmResult {
  std::vector<Vec> outs;
};

LstmResult run_lstm(k::Isa isa, learn::DenseKernel kernel, int input, int hidden, int layers, int steps, int n) {
  k::set_active_isa(isa);
  common::Rng init(35, "test.kernels.lstm.init"), data(35, "test.kernels.lstm.data");
  learn::Lstm<float> lstm(input, hidden, layers, init, "lstm", kernel);
  std::vector<learn::MatF> xs(static_cast<size_t>(steps)), dhs(static_cast<size_t>(steps));
  for (int t = 0; t < steps; ++t) {
    xs[size_t(t)].resize(input, n);
    for (Eigen::Index i = 0; i < xs[size_t(t)].size(); ++i) xs[size_t(t)].data()[i] = float(data.normal());
    if (t % 2 == 1 || t == steps - 1) {  // some steps without a gradient from above (empty: zero)
      dhs[size_t(t)].resize(hidden, n);
      for (Eigen::Index i = 0; i < dhs[size_t(t)].size(); ++i) dhs[size_t(t)].data()[i] = float(data.normal());
    }
  }
  LstmResult r;
  for (const learn::MatF& h : lstm.forward(xs)) r.outs.emplace_back(h.data(), h.data() + h.size());
  for (const learn::MatF& dx : lstm.backward(dhs, true)) r.outs.emplace_back(dx.data(), dx.data() + dx.size());
  for (const learn::Param<float>* p : lstm.params())
    r.outs.emplace_back(p->grad.data(), p->grad.data() + p->grad.size());
  for (const learn::MatF& h : lstm.infer(xs)) r.outs.emplace_back(h.data(), h.data() + h.size());
  return r;
}

TEST(FixedOrderKernels, LstmSameBitsOnBothIsasAndCloseToEigen) {
  const bool with_avx512 = avx512_or_report();
  const k::Isa before = k::active_isa();
  struct Case {
    int input, hidden, layers, steps, n;
  };
  for (const Case& c : {Case{38, 64, 2, 5, 64}, Case{7, 5, 1, 3, 3}, Case{19, 13, 3, 4, 17}, Case{1, 1, 1, 1, 1},
                        Case{40, 33, 2, 6, 1}}) {
    SCOPED_TRACE("input " + std::to_string(c.input) + " hidden " + std::to_string(c.hidden) + " layers " +
                 std::to_string(c.layers) + " steps " + std::to_string(c.steps) + " n " + std::to_string(c.n));
    const LstmResult a2 = run_lstm(k::Isa::Avx2, learn::DenseKernel::FixedOrder, c.input, c.hidden, c.layers, c.steps, c.n);
    const LstmResult e = run_lstm(k::Isa::Avx2, learn::DenseKernel::Eigen, c.input, c.hidden, c.layers, c.steps, c.n);
    ASSERT_EQ(a2.outs.size(), e.outs.size());
    for (size_t q = 0; q < e.outs.size(); ++q) {
      ASSERT_EQ(a2.outs[q].size(), e.outs[q].size());
      float worst = 0, scale = 1;
      for (size_t i = 0; i < e.outs[q].size(); ++i) {
        worst = std::max(worst, std::fabs(a2.outs[q][i] - e.outs[q][i]));
        scale = std::max(scale, std::fabs(e.outs[q][i]));
      }
      EXPECT_LT(worst, 1e-4f * scale) << "quantity " << q << " vs Eigen";
    }
    if (!with_avx512) continue;
    const LstmResult a5 = run_lstm(k::Isa::Avx512, learn::DenseKernel::FixedOrder, c.input, c.hidden, c.layers, c.steps, c.n);
    for (size_t q = 0; q < a2.outs.size(); ++q)
      EXPECT_TRUE(same_bytes(a5.outs[q], a2.outs[q])) << "quantity " << q << " avx512 vs avx2: "
                                                      << first_difference(a5.outs[q], a2.outs[q]);
  }
  k::set_active_isa(before);
}

// The predictor on the fixed-order kernels (its LSTM, latent head and pose
// MLP): the same state after a few steps on either ISA.
uint64_t predictor_state_hash(k::Isa isa) {
  k::set_active_isa(isa);
  learn::PredictorConfig c;
  c.hidden = 21;  // off every multiple of 8 and 16
  c.pose_hidden = 13;
  c.latent = 7;
  c.dense_kernel = learn::DenseKernel::FixedOrder;
  learn::Predictor p(c);
  common::Rng rng(35, "test.kernels.predictor");
  learn::PredictorBatch b;
  const int n = 19;
  b.inputs.resize(c.input_size(), n), b.next_latent.resize(c.latent, n), b.next_pose.resize(2, n);
  for (learn::MatF* m : {&b.inputs, &b.next_latent, &b.next_pose})
    for (Eigen::Index i = 0; i < m->size(); ++i) m->data()[i] = float(rng.normal());
  for (int t = 0; t < 3; ++t) p.train_step(b);
  const learn::Prediction pr = p.predict(b.inputs);
  return common::xxh64(pr.pose.data(), sizeof(float) * size_t(pr.pose.size()), p.state_hash());
}

TEST(FixedOrderKernels, PredictorSameStateOnBothIsas) {
  const k::Isa before = k::active_isa();
  const uint64_t h2 = predictor_state_hash(k::Isa::Avx2);
  if (avx512_or_report()) {
    EXPECT_EQ(predictor_state_hash(k::Isa::Avx512), h2);
  }
  k::set_active_isa(before);
}

TEST(FixedOrderKernels, IsaFromTheEnvironment) {
  const char* old = std::getenv("PERNAV_ISA");
  const std::string saved = old ? old : "";
  setenv("PERNAV_ISA", "avx2", 1);
  EXPECT_EQ(k::default_isa(), k::Isa::Avx2);
  unsetenv("PERNAV_ISA");
  EXPECT_EQ(k::default_isa(), k::cpu_has_avx512() ? k::Isa::Avx512 : k::Isa::Avx2);
  setenv("PERNAV_ISA", "sse2", 1);
  EXPECT_THROW(k::default_isa(), std::runtime_error);
  setenv("PERNAV_ISA", "avx512", 1);
  if (k::cpu_has_avx512()) {
    EXPECT_EQ(k::default_isa(), k::Isa::Avx512);
  } else {
    EXPECT_THROW(k::default_isa(), std::runtime_error);
  }
  if (old)
    setenv("PERNAV_ISA", saved.c_str(), 1);
  else
    unsetenv("PERNAV_ISA");
  std::printf("this process runs %s (PERNAV_ISA=%s)\n", k::isa_name(k::active_isa()), old ? saved.c_str() : "");
}

}  // namespace
