// The beta-VAE of the paper's Sec. III-B: six ReLU conv layers down to a
// 32-dimensional latent, beta = 3, trained on frames with dropout noise
// against the clean frame, so it learns to filter the noise.
//
// Frames: one per column, height*width values in row-major pixel order
// (index y*width + x, y = 0 the top row), each pixel's depth as the config's
// depth input gives it (depth_input below): in [0, 1], 0 near, 1 at range_m.
// Encoder (defaults, 128 x 80): conv k4 s2 -> 40x64, then k3 s2 -> 20x32,
// k3 s2 -> 10x16, k3 s2 -> 5x8, k3 s1 -> 5x8, k3 s2 -> 3x4 (ReLU after each),
// a linear head to (mu, logvar). Decoder: linear to 3x4 x channels[5], then
// the transposed convolutions of the same geometries (ReLU), sigmoid output.
// Loss per frame: sum over pixels of (x_hat - x_clean)^2 + beta * KL, mean
// over the batch.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <vector>

#include "common/rng.h"
#include "learn/nn.h"

namespace learn {

struct VaeConfig {
  int width = 128, height = 80;
  int latent = 32;
  double beta = 3.0;
  // 32-32-64-64-128-128 is about 4x the cost (bench figures in the README).
  std::array<int, 6> channels{16, 32, 32, 64, 64, 128};
  double lr = 1e-3;
  uint64_t seed = 1;  // initialization and the reparameterization noise
  // The depth input: d / range_m (the paper's), or with inverse_depth
  // (1/near_m - 1/d) / (1/near_m - 1/range_m), which spends the input's
  // resolution near the camera (at 0.5 m, 2.4x that of d / range_m with
  // near_m 0.1 and range_m 6). Not part of the checkpoint's shape record:
  // whoever loads a VAE takes these from the settings it was trained with.
  double range_m = 6.0;
  bool inverse_depth = false;
  double near_m = 0.1;
  // The convolutions' and the linear layers' products (learn/nn.h,
  // learn/kernels.h). Not a checkpoint record. FixedOrder: the same bits on
  // the AVX2 and the AVX-512 path, not Eigen's (the vae stage's code version
  // 2 and the goldens were rewritten when it became the default).
  DenseKernel dense_kernel = DenseKernel::FixedOrder;
};

struct VaeTrainStats {
  double loss = 0, reconstruction = 0, kl = 0;  // per frame, mean over the batch
};

class BetaVae {
 public:
  explicit BetaVae(const VaeConfig& config);
  BetaVae(const BetaVae&) = delete;  // the optimizer points into the layers
  BetaVae& operator=(const BetaVae&) = delete;

  // One Adam step on a batch: `noisy` goes in, `clean` is the target.
  VaeTrainStats train_step(const MatF& noisy, const MatF& clean);
  // The loss of a batch without training (z = mu: no sampling).
  VaeTrainStats evaluate(const MatF& input, const MatF& target);
  MatF encode(const MatF& frames);  // latent mean, latent x N
  MatF decode(const MatF& latents);  // frames in [0, 1]
  MatF reconstruct(const MatF& frames) { return decode(encode(frames)); }

  void save(const std::filesystem::path& path) const;
  void load(const std::filesystem::path& path);  // config must match
  uint64_t weight_hash();
  uint64_t state_hash();  // weights + Adam + noise RNG
  const VaeConfig& config() const { return config_; }
  int frame_size() const { return config_.width * config_.height; }
  ParamList<float> params();

 private:
  void encoder_forward(const MatF& x);
  const MatF& decoder_forward(const MatF& z);
  VaeConfig config_;
  common::Rng init_rng_, noise_rng_;
  std::vector<Conv2d<float>> encoder_;
  Linear<float> head_;
  Linear<float> decoder_input_;
  std::vector<ConvTranspose2d<float>> decoder_;
  Adam<float>* opt_ = nullptr;
  std::vector<Adam<float>> opt_storage_;  // one element; built after the layers
  std::vector<MatF> enc_out_, dec_out_;   // post-activation outputs
  std::vector<MatF> enc_grad_, dec_grad_;  // dL/d(output) of each layer
  MatF out_grad_;
  MatF mu_, logvar_, dec_in_;
};

// Depth in metres -> network input in [0, 1] as `config` encodes it (values
// past range_m and non-finite values become 1, i.e. "nothing within range").
void depth_input(const VaeConfig& config, std::span<const float> depth_m, std::span<float> out);
// The depth in metres that an input value (a reconstruction's) stands for.
float depth_of_input(const VaeConfig& config, float x);
// Sensor dropout as in the paper's training: each pixel becomes 0 (no
// return) with probability p.
MatF add_dropout(const MatF& clean, double p, common::Rng& rng);

}  // namespace learn
