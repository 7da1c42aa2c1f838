// The fixed-order dense kernels (learn/kernels.h): the AVX2 and the AVX-512
// build give byte-identical outputs and gradients on random shapes (sizes that
// are not multiples of 8 or 16 included), and both are exactly the scalar
// fma chains the header defines. Where the CPU lacks AVX-512 the AVX-512 half
// says so and is skipped; PERNAV_REQUIRE_AVX512=1 makes that a failure.
#include <gtest/gtest.h>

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
  Vec y, dw, db, dx;
};
Outputs run(k::Isa isa, int out, int in, int n, const Vec& w, const Vec& b, const Vec& x, const Vec& dy,
            const Vec& dw0, const Vec& db0) {
  Outputs o;
  o.y.assign(size_t(out) * n, -1.0f);
  k::dense_forward(isa, out, in, n, w.data(), b.data(), x.data(), o.y.data());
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
                          {9, 17, 33},    {12, 257, 95}};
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

  Outputs ref;
  ref_forward(out, in, n, w, b, x, ref.y);
  ref.dw = dw0;
  ref.db = db0;
  ref_backward_weight(out, in, n, dy, x, ref.dw, ref.db);
  ref_backward_input(out, in, n, w, dy, ref.dx);

  const Outputs a2 = run(k::Isa::Avx2, out, in, n, w, b, x, dy, dw0, db0);
  EXPECT_TRUE(same_bytes(a2.y, ref.y)) << "avx2 forward vs the fma chains: " << first_difference(a2.y, ref.y);
  EXPECT_TRUE(same_bytes(a2.dw, ref.dw)) << "avx2 dW vs the fma chains: " << first_difference(a2.dw, ref.dw);
  EXPECT_TRUE(same_bytes(a2.db, ref.db)) << "avx2 db vs the sums: " << first_difference(a2.db, ref.db);
  EXPECT_TRUE(same_bytes(a2.dx, ref.dx)) << "avx2 dX vs the fma chains: " << first_difference(a2.dx, ref.dx);
  if (!with_avx512) return;
  const Outputs a5 = run(k::Isa::Avx512, out, in, n, w, b, x, dy, dw0, db0);
  EXPECT_TRUE(same_bytes(a5.y, a2.y)) << "forward avx512 vs avx2: " << first_difference(a5.y, a2.y);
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
