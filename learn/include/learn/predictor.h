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
  // The latent NLL's gradients grow as 1/sigma^2 while the predictor grows
  // confident; with weight 1 they swamp the pose error in the shared LSTM and
  // the pose is never learnt (tests/learn/predictor_test.cpp). 100 balances them.
  double pose_weight = 100.0;
  // The pose head predicts the change from the last observed pose (a skip
  // connection): the LSTM then only has to model the motion, not reproduce
  // absolute distances through its bounded hidden state. false: the paper's
  // literal head, which predicts the absolute pose.
  bool pose_residual = true;
  // Each step's LSTM input also gets the pose change since the step before
  // (0 for the oldest): a function of the inputs, not new information, but
  // the LSTM otherwise has to resolve centimetre motions on metre-sized
  // distances and learns them slowly. false: the paper's inputs only.
  bool pose_deltas = true;
  uint64_t seed = 1;
  // The LSTM's gate products, the latent head's and the pose MLP's products
  // (learn/nn.h, learn/kernels.h). Not a checkpoint record; FixedOrder
  // changes the bits, and gives the same ones on the AVX2 and AVX-512 paths.
  DenseKernel dense_kernel = DenseKernel::Eigen;
  int step_size() const { return 4 + latent; }
  int input_size() const { return history * step_size(); }
  int lstm_input_size() const { return step_size() + (pose_deltas ? 2 : 0); }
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
  MatF last_pose(const MatF& inputs) const;
  PredictorConfig config_;
  common::Rng init_rng_;
  Lstm<float> lstm_;
  Linear<float> latent_head_;  // 2 * latent: mu then log-variance
  Mlp<float> pose_head_;
  std::vector<Adam<float>> opt_;  // one element
};

}  // namespace learn
