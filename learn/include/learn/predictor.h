// The LSTM predictor of the paper's Sec. III-B: from the last `history` (5)
// steps of (d_H, delta-alpha_H, action (2), latent (32)) it predicts the next
// latent as a Gaussian (mu, log-variance) and, through a two-layer MLP, the
// next human pose (d_H, delta-alpha_H).
//
// Input layout: one sample per column, history * step_size rows, oldest step
// first; a step is [d_H, delta_alpha_H, a_v, a_omega, l_0 .. l_31].
// Loss: Gaussian negative log-likelihood of the next latent (sum over the
// latent, mean over the batch) + pose_weight * squared pose error (sum over
// the 2 values, mean over the batch).
#pragma once

#include <cstdint>
#include <filesystem>

#include "common/rng.h"
#include "learn/nn.h"

namespace learn {

struct PredictorConfig {
  int latent = 32;
  int history = 5;
  int hidden = 64, layers = 2;
  int pose_hidden = 64;
  double lr = 1e-3;
  double pose_weight = 1.0;
  uint64_t seed = 1;
  int step_size() const { return 4 + latent; }
  int input_size() const { return history * step_size(); }
};

struct PredictorBatch {
  MatF inputs;       // input_size x N
  MatF next_latent;  // latent x N
  MatF next_pose;    // 2 x N
};

struct Prediction {
  MatF latent_mu, latent_logvar;  // latent x N
  MatF pose;                      // 2 x N
};

struct PredictorStats {
  double loss = 0, latent_nll = 0, pose_sse = 0;
};

class Predictor {
 public:
  explicit Predictor(const PredictorConfig& config);
  Predictor(const Predictor&) = delete;  // the optimizer points into the layers
  Predictor& operator=(const Predictor&) = delete;

  PredictorStats train_step(const PredictorBatch& batch);
  PredictorStats evaluate(const PredictorBatch& batch) const;
  Prediction predict(const MatF& inputs) const;

  void save(const std::filesystem::path& path) const;
  void load(const std::filesystem::path& path);
  uint64_t weight_hash();
  uint64_t state_hash();  // weights + Adam
  const PredictorConfig& config() const { return config_; }
  ParamList<float> params();

 private:
  std::vector<MatF> split_steps(const MatF& inputs) const;
  PredictorConfig config_;
  common::Rng init_rng_;
  Lstm<float> lstm_;
  Linear<float> latent_head_;  // 2 * latent: mu then log-variance
  Mlp<float> pose_head_;
  std::vector<Adam<float>> opt_;  // one element
};

}  // namespace learn
