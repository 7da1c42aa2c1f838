#include "learn/predictor.h"

#include <stdexcept>

#include "learn/checkpoint.h"

namespace learn {

namespace {
const PredictorConfig& checked(const PredictorConfig& c) {
  if (c.latent < 1 || c.history < 1 || c.hidden < 1 || c.layers < 1 || c.pose_hidden < 1)
    throw std::invalid_argument("PredictorConfig: sizes must be positive");
  return c;
}
}  // namespace

Predictor::Predictor(const PredictorConfig& config)
    : config_(checked(config)),
      init_rng_(config.seed, "learn.predictor.init"),
      lstm_(config.lstm_input_size(), config.hidden, config.layers, init_rng_, "predictor.lstm", config.dense_kernel),
      latent_head_(config.hidden, 2 * config.latent, Init::Xavier, init_rng_, "predictor.latent_head",
                   config.dense_kernel),
      pose_head_(config.hidden, {config.pose_hidden}, 2, Activation::Identity, init_rng_, "predictor.pose_head",
                 HiddenNorm::None, config.dense_kernel) {
  Adam<float>::Options o;
  o.lr = config_.lr;
  opt_.emplace_back(params(), o);
}

ParamList<float> Predictor::params() {
  ParamList<float> out = lstm_.params();
  out.insert(out.end(), {&latent_head_.weight, &latent_head_.bias});
  const ParamList<float> p = pose_head_.params();
  out.insert(out.end(), p.begin(), p.end());
  return out;
}

std::vector<MatF> Predictor::split_steps(const MatF& inputs) const {
  if (inputs.rows() != config_.input_size())
    throw std::invalid_argument("Predictor: inputs have " + std::to_string(inputs.rows()) + " rows, expected " +
                                std::to_string(config_.input_size()) + " (history x step size)");
  const int n = config_.step_size();
  std::vector<MatF> steps(size_t(config_.history));
  for (int t = 0; t < config_.history; ++t) {
    MatF& s = steps[size_t(t)];
    s.resize(config_.lstm_input_size(), inputs.cols());
    s.topRows(n) = inputs.middleRows(Eigen::Index(t) * n, n);
    if (config_.pose_deltas) {
      if (t == 0)
        s.bottomRows(2).setZero();
      else
        s.bottomRows(2) = inputs.middleRows(Eigen::Index(t) * n, 2) - inputs.middleRows(Eigen::Index(t - 1) * n, 2);
    }
  }
  return steps;
}

MatF Predictor::last_pose(const MatF& inputs) const {
  return inputs.middleRows(Eigen::Index(config_.history - 1) * config_.step_size(), 2);
}

PredictorStats Predictor::train_step(const PredictorBatch& b) {
  const ParamList<float> ps = params();
  zero_grad(ps);
  const std::vector<MatF>& hs = lstm_.forward(split_steps(b.inputs));
  const MatF& h = hs.back();
  const MatF& stats = latent_head_.forward(h);
  const MatF mu = stats.topRows(config_.latent), lv = stats.bottomRows(config_.latent);
  MatF pose = pose_head_.forward(h);
  if (config_.pose_residual) pose += last_pose(b.inputs);
  MatF dmu, dlv, dpose;
  PredictorStats s;
  s.latent_nll = gaussian_nll<float>(mu, lv, b.next_latent, &dmu, &dlv);
  s.pose_sse = sse_loss<float>(pose, b.next_pose, &dpose);
  s.loss = s.latent_nll + config_.pose_weight * s.pose_sse;
  MatF dstats(2 * config_.latent, mu.cols());
  dstats.topRows(config_.latent) = dmu;
  dstats.bottomRows(config_.latent) = dlv;
  MatF dh = latent_head_.backward(dstats, true);
  dh += pose_head_.backward(dpose * float(config_.pose_weight), true);
  std::vector<MatF> dhs(hs.size());
  dhs.back() = dh;
  lstm_.backward(dhs, false);
  opt_.front().step();
  return s;
}

Prediction Predictor::predict(const MatF& inputs) const {
  const std::vector<MatF> hs = lstm_.infer(split_steps(inputs));
  const MatF stats = latent_head_.infer(hs.back());
  MatF pose = pose_head_.infer(hs.back());
  if (config_.pose_residual) pose += last_pose(inputs);
  return {stats.topRows(config_.latent), stats.bottomRows(config_.latent), pose};
}

PredictorStats Predictor::evaluate(const PredictorBatch& b) const {
  const Prediction p = predict(b.inputs);
  PredictorStats s;
  s.latent_nll = gaussian_nll<float>(p.latent_mu, p.latent_logvar, b.next_latent, nullptr, nullptr);
  s.pose_sse = sse_loss<float>(p.pose, b.next_pose, nullptr);
  s.loss = s.latent_nll + config_.pose_weight * s.pose_sse;
  return s;
}

namespace {
std::vector<uint64_t> shape_record(const PredictorConfig& c) {
  return {uint64_t(c.latent), uint64_t(c.history), uint64_t(c.hidden), uint64_t(c.layers), uint64_t(c.pose_hidden),
          uint64_t(c.pose_residual), uint64_t(c.pose_deltas)};
}
}  // namespace

void Predictor::save(const std::filesystem::path& path) const {
  auto& self = const_cast<Predictor&>(*this);  // params() hands out pointers; nothing changes
  CheckpointWriter w("lstm_predictor");
  w.put_u64("config.shape", shape_record(config_));
  w.put_params("net", self.params());
  opt_.front().save(w, "adam");
  w.write(path);
}

void Predictor::load(const std::filesystem::path& path) {
  CheckpointReader r(path, "lstm_predictor");
  if (r.get_u64("config.shape") != shape_record(config_))
    throw CheckpointError(path.string() + ": record 'config.shape': sizes differ from this predictor's");
  r.get_params("net", params());
  opt_.front().load(r, "adam");
}

uint64_t Predictor::weight_hash() { return hash_params(params()); }
uint64_t Predictor::state_hash() { return opt_.front().hash(weight_hash()); }

}  // namespace learn
