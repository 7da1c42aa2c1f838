// Issue 14's latent probe: does the VAE latent that the controllers see hold
// the distance to the nearest obstacle ahead? Encodes every frame of sim
// datasets, then fits ridge regressions (closed form) from the latent, and
// for reference from an 8 x 5 average-pooled frame, to the nearest depth in
// the two horizon rows (floor and ceiling are beyond range there, so only
// walls, furniture and the human are hit), over the centre third of the
// columns and over all of them, and how many frames see something close
// (the data controller's coverage of near-obstacle states). Fits on even episodes, reports R^2 and RMSE
// on odd ones. Also prints the latent's per-dimension spread, which the
// policy's input sees unnormalized.
//   latent_probe VAE_ARTIFACT_DIR DATASET.bin [DATASET.bin...]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "dataset.h"
#include "learn/vae.h"
#include "nav.h"

namespace {

constexpr float kRange_m = 6.0f;

struct Probe {
  Eigen::MatrixXd x_fit, x_test;
  std::vector<double> y_fit, y_test;
};

void report(const char* name, const Eigen::MatrixXd& xf, const Eigen::VectorXd& yf, const Eigen::MatrixXd& xt,
            const Eigen::VectorXd& yt) {
  const auto with_bias = [](const Eigen::MatrixXd& x) {
    Eigen::MatrixXd b(x.rows(), x.cols() + 1);
    b << x, Eigen::VectorXd::Ones(x.rows());
    return b;
  };
  const Eigen::MatrixXd a = with_bias(xf), t = with_bias(xt);
  const Eigen::MatrixXd gram = a.transpose() * a + 1e-3 * double(a.rows()) * Eigen::MatrixXd::Identity(a.cols(), a.cols());
  const Eigen::VectorXd w = gram.ldlt().solve(a.transpose() * yf);
  const Eigen::VectorXd pred = t * w;
  const double sse = (pred - yt).squaredNorm();
  const double sst = (yt.array() - yt.mean()).square().sum();
  std::printf("  %-34s R^2 %.3f  RMSE %.3f m  (target std %.3f m)\n", name, 1.0 - sse / sst,
              std::sqrt(sse / double(yt.size())), std::sqrt(sst / double(yt.size())));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: latent_probe VAE_ARTIFACT_DIR DATASET.bin [DATASET.bin...]\n");
    return 2;
  }
  auto vae = runner::load_vae(argv[1]);
  const int latent = vae->config().latent;
  std::vector<std::vector<double>> z_rows, pool_rows;
  std::vector<double> ahead, nearest;
  std::vector<bool> fit;
  for (int f = 2; f < argc; ++f) {
    const runner::Dataset data = runner::read_dataset(argv[f]);
    const int w = int(data.width), h = int(data.height);
    for (const runner::DatasetFrame& frame : data.frames) {
      const std::vector<float> depth = runner::mm_to_depth(frame.depth_mm);
      learn::MatF x(vae->frame_size(), 1);
      learn::depth_input(vae->config(), depth, std::span<float>(x.data(), size_t(x.size())));
      const learn::MatF z = vae->encode(x);
      z_rows.emplace_back(z.data(), z.data() + z.size());
      std::vector<double> pool(40, 0.0);
      for (int r = 0; r < h; ++r)
        for (int c = 0; c < w; ++c) pool[size_t((r * 5 / h) * 8 + c * 8 / w)] += x(r * w + c, 0) / (w * h / 40.0);
      pool_rows.push_back(pool);
      double a = kRange_m, n = kRange_m;
      for (int r = h / 2 - 1; r <= h / 2; ++r)
        for (int c = 0; c < w; ++c) {
          const double d = std::isfinite(depth[size_t(r * w + c)]) ? std::min<double>(depth[size_t(r * w + c)], kRange_m) : kRange_m;
          n = std::min(n, d);
          if (c >= w / 3 && c < 2 * w / 3) a = std::min(a, d);
        }
      ahead.push_back(a);
      nearest.push_back(n);
      fit.push_back(frame.episode % 2 == 0);
    }
  }
  const auto split = [&](const std::vector<std::vector<double>>& rows, const std::vector<double>& y, bool want,
                         Eigen::MatrixXd& x, Eigen::VectorXd& t) {
    const long n = long(std::count(fit.begin(), fit.end(), want));
    x.resize(n, long(rows[0].size()));
    t.resize(n);
    long k = 0;
    for (size_t i = 0; i < rows.size(); ++i) {
      if (fit[i] != want) continue;
      for (size_t j = 0; j < rows[i].size(); ++j) x(k, long(j)) = rows[i][j];
      t(k++) = y[i];
    }
  };
  std::printf("%zu frames (%ld fit, %ld test), latent %d\n", z_rows.size(), long(std::count(fit.begin(), fit.end(), true)),
              long(std::count(fit.begin(), fit.end(), false)), latent);
  // Dataset coverage: how often the recorded frames see something close.
  for (double limit : {0.5, 1.0, 2.0}) {
    const auto close = std::count_if(nearest.begin(), nearest.end(), [&](double d) { return d < limit; });
    std::printf("frames with the nearest hit in the horizon rows under %.1f m: %.1f %%\n", limit,
                100.0 * double(close) / double(nearest.size()));
  }
  for (const auto& [target, y] : {std::pair{"nearest ahead (centre third)", &ahead}, std::pair{"nearest (all columns)", &nearest}}) {
    std::printf("%s:\n", target);
    Eigen::MatrixXd xf, xt;
    Eigen::VectorXd yf, yt;
    split(z_rows, *y, true, xf, yf);
    split(z_rows, *y, false, xt, yt);
    report("linear from the latent (32)", xf, yf, xt, yt);
    Eigen::MatrixXd qf(xf.rows(), xf.cols() * 2), qt(xt.rows(), xt.cols() * 2);
    qf << xf, xf.array().square().matrix();
    qt << xt, xt.array().square().matrix();
    report("linear from latent and latent^2", qf, yf, qt, yt);
    split(pool_rows, *y, true, xf, yf);
    split(pool_rows, *y, false, xt, yt);
    report("linear from the 8x5 pooled frame", xf, yf, xt, yt);
  }
  Eigen::MatrixXd z(long(z_rows.size()), latent);
  for (size_t i = 0; i < z_rows.size(); ++i)
    for (int j = 0; j < latent; ++j) z(long(i), j) = z_rows[i][size_t(j)];
  const Eigen::RowVectorXd mean = z.colwise().mean();
  const Eigen::RowVectorXd sd = ((z.rowwise() - mean).array().square().colwise().mean()).sqrt();
  std::printf("latent mean per dimension: min %.3f max %.3f; std: min %.4f median %.4f max %.3f; dims with std < 0.05: %ld\n",
              mean.minCoeff(), mean.maxCoeff(), sd.minCoeff(),
              [&] { std::vector<double> v(sd.data(), sd.data() + sd.size()); std::sort(v.begin(), v.end()); return v[v.size() / 2]; }(),
              sd.maxCoeff(), long((sd.array() < 0.05).count()));
  return 0;
}
