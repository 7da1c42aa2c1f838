#include "pipeline/policy.h"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "engine/graph.h"
#include "nav.h"
#include "pipeline/env.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// An artifact's meta.json, refused unless its stage is one of `stages` (the
// message names them: "train", "demos or train").
json artifact_meta(const fs::path& dir, const std::vector<std::string>& stages, const std::string& argument) {
  const fs::path meta = dir / "meta.json";
  if (!fs::is_regular_file(meta)) throw EnvFileMissing(argument + ": no file " + meta.string());
  json m = json::parse(read_file(meta));
  const std::string stage = m.value("stage", "?");
  if (std::find(stages.begin(), stages.end(), stage) == stages.end()) {
    std::string names;
    for (size_t i = 0; i < stages.size(); ++i) names += (i ? " or " : "") + stages[i];
    throw EnvError(argument + ": " + dir.string() + " is a " + stage + " artifact, not a " + names + " one");
  }
  return m;
}

// An input's artifact beside a demos or train job's, as the run folder lays them
// out: artifacts/<stage>/<first 16 digits of its key>; empty when the job has
// no input of that stage.
fs::path input_dir(const fs::path& artifact_dir, const json& meta, const std::string& stage) {
  for (const auto& [name, key] : meta.at("inputs").items()) {
    if (name.substr(0, name.find('/')) != stage) continue;
    const fs::path dir = artifact_dir.parent_path().parent_path() / stage / key.get<std::string>().substr(0, 16);
    if (!fs::is_directory(dir)) throw EnvFileMissing(artifact_dir.string() + ": its input " + name + " is not in " + dir.string());
    return dir;
  }
  return {};
}

}  // namespace

struct StateEncoder::Impl {
  std::unique_ptr<learn::BetaVae> vae;
  std::unique_ptr<learn::Predictor> predictor;
  StateSpec state;
  std::unique_ptr<StateBuilder> builder;
};

StateEncoder::StateEncoder(const fs::path& dir, std::optional<bool> human_detection) : impl_(std::make_unique<Impl>()) {
  const json meta = artifact_meta(dir, {"demos", "train"}, "artifact_dir");
  Impl& m = *impl_;
  const json& params = meta.at("params");
  m.state = state_spec_from_params(params);
  // A demos job's parameters have no human_detection: its states see the human.
  m.state.human_detection = human_detection.value_or(params.value("human_detection", true));
  const fs::path vae_dir = input_dir(dir, meta, "vae");
  if (vae_dir.empty()) throw EnvError("artifact_dir: " + dir.string() + " has no vae input");
  m.vae = load_vae(vae_dir);
  if (m.state.predicted_pose) m.predictor = load_predictor(input_dir(dir, meta, "predictor"));
  m.builder = std::make_unique<StateBuilder>(*m.vae, m.state, m.predictor.get());
}

StateEncoder::~StateEncoder() = default;

std::vector<float> StateEncoder::encode(const Observation& obs, const world2d::Action& last_action, bool episode_start) {
  if (episode_start) impl_->builder->reset();
  return impl_->builder->next(obs, last_action);
}

int StateEncoder::state_dim() const { return impl_->state.dim(); }

struct NavPolicy::Impl {
  std::unique_ptr<learn::Td3Agent> agent;
  std::unique_ptr<StateEncoder> encoder;
  world2d::Action last;
};

NavPolicy::NavPolicy(const PolicySettings& s) : impl_(std::make_unique<Impl>()) {
  artifact_meta(s.train_dir, {"train"}, "train_dir");
  impl_->encoder = std::make_unique<StateEncoder>(s.train_dir, s.human_detection);
  impl_->agent = load_agent(s.train_dir, s.manifest_dir);
}

NavPolicy::~NavPolicy() = default;

// policy_controller's body, with the episode start given instead of read
// from the episode.
std::vector<float> NavPolicy::act(const Observation& obs, bool episode_start) {
  Impl& m = *impl_;
  std::vector<float> a = m.agent->act(m.encoder->encode(obs, m.last, episode_start), nullptr);
  m.last = to_action(a);
  return a;
}

int NavPolicy::state_dim() const { return impl_->encoder->state_dim(); }

}  // namespace runner
