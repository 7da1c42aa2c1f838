#include "learn/td3.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "common/hash.h"
#include "learn/checkpoint.h"

namespace learn {

namespace {
MatF vstack(const MatF& top, const MatF& bottom) {
  MatF out(top.rows() + bottom.rows(), top.cols());
  out.topRows(top.rows()) = top;
  out.bottomRows(bottom.rows()) = bottom;
  return out;
}

const Td3Config& checked(const Td3Config& c) {
  if (c.state_dim < 1 || c.action_dim < 1 || c.hidden.empty() || c.policy_delay < 1 ||
      c.batch_experience < 1 || c.batch_demo < 0 || c.tau < 0 || c.tau > 1 || c.n_step < 1 || c.n_step > 255)
    throw std::invalid_argument("Td3Config: invalid dimensions, batch sizes, tau, policy delay or n_step");
  return c;
}

HiddenNorm critic_norm(const Td3Config& c) { return c.critic_layer_norm ? HiddenNorm::Layer : HiddenNorm::None; }

// discounts[k] = gamma^k, the bootstrap's weight after k environment steps.
std::vector<float> discounts(const Td3Config& c) {
  std::vector<float> d(size_t(c.n_step) + 1);
  for (size_t k = 0; k < d.size(); ++k) d[k] = float(std::pow(c.gamma, double(k)));
  return d;
}

Adam<float>::Options adam(double lr) {
  Adam<float>::Options o;
  o.lr = lr;
  return o;
}
}  // namespace

Td3Agent::Td3Agent(const Td3Config& config)
    : config_(checked(config)),
      init_rng_(config.seed, "learn.td3.init"),
      actor_(config.state_dim, config.hidden, config.action_dim, Activation::Tanh, init_rng_, "actor",
             HiddenNorm::None, config.dense_kernel),
      critic1_(config.state_dim + config.action_dim, config.hidden, 1, Activation::Identity, init_rng_,
               "critic1", critic_norm(config), config.dense_kernel),
      critic2_(config.state_dim + config.action_dim, config.hidden, 1, Activation::Identity, init_rng_,
               "critic2", critic_norm(config), config.dense_kernel),
      actor_target_(actor_),
      critic1_target_(critic1_),
      critic2_target_(critic2_),
      actor_opt_(actor_.params(), adam(config.lr_actor)),
      critic1_opt_(critic1_.params(), adam(config.lr_critic)),
      critic2_opt_(critic2_.params(), adam(config.lr_critic)),
      replay_(config.state_dim, config.action_dim, config.replay_capacity, TransitionBuffer::WhenFull::Overwrite,
              config.n_step),
      demos_(config.state_dim, config.action_dim, config.demo_capacity, TransitionBuffer::WhenFull::Reject,
             config.n_step),
      collisions_(config.state_dim, config.action_dim, config.replay_capacity, TransitionBuffer::WhenFull::Overwrite,
                  config.n_step),
      discounts_(discounts(config)),
      update_rng_(config.seed, "learn.td3.update") {}

std::vector<float> Td3Agent::act(std::span<const float> state, common::Rng* exploration) {
  if (int(state.size()) != config_.state_dim)
    throw std::invalid_argument("Td3Agent::act: state has " + std::to_string(state.size()) + " values, expected " +
                                std::to_string(config_.state_dim));
  const MatF s = Eigen::Map<const MatF>(state.data(), config_.state_dim, 1);
  const MatF a = actor_.infer(s);
  std::vector<float> out(a.data(), a.data() + a.size());
  if (exploration)
    for (float& x : out)
      x = std::clamp(float(x + exploration->normal(0.0, config_.exploration_noise)), -1.0f, 1.0f);
  return out;
}

void Td3Agent::add_experience(const Transition& t, bool is_collision) {
  replay_.add(t);
  if (is_collision && config_.batch_collision > 0) collisions_.add(t);
}

MatF Td3Agent::act_batch(const MatF& states) { return actor_.infer(states); }

std::vector<float> Td3Agent::random_action(common::Rng& rng) const {
  std::vector<float> a(size_t(config_.action_dim));
  for (float& x : a) x = float(rng.uniform(-1.0, 1.0));
  return a;
}

std::pair<MatF, MatF> Td3Agent::q_values(const MatF& states, const MatF& actions) {
  const MatF sa = vstack(states, actions);
  return {critic1_.infer(sa), critic2_.infer(sa)};
}

Td3UpdateStats Td3Agent::update() {
  if (replay_.size() == 0) throw std::logic_error("Td3Agent::update: the replay buffer is empty");
  const Eigen::Index ne = config_.batch_experience;
  const Eigen::Index nc = (config_.batch_collision > 0 && collisions_.size() > 0) ? config_.batch_collision : 0;
  const Eigen::Index nd = (config_.batch_demo > 0 && demos_.size() > 0) ? config_.batch_demo : 0;
  const Eigen::Index n = ne + nc + nd;
  const int A = config_.action_dim;
  batch_.states.resize(config_.state_dim, n);
  batch_.actions.resize(A, n);
  batch_.rewards.resize(1, n);
  batch_.next_states.resize(config_.state_dim, n);
  batch_.dones.resize(1, n);
  batch_.steps.resize(1, n);
  replay_.sample_into(size_t(ne), update_rng_, batch_, 0);
  if (nc > 0) collisions_.sample_into(size_t(nc), update_rng_, batch_, ne);
  if (nd > 0) demos_.sample_into(size_t(nd), update_rng_, batch_, ne + nc);

  // Target: clipped double Q with target policy smoothing.
  MatF next_actions = actor_target_.infer(batch_.next_states);
  for (Eigen::Index j = 0; j < n; ++j)
    for (int i = 0; i < A; ++i) {
      const float eps = std::clamp(float(update_rng_.normal(0.0, config_.target_noise)),
                                   -float(config_.target_noise_clip), float(config_.target_noise_clip));
      next_actions(i, j) = std::clamp(next_actions(i, j) + eps, -1.0f, 1.0f);
    }
  const MatF next_sa = vstack(batch_.next_states, next_actions);
  const MatF q_next = critic1_target_.infer(next_sa).cwiseMin(critic2_target_.infer(next_sa));
  Eigen::Array<float, 1, Eigen::Dynamic> discount(n);
  for (Eigen::Index j = 0; j < n; ++j) discount(j) = discounts_[size_t(batch_.steps(0, j))];
  const MatF y = (batch_.rewards.array() + discount * (1.0f - batch_.dones.array()) * q_next.array()).matrix();

  Td3UpdateStats stats;
  const MatF sa = vstack(batch_.states, batch_.actions);
  MatF dq;
  zero_grad(critic1_.params());
  const MatF q1 = critic1_.forward(sa);
  const float loss1 = mse_loss<float>(q1, y, &dq);
  critic1_.backward(dq, false);
  critic1_opt_.step();
  zero_grad(critic2_.params());
  const float loss2 = mse_loss<float>(critic2_.forward(sa), y, &dq);
  critic2_.backward(dq, false);
  critic2_opt_.step();
  stats.critic_loss = 0.5 * (double(loss1) + double(loss2));
  stats.q_mean = double(q1.mean());

  ++updates_;
  if (updates_ % config_.policy_delay != 0) return stats;

  stats.actor_updated = true;
  zero_grad(actor_.params());
  const MatF pi = actor_.forward(batch_.states);
  const MatF q_pi = critic1_.forward(vstack(batch_.states, pi));
  const float lambda_rl = float(config_.lambda_rl), lambda_bc = float(config_.lambda_bc);
  // d(-lambda_RL * mean Q)/dQ; the critic's own gradients are not touched.
  const MatF dq_pi = MatF::Constant(1, n, -lambda_rl / float(n));
  MatF dpi = critic1_.backward(dq_pi, true, false).bottomRows(A);
  double bc = 0;
  if (nd > 0 && lambda_bc != 0.0f) {
    Eigen::Array<float, 1, Eigen::Dynamic> keep = Eigen::Array<float, 1, Eigen::Dynamic>::Ones(nd);
    if (config_.q_filter) {
      const MatF q_demo = critic1_.infer(vstack(batch_.states.rightCols(nd), batch_.actions.rightCols(nd)));
      keep = (q_demo.array() > q_pi.rightCols(nd).array()).cast<float>();
    }
    const MatF diff = pi.rightCols(nd) - batch_.actions.rightCols(nd);
    bc = double((diff.array().square().colwise().sum() * keep).sum());
    dpi.rightCols(nd).array() += (2.0f * lambda_bc * diff.array()).rowwise() * keep;
    stats.q_filter_pass = double(keep.mean());
  }
  actor_.backward(dpi, false);
  actor_opt_.step();
  stats.bc_loss = bc;
  stats.actor_loss = -double(lambda_rl) * double(q_pi.mean()) + double(lambda_bc) * bc;

  const float tau = float(config_.tau);
  polyak_update(actor_target_.params(), actor_.params(), tau);
  polyak_update(critic1_target_.params(), critic1_.params(), tau);
  polyak_update(critic2_target_.params(), critic2_.params(), tau);
  return stats;
}

ParamList<float> Td3Agent::all_params() {
  ParamList<float> out;
  for (Mlp<float>* m : {&actor_, &critic1_, &critic2_, &actor_target_, &critic1_target_, &critic2_target_}) {
    const ParamList<float> p = m->params();
    out.insert(out.end(), p.begin(), p.end());
  }
  return out;
}

namespace {
std::vector<uint64_t> shape_record(const Td3Config& c) {
  std::vector<uint64_t> s{uint64_t(c.state_dim), uint64_t(c.action_dim)};
  for (int h : c.hidden) s.push_back(uint64_t(h));
  return s;
}
constexpr const char* kShapeRecord = "config.shape";
constexpr const char* kTargetPrefix = "target";
// Settings a checkpoint records only away from their defaults, so that one
// at the defaults is byte for byte what it was before the setting existed.
constexpr const char* kCriticLayerNormRecord = "config.critic_layer_norm";
constexpr const char* kNStepRecord = "config.n_step";
constexpr const char* kActorKind = "td3.actor";

void put_setting(CheckpointWriter& w, const char* record, uint64_t value, uint64_t default_value) {
  if (value != default_value) w.put_u64(record, std::span<const uint64_t>(&value, 1));
}

void check_setting(const CheckpointReader& r, const std::filesystem::path& path, const char* record, uint64_t value,
                   uint64_t default_value) {
  uint64_t recorded = default_value;
  if (r.has(record)) {
    const std::vector<uint64_t> v = r.get_u64(record);
    if (v.size() != 1) throw CheckpointError(path.string() + ": record '" + record + "' must hold one value");
    recorded = v[0];
  }
  if (recorded != value)
    throw CheckpointError(path.string() + ": record '" + record + "': the checkpoint's is " +
                          std::to_string(recorded) + ", this agent's " + std::to_string(value));
}

void check_shape(const CheckpointReader& r, const std::filesystem::path& path, const Td3Config& c) {
  if (r.get_u64(kShapeRecord) != shape_record(c))
    throw CheckpointError(path.string() + ": record '" + kShapeRecord +
                          "': state/action/hidden sizes differ from this agent's");
}
}  // namespace

void Td3Agent::save(const std::filesystem::path& path) const {
  // The networks' params() are non-const accessors; saving does not change them.
  auto& self = const_cast<Td3Agent&>(*this);
  CheckpointWriter w("td3");
  w.put_u64(kShapeRecord, shape_record(config_));
  const Td3Config defaults;
  put_setting(w, kCriticLayerNormRecord, config_.critic_layer_norm, defaults.critic_layer_norm);
  put_setting(w, kNStepRecord, uint64_t(config_.n_step), uint64_t(defaults.n_step));
  w.put_params("net", self.actor_.params());
  w.put_params("net", self.critic1_.params());
  w.put_params("net", self.critic2_.params());
  w.put_params(kTargetPrefix, self.actor_target_.params());
  w.put_params(kTargetPrefix, self.critic1_target_.params());
  w.put_params(kTargetPrefix, self.critic2_target_.params());
  actor_opt_.save(w, "adam.actor");
  critic1_opt_.save(w, "adam.critic1");
  critic2_opt_.save(w, "adam.critic2");
  replay_.save(w, "replay");
  demos_.save(w, "demos");
  if (config_.batch_collision > 0) collisions_.save(w, "collisions");
  w.put_rng("rng.update", update_rng_);
  const uint64_t updates = uint64_t(updates_);
  w.put_u64("updates", std::span<const uint64_t>(&updates, 1));
  w.write(path);
}

void Td3Agent::load(const std::filesystem::path& path) {
  CheckpointReader r(path, "td3");
  check_shape(r, path, config_);
  const Td3Config defaults;
  check_setting(r, path, kCriticLayerNormRecord, config_.critic_layer_norm, defaults.critic_layer_norm);
  check_setting(r, path, kNStepRecord, uint64_t(config_.n_step), uint64_t(defaults.n_step));
  r.get_params("net", actor_.params());
  r.get_params("net", critic1_.params());
  r.get_params("net", critic2_.params());
  r.get_params(kTargetPrefix, actor_target_.params());
  r.get_params(kTargetPrefix, critic1_target_.params());
  r.get_params(kTargetPrefix, critic2_target_.params());
  actor_opt_.load(r, "adam.actor");
  critic1_opt_.load(r, "adam.critic1");
  critic2_opt_.load(r, "adam.critic2");
  replay_.load(r, "replay");
  demos_.load(r, "demos");
  if (config_.batch_collision > 0) collisions_.load(r, "collisions");
  r.get_rng("rng.update", update_rng_);
  const std::vector<uint64_t> updates = r.get_u64("updates");
  if (updates.size() != 1) throw CheckpointError(path.string() + ": record 'updates' must hold one value");
  updates_ = int64_t(updates[0]);
}

void Td3Agent::save_actor(const std::filesystem::path& path) const {
  CheckpointWriter w(kActorKind);
  w.put_u64(kShapeRecord, shape_record(config_));
  w.put_params("net", const_cast<Td3Agent&>(*this).actor_.params());
  w.write(path);
}

void Td3Agent::load_actor(const std::filesystem::path& path) {
  CheckpointReader r(path, kActorKind);
  check_shape(r, path, config_);
  r.get_params("net", actor_.params());
}

uint64_t Td3Agent::weight_hash() { return hash_params(all_params()); }

uint64_t Td3Agent::state_hash() {
  uint64_t h = weight_hash();
  h = actor_opt_.hash(h);
  h = critic1_opt_.hash(h);
  h = critic2_opt_.hash(h);
  h = common::xxh64(&updates_, sizeof updates_, h);
  uint64_t rng_copy[4];
  std::memcpy(rng_copy, &update_rng_, sizeof rng_copy);
  h = common::xxh64(rng_copy, sizeof rng_copy, h);
  h = common::xxh64(&h, sizeof h, replay_.hash());
  h = common::xxh64(&h, sizeof h, demos_.hash());
  return config_.batch_collision > 0 ? common::xxh64(&h, sizeof h, collisions_.hash()) : h;
}

}  // namespace learn
