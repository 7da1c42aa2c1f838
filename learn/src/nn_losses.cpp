// Losses and the Gaussian helpers of the VAE and the predictor.
#include "learn/nn.h"

#include <cmath>

#include "nn_internal.h"

namespace learn {

using detail::make_param;
using detail::shape_error;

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

#define LEARN_INSTANTIATE(S) \
  template S mse_loss<S>(const Mat<S>&, const Mat<S>&, Mat<S>*); \
  template S sse_loss<S>(const Mat<S>&, const Mat<S>&, Mat<S>*); \
  template S gaussian_kl<S>(const Mat<S>&, const Mat<S>&, Mat<S>*, Mat<S>*); \
  template S gaussian_nll<S>(const Mat<S>&, const Mat<S>&, const Mat<S>&, Mat<S>*, Mat<S>*); \
  template Mat<S> reparameterize<S>(const Mat<S>&, const Mat<S>&, const Mat<S>&); \
  template Mat<S> normal_matrix<S>(int, int, common::Rng&); \
  template void reparameterize_backward<S>(const Mat<S>&, const Mat<S>&, const Mat<S>&, Mat<S>&, Mat<S>&);

LEARN_INSTANTIATE(float)
LEARN_INSTANTIATE(double)
#undef LEARN_INSTANTIATE

}  // namespace learn
