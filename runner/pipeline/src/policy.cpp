#include "pipeline/policy.h"

#include <nlohmann/json.hpp>

#include "engine/graph.h"
#include "nav.h"
#include "pipeline/env.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const json& train_meta(const fs::path& train_dir, json& storage) {
  const fs::path meta = train_dir / "meta.json";
  if (!fs::is_regular_file(meta)) throw EnvFileMissing("train_dir: no file " + meta.string());
  storage = json::parse(read_file(meta));
  if (storage.value("stage", "") != "train") {
    throw EnvError("train_dir: " + train_dir.string() + " is a " + storage.value("stage", "?") + " artifact, not a train one");
  }
  return storage;
}

// An input's artifact beside the train job's, as the run folder lays them
// out: artifacts/<stage>/<first 16 digits of its key>; empty when the job has
// no input of that stage.
fs::path input_dir(const fs::path& train_dir, const json& meta, const std::string& stage) {
  for (const auto& [name, key] : meta.at("inputs").items()) {
    if (name.substr(0, name.find('/')) != stage) continue;
    const fs::path dir = train_dir.parent_path().parent_path() / stage / key.get<std::string>().substr(0, 16);
    if (!fs::is_directory(dir)) throw EnvFileMissing("train_dir: its input " + name + " is not in " + dir.string());
    return dir;
  }
  return {};
}

}  // namespace

struct NavPolicy::Impl {
  std::unique_ptr<learn::Td3Agent> agent;
  std::unique_ptr<learn::BetaVae> vae;
  std::unique_ptr<learn::Predictor> predictor;
  StateSpec state;
  std::unique_ptr<StateBuilder> builder;
  world2d::Action last;
};

NavPolicy::NavPolicy(const PolicySettings& s) : impl_(std::make_unique<Impl>()) {
  json storage;
  const json& meta = train_meta(s.train_dir, storage);
  Impl& m = *impl_;
  const json& params = meta.at("params");
  m.state = state_spec_from_params(params);
  m.state.human_detection = s.human_detection.value_or(params.at("human_detection").get<bool>());
  const fs::path vae_dir = input_dir(s.train_dir, meta, "vae");
  if (vae_dir.empty()) throw EnvError("train_dir: " + s.train_dir.string() + " has no vae input");
  m.vae = load_vae(vae_dir);
  if (m.state.predicted_pose) m.predictor = load_predictor(input_dir(s.train_dir, meta, "predictor"));
  m.agent = load_agent(s.train_dir, s.manifest_dir);
  m.builder = std::make_unique<StateBuilder>(*m.vae, m.state, m.predictor.get());
}

NavPolicy::~NavPolicy() = default;

// policy_controller's body, with the episode start given instead of read
// from the episode.
std::vector<float> NavPolicy::act(const Observation& obs, bool episode_start) {
  Impl& m = *impl_;
  if (episode_start) m.builder->reset();
  std::vector<float> a = m.agent->act(m.builder->next(obs, m.last), nullptr);
  m.last = to_action(a);
  return a;
}

int NavPolicy::state_dim() const { return impl_->state.dim(); }

}  // namespace runner
