// Episodes into MCAP (logs/README.md lists the topics). One log per job;
// episode k's times are offset so that log_time rises through the file while
// each step's time is still simulation time.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "logs/episode.h"
#include "logs/mcap.h"
#include "metrics/social.h"
#include "rollout.h"

namespace runner {

class EpisodeLogger {
 public:
  // Opens `path` (written to a temporary name, renamed on close()). The job
  // description is attached as "job.json": replay rebuilds episodes from it.
  EpisodeLogger(const std::filesystem::path& path, const nlohmann::json& job, const std::string& configuration);
  void begin(const EpisodeRecord& start, const world2d::Scene& scene, const std::string& stage);
  void step(const StepRecord& step, const Observation& obs, bool with_depth);
  void end(const EpisodeRecord& rec);
  // Moves the clock past an episode of `steps` steps without writing it, as
  // end() does after writing one: replay re-creates episode k at the times
  // the job wrote it by skipping the k episodes before it.
  void skip(size_t steps);
  // A training-curve point, stamped just after the last logged step.
  void training(const logs::episode::TrainingPoint& point);
  // A validation's point (/training/validation), stamped the same way.
  void validation(const logs::episode::ValidationPoint& point);
  void close();
  const std::map<std::string, uint64_t>& message_counts() const { return log_.message_counts(); }

 private:
  uint64_t time_ns(double t_s) const;
  logs::Writer writer_;
  logs::episode::EpisodeLog log_;
  std::string configuration_;
  double offset_s_ = 0.0;
  uint64_t last_time_ns_ = 0, training_time_ns_ = 0, validation_time_ns_ = 0;
};

// An ended episode's outcome as the evaluation counts it (metrics::Outcome,
// named by metrics::to_string, read back by metrics::outcome_from_string),
// and back as the world's termination (world2d::to_string names it as the
// report's plots do: "goal" for a success). Throws for an episode not ended.
metrics::Outcome episode_outcome(world2d::Termination t);
world2d::Termination termination_of(metrics::Outcome o);
// The outcome's name in logs and tables ("success", "collision", "timeout";
// "none" for an episode not ended).
const char* outcome_name(world2d::Termination t);

}  // namespace runner
