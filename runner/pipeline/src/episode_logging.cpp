#include "episode_logging.h"

#include <cmath>
#include <stdexcept>
#include <tuple>

#include "common/hash.h"
#include "dataset.h"

namespace runner {
using nlohmann::json;

metrics::Outcome episode_outcome(world2d::Termination t) {
  switch (t) {
    case world2d::Termination::goal: return metrics::Outcome::success;
    case world2d::Termination::collision: return metrics::Outcome::collision;
    case world2d::Termination::timeout: return metrics::Outcome::timeout;
    case world2d::Termination::none: break;
  }
  throw std::logic_error("episode_outcome: the episode has not ended");
}

world2d::Termination termination_of(metrics::Outcome o) {
  switch (o) {
    case metrics::Outcome::success: return world2d::Termination::goal;
    case metrics::Outcome::collision: return world2d::Termination::collision;
    case metrics::Outcome::timeout: return world2d::Termination::timeout;
  }
  return world2d::Termination::none;
}

const char* outcome_name(world2d::Termination t) {
  return t == world2d::Termination::none ? "none" : metrics::to_string(episode_outcome(t));
}

namespace {
std::vector<logs::episode::Block> blocks_of(const world2d::Scene& scene) {
  std::vector<logs::episode::Block> blocks;
  auto add = [&](const world2d::Block& b, const std::string& kind, size_t i) {
    logs::episode::Block out;
    out.id = kind + "/" + std::to_string(i) + "/" + b.name;
    out.kind = kind;
    for (const auto& p : b.footprint) out.footprint_m.push_back({p.x, p.y});
    out.height_m = b.height_m;
    blocks.push_back(std::move(out));
  };
  for (size_t i = 0; i < scene.walls.size(); ++i) add(scene.walls[i], "wall", i);
  for (size_t i = 0; i < scene.furniture.size(); ++i) add(scene.furniture[i], "furniture", i);
  return blocks;
}
logs::episode::Pose2 pose_of(const world2d::Pose2& p) { return {p.x, p.y, p.yaw}; }
}  // namespace

EpisodeLogger::EpisodeLogger(const std::filesystem::path& path, const json& job, const std::string& configuration)
    : writer_(path), log_(writer_), configuration_(configuration) {
  const std::string text = job.dump(2);
  logs::episode::RunInfo info;
  info.run_id = job.value("name", "");
  info.configuration = configuration;
  info.manifest_hash = job.value("key", "");
  info.seed = job.contains("params") ? job["params"].value("seed", uint64_t(0)) : 0;
  log_.run_info(info);
  writer_.write(logs::Attachment{0, 0, "job.json", "application/json", {text.begin(), text.end()}});
}

uint64_t EpisodeLogger::time_ns(double t_s) const {
  return uint64_t(std::llround((offset_s_ + t_s) * 1e9));
}

void EpisodeLogger::begin(const EpisodeRecord& rec, const world2d::Scene& scene, const std::string& stage) {
  logs::episode::EpisodeStart e;
  e.episode_index = uint64_t(rec.index);
  e.seed = rec.rng_key;
  e.scene = scene.name;
  e.configuration = configuration_;
  e.stage = stage;
  e.human_mode = int(rec.human_mode);
  e.robot_start = pose_of(rec.start);
  e.goal = {rec.goal.x, rec.goal.y, 0.0};
  log_.start(time_ns(0.0), e, blocks_of(scene));
}

void EpisodeLogger::step(const StepRecord& s, const Observation& obs, bool with_depth) {
  logs::episode::Step out;
  // Step k's messages at t_k + 1 ns keep the episode-start messages first.
  out.time_ns = time_ns(s.t_s) + 1;
  out.step = uint32_t(std::llround(s.t_s / world2d::kControlDt_s));
  out.robot = pose_of(s.robot);
  if (s.human_present) out.human = logs::episode::Pose2{s.human.x, s.human.y, 0.0};
  logs::episode::DepthFrame frame;
  if (with_depth) {
    frame.depth_mm = depth_to_mm(obs.depth_m);
    out.depth = &frame;
  }
  out.action.v_mps = s.action.v_mps;
  out.action.omega_radps = s.action.omega_rps;
  std::tie(out.action.linear, out.action.angular) = to_normalized(s.action);
  out.reward = s.reward;
  out.observation_hash = s.observation_hash;
  log_.step(out);
  last_time_ns_ = out.time_ns;
}

void EpisodeLogger::end(const EpisodeRecord& rec) {
  const double duration_s = double(rec.steps.size()) * world2d::kControlDt_s;
  logs::episode::EpisodeEnd e;
  e.episode_index = uint64_t(rec.index);
  e.steps = uint32_t(rec.steps.size());
  e.outcome = outcome_name(rec.outcome);
  e.episode_return = rec.return_sum;
  log_.end(time_ns(duration_s) + 2, e);
  skip(rec.steps.size());
}

void EpisodeLogger::skip(size_t steps) {
  // The next episode starts a second after this one ended.
  offset_s_ += double(steps) * world2d::kControlDt_s + 1.0;
}

void EpisodeLogger::training(const logs::episode::TrainingPoint& point) {
  training_time_ns_ = std::max(training_time_ns_ + 1, last_time_ns_);
  log_.training(training_time_ns_, point);
}

void EpisodeLogger::validation(const logs::episode::ValidationPoint& point) {
  validation_time_ns_ = std::max(validation_time_ns_ + 1, last_time_ns_);
  log_.validation(validation_time_ns_, point);
}

void EpisodeLogger::close() { writer_.close(); }

}  // namespace runner
