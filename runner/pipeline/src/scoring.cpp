#include "scoring.h"

#include <algorithm>

#include "world2d/world2d.h"

namespace runner {
using nlohmann::json;

metrics::EpisodeRecord summary_record(const nlohmann::json& e) {
  metrics::EpisodeRecord r;
  const auto& robot = e.at("robot");
  const auto& yaw = e.at("robot_yaw");
  for (size_t i = 0; i < robot.size(); ++i) {
    r.robot.push_back({double(i) * world2d::kControlDt_s, robot[i][0].get<double>(), robot[i][1].get<double>(),
                       yaw[i].get<double>()});
  }
  const auto& human = e.at("human");
  // The human is listed at every step it was present; it is present at all
  // steps or at none (modes 1-3, 5 or mode 4). The final pose repeats the last.
  if (human.size() + 1 == robot.size()) {
    for (const auto& h : human) r.human.push_back({true, h[0].get<double>(), h[1].get<double>()});
    r.human.push_back(r.human.back());
  }
  r.outcome = metrics::outcome_from_string(e.at("outcome").get<std::string>());
  const std::string with = e.at("collided_with").get<std::string>();
  if (r.outcome == metrics::Outcome::collision) {
    r.collided_with = with == "human" ? metrics::CollisionWith::human
                      : with == "furniture" ? metrics::CollisionWith::furniture
                                            : metrics::CollisionWith::wall;
  }
  r.goal_x_m = e.at("goal")[0].get<double>();
  r.goal_y_m = e.at("goal")[1].get<double>();
  return r;
}

metrics::Curve robot_curve(const json& summary) {
  metrics::Curve a;
  for (const auto& pt : summary.at("robot")) a.push_back({pt[0].get<double>(), pt[1].get<double>()});
  return a;
}

DemonstrationScore score_against(const metrics::Curve& robot, const metrics::Curve& drawn) {
  DemonstrationScore s;
  s.deviation = metrics::deviation_aware_frechet(robot, drawn);
  const double full = metrics::frechet_distance(robot, drawn);
  s.discrete_frechet_m = metrics::discrete_frechet_distance(robot, drawn);
  // f(t*) <= F <= F_discrete hold exactly; min() only absorbs the last-bit
  // differences of three separate bisections, which the report checks.
  s.f_t_star_m = std::min(s.deviation.f_star_m, full);
  s.frechet_m = std::min(full, s.discrete_frechet_m);
  return s;
}

}  // namespace runner
