#include "learn/vae.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "common/hash.h"
#include "learn/checkpoint.h"
#include "learn/profile.h"

namespace learn {

namespace {
const std::string kProfileName = "vae";

std::vector<ConvGeometry> encoder_geometry(const VaeConfig& c) {
  const int kernels[6] = {4, 3, 3, 3, 3, 3};
  const int strides[6] = {2, 2, 2, 2, 1, 2};
  std::vector<ConvGeometry> out;
  int ch = 1, h = c.height, w = c.width;
  for (int k = 0; k < 6; ++k) {
    ConvGeometry g;
    g.in_channels = ch;
    g.in_height = h;
    g.in_width = w;
    g.out_channels = c.channels[size_t(k)];
    g.kernel = kernels[k];
    g.stride = strides[k];
    g.padding = 1;
    if (g.out_channels < 1 || g.out_height() < 1 || g.out_width() < 1)
      throw std::invalid_argument("VaeConfig: frame " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                                  " is too small for six conv layers");
    out.push_back(g);
    ch = g.out_channels;
    h = g.out_height();
    w = g.out_width();
  }
  return out;
}

const VaeConfig& checked(const VaeConfig& c) {
  if (c.latent < 1 || c.width < 8 || c.height < 8 || c.beta < 0)
    throw std::invalid_argument("VaeConfig: invalid latent size, frame size or beta");
  return c;
}
}  // namespace

BetaVae::BetaVae(const VaeConfig& config)
    : config_(checked(config)),
      init_rng_(config.seed, "learn.vae.init"),
      noise_rng_(config.seed, "learn.vae.noise"),
      head_(encoder_geometry(config).back().out_size(), 2 * config.latent, Init::Xavier, init_rng_, "vae.head",
            config.dense_kernel),
      decoder_input_(config.latent, encoder_geometry(config).back().out_size(), Init::He, init_rng_,
                     "vae.decoder_input", config.dense_kernel) {
  const std::vector<ConvGeometry> geo = encoder_geometry(config_);
  for (size_t k = 0; k < geo.size(); ++k)
    encoder_.emplace_back(geo[k], Init::He, init_rng_, "vae.encoder." + std::to_string(k), config_.dense_kernel);
  for (size_t k = geo.size(); k-- > 0;)
    decoder_.emplace_back(geo[k], k == 0 ? Init::Xavier : Init::He, init_rng_, "vae.decoder." + std::to_string(k),
                          config_.dense_kernel);
  Adam<float>::Options o;
  o.lr = config_.lr;
  opt_storage_.emplace_back(params(), o);
  opt_ = &opt_storage_.front();
  enc_out_.resize(encoder_.size());
  dec_out_.resize(decoder_.size());
  enc_grad_.resize(encoder_.size());
  dec_grad_.resize(decoder_.size());
}

ParamList<float> BetaVae::params() {
  ParamList<float> out;
  for (auto& c : encoder_) out.insert(out.end(), {&c.weight, &c.bias});
  out.insert(out.end(), {&head_.weight, &head_.bias, &decoder_input_.weight, &decoder_input_.bias});
  for (auto& d : decoder_) out.insert(out.end(), {&d.weight, &d.bias});
  return out;
}

void BetaVae::encoder_forward(const MatF& x) {
  if (x.rows() != frame_size())
    throw std::invalid_argument("BetaVae: frames have " + std::to_string(x.rows()) + " values, expected " +
                                std::to_string(frame_size()));
  const MatF* in = &x;
  for (size_t k = 0; k < encoder_.size(); ++k) {
    const MatF& y = encoder_[k].forward(*in);
    profile::Scope a(kProfileName, "act");
    activate_into(Activation::Relu, y, enc_out_[k]);
    in = &enc_out_[k];
  }
  const MatF& stats = head_.forward(enc_out_.back());
  mu_ = stats.topRows(config_.latent);
  logvar_ = stats.bottomRows(config_.latent);
}

const MatF& BetaVae::decoder_forward(const MatF& z) {
  dec_in_ = decoder_input_.forward(z);
  {
    profile::Scope a(kProfileName, "act");
    activate(Activation::Relu, dec_in_);
  }
  const MatF* in = &dec_in_;
  for (size_t k = 0; k < decoder_.size(); ++k) {
    const MatF& y = decoder_[k].forward(*in);
    profile::Scope a(kProfileName, "act");
    activate_into(k + 1 == decoder_.size() ? Activation::Sigmoid : Activation::Relu, y, dec_out_[k]);
    in = &dec_out_[k];
  }
  return dec_out_.back();
}

VaeTrainStats BetaVae::train_step(const MatF& noisy, const MatF& clean) {
  if (clean.rows() != noisy.rows() || clean.cols() != noisy.cols())
    throw std::invalid_argument("BetaVae::train_step: noisy and clean batches differ in shape");
  const ParamList<float> ps = params();
  profile::Scope zg(kProfileName, "zero_grad");
  zero_grad(ps);
  zg.stop();
  encoder_forward(noisy);
  profile::Scope rp(kProfileName, "loss");
  const MatF eps = normal_matrix<float>(config_.latent, int(noisy.cols()), noise_rng_);
  const MatF z = reparameterize<float>(mu_, logvar_, eps);
  rp.stop();
  const MatF& out = decoder_forward(z);

  profile::Scope ls(kProfileName, "loss");
  MatF& dout = out_grad_;
  MatF dmu_kl, dlv_kl;
  VaeTrainStats s;
  s.reconstruction = sse_loss<float>(out, clean, &dout);
  s.kl = gaussian_kl<float>(mu_, logvar_, &dmu_kl, &dlv_kl);
  s.loss = s.reconstruction + config_.beta * s.kl;
  ls.stop();

  // Gradients flow through per-layer buffers that keep their size between
  // steps: the frames' gradients are megabytes, and reallocating them each
  // step costs more in page faults than the arithmetic saved.
  profile::Scope ab(kProfileName, "act");
  activation_backward_inplace(Activation::Sigmoid, out, dout);
  ab.stop();
  const MatF* g = &dout;
  for (size_t k = decoder_.size(); k-- > 0;) {
    const MatF& dx = decoder_[k].backward(*g, true);
    profile::Scope a(kProfileName, "act");
    activation_backward_into(Activation::Relu, k > 0 ? dec_out_[k - 1] : dec_in_, dx, dec_grad_[k]);
    g = &dec_grad_[k];
  }
  const MatF dz = decoder_input_.backward(*g, true);
  profile::Scope rb(kProfileName, "loss");
  MatF dmu, dlv;
  reparameterize_backward<float>(logvar_, eps, dz, dmu, dlv);
  const float beta = float(config_.beta);
  MatF dstats(2 * config_.latent, noisy.cols());
  dstats.topRows(config_.latent) = dmu + beta * dmu_kl;
  dstats.bottomRows(config_.latent) = dlv + beta * dlv_kl;
  rb.stop();
  {
    const MatF& dx = head_.backward(dstats, true);
    profile::Scope a(kProfileName, "act");
    activation_backward_into(Activation::Relu, enc_out_.back(), dx, enc_grad_.back());
  }
  // enc_grad_[k]: the gradient at layer k's output, through its ReLU.
  for (size_t k = encoder_.size(); k-- > 0;) {
    const MatF& dx = encoder_[k].backward(enc_grad_[k], k > 0);
    if (k == 0) break;
    profile::Scope a(kProfileName, "act");
    activation_backward_into(Activation::Relu, enc_out_[k - 1], dx, enc_grad_[k - 1]);
  }
  profile::Scope ad(kProfileName, "adam");
  opt_->step();
  return s;
}

VaeTrainStats BetaVae::evaluate(const MatF& input, const MatF& target) {
  encoder_forward(input);
  const MatF& out = decoder_forward(mu_);
  VaeTrainStats s;
  s.reconstruction = sse_loss<float>(out, target, nullptr);
  s.kl = gaussian_kl<float>(mu_, logvar_, nullptr, nullptr);
  s.loss = s.reconstruction + config_.beta * s.kl;
  return s;
}

MatF BetaVae::encode(const MatF& frames) {
  encoder_forward(frames);
  return mu_;
}

MatF BetaVae::decode(const MatF& latents) {
  if (latents.rows() != config_.latent)
    throw std::invalid_argument("BetaVae::decode: latents have " + std::to_string(latents.rows()) + " rows, expected " +
                                std::to_string(config_.latent));
  return decoder_forward(latents);
}

namespace {
std::vector<uint64_t> shape_record(const VaeConfig& c) {
  std::vector<uint64_t> s{uint64_t(c.width), uint64_t(c.height), uint64_t(c.latent)};
  for (int ch : c.channels) s.push_back(uint64_t(ch));
  return s;
}
}  // namespace

void BetaVae::save(const std::filesystem::path& path) const {
  auto& self = const_cast<BetaVae&>(*this);  // params() hands out pointers; nothing changes
  CheckpointWriter w("beta_vae");
  w.put_u64("config.shape", shape_record(config_));
  w.put_params("net", self.params());
  opt_->save(w, "adam");
  w.put_rng("rng.noise", noise_rng_);
  w.write(path);
}

void BetaVae::load(const std::filesystem::path& path) {
  CheckpointReader r(path, "beta_vae");
  if (r.get_u64("config.shape") != shape_record(config_))
    throw CheckpointError(path.string() + ": record 'config.shape': frame size, latent or channels differ");
  r.get_params("net", params());
  opt_->load(r, "adam");
  r.get_rng("rng.noise", noise_rng_);
}

uint64_t BetaVae::weight_hash() { return hash_params(params()); }

uint64_t BetaVae::state_hash() {
  uint64_t rng[4];
  std::memcpy(rng, &noise_rng_, sizeof rng);
  return common::xxh64(rng, sizeof rng, opt_->hash(weight_hash()));
}

void depth_input(const VaeConfig& config, std::span<const float> depth_m, std::span<float> out) {
  if (out.size() != depth_m.size()) throw std::invalid_argument("depth_input: sizes differ");
  const float range_m = float(config.range_m), inv_near = float(1.0 / config.near_m);
  const float inv_span = float(1.0 / (1.0 / config.near_m - 1.0 / config.range_m));
  // One loop per mode, free of branches, so that it vectorises (a frame
  // per environment step); every operation is exactly rounded, so the
  // vector width does not change a bit.
  const size_t n = depth_m.size();
  const float* d = depth_m.data();
  float* x = out.data();
  if (!config.inverse_depth) {
    for (size_t i = 0; i < n; ++i) {
      const float v = std::clamp(d[i] / range_m, 0.0f, 1.0f);
      x[i] = std::isfinite(d[i]) ? v : 1.0f;
    }
  } else {
    for (size_t i = 0; i < n; ++i) {
      const float v = d[i] > 0.0f ? std::clamp((inv_near - 1.0f / d[i]) * inv_span, 0.0f, 1.0f) : 0.0f;
      x[i] = std::isfinite(d[i]) ? v : 1.0f;
    }
  }
}

float depth_of_input(const VaeConfig& config, float x) {
  if (!config.inverse_depth) return x * float(config.range_m);
  const double inv = 1.0 / config.near_m - double(x) * (1.0 / config.near_m - 1.0 / config.range_m);
  return float(1.0 / inv);
}

MatF add_dropout(const MatF& clean, double p, common::Rng& rng) {
  MatF out = clean;
  for (Eigen::Index j = 0; j < out.cols(); ++j)
    for (Eigen::Index i = 0; i < out.rows(); ++i)
      if (rng.bernoulli(p)) out(i, j) = 0.0f;
  return out;
}

}  // namespace learn
