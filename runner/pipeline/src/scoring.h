// Scoring an evaluation episode: its episodes.json entry (eval.cpp writes
// it) as the metrics take an episode, and its figures against a drawn
// demonstration path. The analysis and the personas stage score the same way.
#pragma once

#include <nlohmann/json.hpp>

#include "metrics/frechet.h"
#include "metrics/social.h"

namespace runner {

// An episodes.json entry (robot, robot_yaw, human, outcome, collided_with, goal).
metrics::EpisodeRecord summary_record(const nlohmann::json& summary);
// Its robot positions, the curve the Fréchet metrics compare.
metrics::Curve robot_curve(const nlohmann::json& summary);

struct DemonstrationScore {
  metrics::DeviationResult deviation;  // t*, direction
  double f_t_star_m = 0.0, frechet_m = 0.0, discrete_frechet_m = 0.0;
};
// The deviation-aware metric f(t*), F and the discrete F of the robot's
// path against a demonstration's drawn path.
DemonstrationScore score_against(const metrics::Curve& robot, const metrics::Curve& drawn);

}  // namespace runner
