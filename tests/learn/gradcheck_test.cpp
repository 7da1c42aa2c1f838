// Every layer's and loss's backward against central finite differences, in
// double precision. The loss seen by a layer is L = sum(R .* y) with a fixed
// random R, so dL/dy = R.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

#include "learn/nn.h"

namespace {

using learn::Mat;
using MatD = Mat<double>;

MatD random_matrix(int rows, int cols, common::Rng& rng, double scale = 1.0) {
  MatD m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = rng.normal(0.0, scale);
  return m;
}

double dot(const MatD& a, const MatD& b) { return (a.array() * b.array()).sum(); }

// Compares `analytic` with central differences of `loss` w.r.t. every entry
// of `value` (or `max_entries` evenly spaced ones).
void expect_gradient(MatD& value, const MatD& analytic, const std::function<double()>& loss,
                     const std::string& what, int max_entries = 400) {
  ASSERT_EQ(value.rows(), analytic.rows()) << what;
  ASSERT_EQ(value.cols(), analytic.cols()) << what;
  const double h = 1e-5;
  const Eigen::Index n = value.size();
  const Eigen::Index stride = std::max<Eigen::Index>(1, n / max_entries);
  int bad = 0;
  double worst = 0;
  for (Eigen::Index k = 0; k < n; k += stride) {
    const double saved = value.data()[k];
    value.data()[k] = saved + h;
    const double up = loss();
    value.data()[k] = saved - h;
    const double down = loss();
    value.data()[k] = saved;
    const double numeric = (up - down) / (2 * h);
    const double a = analytic.data()[k];
    const double err = std::abs(numeric - a) / (1e-4 + std::abs(numeric) + std::abs(a));
    worst = std::max(worst, err);
    if (err > 1e-5) ++bad;
  }
  EXPECT_EQ(bad, 0) << what << ": worst relative error " << worst;
}

TEST(GradCheck, Linear) {
  common::Rng rng(7, "test.grad.linear");
  learn::Linear<double> layer(5, 4, learn::Init::Xavier, rng, "lin");
  MatD x = random_matrix(5, 3, rng), r = random_matrix(4, 3, rng);
  learn::zero_grad(layer.params());
  layer.forward(x);
  const MatD dx = layer.backward(r);
  auto loss = [&] { return dot(layer.infer(x), r); };
  expect_gradient(layer.weight.value, layer.weight.grad, loss, "linear weight");
  expect_gradient(layer.bias.value, layer.bias.grad, loss, "linear bias");
  expect_gradient(x, dx, loss, "linear input");
}

class ActivationCheck : public ::testing::TestWithParam<learn::Activation> {};

TEST_P(ActivationCheck, MatchesFiniteDifferences) {
  common::Rng rng(7, "test.grad.activation");
  MatD x = random_matrix(6, 4, rng), r = random_matrix(6, 4, rng);
  auto f = [&] {
    MatD y = x;
    learn::activate(GetParam(), y);
    return y;
  };
  const MatD dx = learn::activation_backward(GetParam(), f(), r);
  expect_gradient(x, dx, [&] { return dot(f(), r); }, "activation input");
}

INSTANTIATE_TEST_SUITE_P(All, ActivationCheck,
                         ::testing::Values(learn::Activation::Identity, learn::Activation::Relu,
                                           learn::Activation::Tanh, learn::Activation::Sigmoid));

TEST(GradCheck, MlpWithTanhOutput) {
  common::Rng rng(7, "test.grad.mlp");
  learn::Mlp<double> mlp(6, {8, 7}, 3, learn::Activation::Tanh, rng, "mlp");
  MatD x = random_matrix(6, 5, rng), r = random_matrix(3, 5, rng);
  learn::zero_grad(mlp.params());
  mlp.forward(x);
  const MatD dx = mlp.backward(r);
  auto loss = [&] { return dot(mlp.infer(x), r); };
  for (learn::Param<double>* p : mlp.params()) expect_gradient(p->value, p->grad, loss, p->name);
  expect_gradient(x, dx, loss, "mlp input");
}

TEST(GradCheck, MlpWithLayerNormalizedHiddenLayers) {
  common::Rng rng(7, "test.grad.mlp_norm");
  learn::Mlp<double> mlp(6, {8, 7}, 1, learn::Activation::Identity, rng, "mlp", learn::HiddenNorm::Layer);
  MatD x = random_matrix(6, 5, rng), r = random_matrix(1, 5, rng);
  learn::zero_grad(mlp.params());
  const MatD y = mlp.forward(x);
  EXPECT_LT((y - mlp.infer(x)).cwiseAbs().maxCoeff(), 1e-12);
  const MatD dx = mlp.backward(r);
  auto loss = [&] { return dot(mlp.infer(x), r); };
  for (learn::Param<double>* p : mlp.params()) expect_gradient(p->value, p->grad, loss, p->name);
  expect_gradient(x, dx, loss, "mlp input");
}

TEST(GradCheck, LayerNormMakesTheMlpBlindToTheScaleOfAHiddenLayer) {
  // Scaling the first layer's weights and bias scales its pre-activation,
  // which the normalization divides out: the output must not change.
  common::Rng rng(7, "test.grad.mlp_norm_scale");
  learn::Mlp<double> mlp(6, {8, 7}, 2, learn::Activation::Identity, rng, "mlp", learn::HiddenNorm::Layer);
  const MatD x = random_matrix(6, 4, rng);
  const MatD before = mlp.infer(x);
  for (learn::Param<double>* p : mlp.params())
    if (p->name.rfind("mlp.0.", 0) == 0) p->value *= 3.0;
  EXPECT_LT((mlp.infer(x) - before).cwiseAbs().maxCoeff(), 1e-4);  // eps = 1e-5 in the variance
}

TEST(GradCheck, Im2colAndCol2imAreAdjoint) {
  common::Rng rng(7, "test.grad.im2col");
  learn::ConvGeometry g{3, 7, 9, 2, 3, 2, 1};
  MatD x = random_matrix(g.in_size(), 2, rng), cols;
  learn::im2col(g, x, cols);
  MatD c = random_matrix(int(cols.rows()), int(cols.cols()), rng), back;
  learn::col2im(g, c, 2, back);
  EXPECT_NEAR(dot(cols, c), dot(x, back), 1e-10);
}

TEST(GradCheck, Conv2dStrideAndPadding) {
  common::Rng rng(7, "test.grad.conv");
  for (const learn::ConvGeometry& g : {learn::ConvGeometry{2, 7, 9, 3, 3, 2, 1}, learn::ConvGeometry{3, 6, 5, 2, 4, 2, 1},
                                       learn::ConvGeometry{1, 5, 5, 2, 3, 1, 0}}) {
    learn::Conv2d<double> conv(g, learn::Init::He, rng, "conv");
    MatD x = random_matrix(g.in_size(), 2, rng), r = random_matrix(g.out_size(), 2, rng);
    learn::zero_grad(conv.params());
    conv.forward(x);
    const MatD dx = conv.backward(r);
    auto loss = [&] { return dot(conv.forward(x), r); };
    expect_gradient(conv.weight.value, conv.weight.grad, loss, "conv weight");
    expect_gradient(conv.bias.value, conv.bias.grad, loss, "conv bias");
    expect_gradient(x, dx, loss, "conv input");
  }
}

TEST(GradCheck, ConvTranspose2d) {
  common::Rng rng(7, "test.grad.deconv");
  for (const learn::ConvGeometry& g : {learn::ConvGeometry{2, 7, 9, 3, 3, 2, 1}, learn::ConvGeometry{3, 8, 6, 2, 4, 2, 1}}) {
    learn::ConvTranspose2d<double> deconv(g, learn::Init::He, rng, "deconv");
    MatD x = random_matrix(g.out_size(), 2, rng), r = random_matrix(g.in_size(), 2, rng);
    learn::zero_grad(deconv.params());
    deconv.forward(x);
    const MatD dx = deconv.backward(r);
    auto loss = [&] { return dot(deconv.forward(x), r); };
    expect_gradient(deconv.weight.value, deconv.weight.grad, loss, "deconv weight");
    expect_gradient(deconv.bias.value, deconv.bias.grad, loss, "deconv bias");
    expect_gradient(x, dx, loss, "deconv input");
  }
}

TEST(GradCheck, ConvTransposeIsTheAdjointOfConv) {
  // Without bias, <conv(x), y> == <x, deconv(y)> when both share a weight.
  common::Rng rng(7, "test.grad.adjoint");
  learn::ConvGeometry g{2, 7, 9, 3, 3, 2, 1};
  learn::Conv2d<double> conv(g, learn::Init::He, rng, "conv");
  learn::ConvTranspose2d<double> deconv(g, learn::Init::He, rng, "deconv");
  deconv.weight.value = conv.weight.value;
  conv.bias.value.setZero();
  deconv.bias.value.setZero();
  const MatD x = random_matrix(g.in_size(), 2, rng), y = random_matrix(g.out_size(), 2, rng);
  EXPECT_NEAR(dot(conv.forward(x), y), dot(x, deconv.forward(y)), 1e-10);
}

TEST(GradCheck, LstmTwoLayersThroughTime) {
  common::Rng rng(7, "test.grad.lstm");
  learn::Lstm<double> lstm(4, 5, 2, rng, "lstm");
  const int T = 4, N = 3;
  std::vector<MatD> xs, rs;
  for (int t = 0; t < T; ++t) {
    xs.push_back(random_matrix(4, N, rng));
    rs.push_back(random_matrix(5, N, rng));
  }
  rs[1].resize(0, 0);  // a step without loss (empty = zero gradient)
  learn::zero_grad(lstm.params());
  lstm.forward(xs);
  const std::vector<MatD> dxs = lstm.backward(rs);
  auto loss = [&] {
    const std::vector<MatD> hs = lstm.infer(xs);
    double l = 0;
    for (int t = 0; t < T; ++t)
      if (rs[size_t(t)].size() != 0) l += dot(hs[size_t(t)], rs[size_t(t)]);
    return l;
  };
  for (learn::Param<double>* p : lstm.params()) expect_gradient(p->value, p->grad, loss, p->name);
  for (int t = 0; t < T; ++t) expect_gradient(xs[size_t(t)], dxs[size_t(t)], loss, "lstm input " + std::to_string(t));
  // forward and infer agree
  const std::vector<MatD>& hs = lstm.forward(xs);
  const std::vector<MatD> hi = lstm.infer(xs);
  for (int t = 0; t < T; ++t) EXPECT_EQ(hs[size_t(t)], hi[size_t(t)]);
}

TEST(GradCheck, Losses) {
  common::Rng rng(7, "test.grad.losses");
  MatD p = random_matrix(4, 3, rng), t = random_matrix(4, 3, rng), dp;
  learn::mse_loss<double>(p, t, &dp);
  expect_gradient(p, dp, [&] { return learn::mse_loss<double>(p, t, nullptr); }, "mse");
  learn::sse_loss<double>(p, t, &dp);
  expect_gradient(p, dp, [&] { return learn::sse_loss<double>(p, t, nullptr); }, "sse");
  EXPECT_NEAR(learn::sse_loss<double>(p, t, nullptr), (p - t).squaredNorm() / 3.0, 1e-12);

  MatD mu = random_matrix(5, 3, rng), lv = random_matrix(5, 3, rng, 0.5), dmu, dlv;
  learn::gaussian_kl<double>(mu, lv, &dmu, &dlv);
  auto kl = [&] { return learn::gaussian_kl<double>(mu, lv, nullptr, nullptr); };
  expect_gradient(mu, dmu, kl, "kl mu");
  expect_gradient(lv, dlv, kl, "kl logvar");
  // KL of the prior with itself is zero.
  EXPECT_EQ(learn::gaussian_kl<double>(MatD::Zero(5, 3), MatD::Zero(5, 3), nullptr, nullptr), 0.0);

  MatD target = random_matrix(5, 3, rng);
  learn::gaussian_nll<double>(mu, lv, target, &dmu, &dlv);
  auto nll = [&] { return learn::gaussian_nll<double>(mu, lv, target, nullptr, nullptr); };
  expect_gradient(mu, dmu, nll, "nll mu");
  expect_gradient(lv, dlv, nll, "nll logvar");

  MatD eps = random_matrix(5, 3, rng), r = random_matrix(5, 3, rng);
  learn::reparameterize_backward<double>(lv, eps, r, dmu, dlv);
  auto rep = [&] { return dot(learn::reparameterize<double>(mu, lv, eps), r); };
  expect_gradient(mu, dmu, rep, "reparameterize mu");
  expect_gradient(lv, dlv, rep, "reparameterize logvar");
}

TEST(GradCheck, AdamFirstStepMovesByLearningRate) {
  // With bias correction the first step is lr * sign(g) (up to eps).
  common::Rng rng(7, "test.adam");
  learn::Linear<double> layer(3, 2, learn::Init::Xavier, rng, "lin");
  const MatD before = layer.weight.value;
  layer.weight.grad = random_matrix(2, 3, rng);
  layer.bias.grad.setZero();
  learn::Adam<double>::Options o;
  o.lr = 0.01;
  learn::Adam<double> adam(layer.params(), o);
  adam.step();
  const MatD step = before - layer.weight.value;
  for (Eigen::Index k = 0; k < step.size(); ++k)
    EXPECT_NEAR(step.data()[k], 0.01 * (layer.weight.grad.data()[k] > 0 ? 1 : -1), 1e-8);
  EXPECT_EQ(adam.steps(), 1);
}

TEST(GradCheck, OrthogonalInit) {
  common::Rng rng(7, "test.orth");
  MatD w(6, 6);
  learn::init_orthogonal(w, rng);
  EXPECT_LT((w * w.transpose() - MatD::Identity(6, 6)).norm(), 1e-12);
}

}  // namespace

namespace {
TEST(Determinism, EigenCacheSizesAreFixedByTheFirstLayer) {
  common::Rng rng(1, "test.cache");
  learn::Linear<float> layer(2, 2, learn::Init::Xavier, rng, "lin");
  EXPECT_EQ(Eigen::l1CacheSize(), 32 * 1024);
  EXPECT_EQ(Eigen::l2CacheSize(), 512 * 1024);
  EXPECT_EQ(Eigen::l3CacheSize(), 8 * 1024 * 1024);
}
}  // namespace
