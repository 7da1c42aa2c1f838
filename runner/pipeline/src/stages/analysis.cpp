// The `analysis` stage (paper Sec. V): from every evaluation job's episodes,
// the rates with Wilson intervals (Fig. 6), the deviation-aware Fréchet
// metric of every scenario episode against its demonstration (Fig. 7), the
// social metrics, the trajectories of every scenario and configuration
// (Fig. 5, 8) and the paper's qualitative claims checked against our figures.
// Writes the report's input files (experiments/report/README.md), except
// run.json, which `runner run` adds with the run's wall times.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

#include "demos/demos.h"
#include "world2d/world2d.h"
#include "engine/graph.h"
#include "metrics/frechet.h"
#include "metrics/social.h"
#include "plan.h"
#include "engine/stage.h"
#include "job_names.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Episode {
  std::string config;
  json data;  // one entry of an eval job's episodes.json
};

metrics::EpisodeRecord to_metrics(const json& e) {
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
  const std::string outcome = e.at("outcome").get<std::string>();
  r.outcome = outcome == "success" ? metrics::Outcome::success
              : outcome == "collision" ? metrics::Outcome::collision
                                       : metrics::Outcome::timeout;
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

json ci(const metrics::Rate& r) { return json::array({r.lo95, r.hi95}); }

json polygon(const world2d::Polygon& p) {
  json out = json::array();
  for (const auto& v : p) out.push_back({v.x, v.y});
  return out;
}

json curve_json(const std::vector<world2d::Vec2>& c) {
  json out = json::array();
  for (const auto& v : c) out.push_back({v.x, v.y});
  return out;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / double(v.size());
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

}  // namespace

void run_analysis_stage(StageContext& ctx) {
  std::vector<Episode> episodes;
  // Each scenario's demonstration (the first of its files) and scene, for Fréchet and the plots.
  struct ScenarioInfo {
    std::vector<world2d::Vec2> drawn, human;
    std::map<std::string, std::vector<world2d::Vec2>> drawn_by_file;
    json scene_ref;
  };
  std::map<std::string, ScenarioInfo> scenarios;
  std::vector<std::string> scenario_order;
  for (const auto& [name, dir] : ctx.inputs) {
    const json meta = json::parse(read_file(dir / "meta.json"));
    const json& p = meta.at("params");
    const std::string config = p.value("evaluated_as", p.at("controller").get<std::string>());
    for (const json& e : json::parse(read_file(dir / "episodes.json"))) episodes.push_back({config, e});
    if (!p.contains("scenario_demos")) continue;
    for (const json& d : p.at("scenario_demos")) {
      const std::string sc = d.at("scenario").get<std::string>();
      ScenarioInfo& info = scenarios[sc];
      const std::string file = d.at("file").get<std::string>();
      if (info.drawn_by_file.count(file)) continue;
      const demos::Demonstration demo = demos::load_demonstration((ctx.manifest_dir / file).string());
      info.drawn_by_file[file] = demo.path.sampled(0.05);
      if (info.drawn.empty()) {
        scenario_order.push_back(sc);
        info.drawn = info.drawn_by_file[file];
        if (demo.static_human) info.human = {*demo.static_human};
        if (demo.human) {
          for (const auto& tp : demo.human->sampled().points) info.human.push_back({tp.x, tp.y});
        }
        info.scene_ref = d.at("scene");
      }
    }
  }
  ctx.progress.start("episodes", int64_t(episodes.size()));

  // Rates and social metrics per (config, human mode, scene, scenario).
  struct Group {
    std::vector<metrics::EpisodeRecord> records;
  };
  std::map<std::tuple<std::string, int, std::string, std::string>, Group> groups;
  json frechet = json::array();
  std::map<std::string, std::vector<double>> f_star_by_config;
  std::map<std::pair<std::string, std::string>, std::vector<double>> t_star_by_config_scenario;
  for (size_t i = 0; i < episodes.size(); ++i) {
    const json& e = episodes[i].data;
    const std::string scenario = e.value("scenario", "");
    // A scenario episode's human does what the demonstration's did (standing
    // or walking): the paper's "demo behaviour", mode 5, in Fig. 6.
    const int mode = scenario.empty() ? e.at("human_mode").get<int>() : 5;
    groups[{episodes[i].config, mode, e.at("scene").get<std::string>(), scenario}]
        .records.push_back(to_metrics(e));
    if (!scenario.empty()) {
      metrics::Curve a, b;
      for (const auto& pt : e.at("robot")) a.push_back({pt[0].get<double>(), pt[1].get<double>()});
      for (const auto& v : scenarios.at(scenario).drawn_by_file.at(e.at("demonstration").get<std::string>())) {
        b.push_back({v.x, v.y});
      }
      const metrics::DeviationResult dev = metrics::deviation_aware_frechet(a, b);
      const double full = metrics::frechet_distance(a, b), discrete = metrics::discrete_frechet_distance(a, b);
      // f(t*) <= F <= F_discrete hold exactly; min() only absorbs the last-bit
      // differences of three separate bisections, which the report checks.
      frechet.push_back({{"scenario", scenario},
                         {"config", episodes[i].config},
                         {"episode", e.at("episode")},
                         {"t_star", dev.t_star},
                         {"f_t_star_m", std::min(dev.f_star_m, full)},
                         {"frechet_m", std::min(full, discrete)},
                         {"discrete_frechet_m", discrete},
                         {"direction", metrics::to_string(dev.direction)}});
      // The ablations ("NAME/ablation") are not configurations of their own.
      if (episodes[i].config.find('/') == std::string::npos) f_star_by_config[episodes[i].config].push_back(dev.f_star_m);
      t_star_by_config_scenario[{episodes[i].config, scenario}].push_back(dev.t_star);
    }
    ctx.progress.update(int64_t(i + 1));
  }

  json rates = json::array(), social = json::array();
  // Random episodes (human modes 1-4) and scenario episodes (the
  // demonstration's human, "demo behaviour"): (goals, total) per config.
  std::map<std::string, std::pair<size_t, size_t>> success_by_config, scenario_success_by_config;
  std::map<std::string, std::pair<size_t, size_t>> collision_by_config, human_collision_by_config;
  size_t collisions = 0, timeouts = 0;
  for (const auto& [key, group] : groups) {
    const auto& [config, mode, scene, scenario] = key;
    const metrics::EpisodeSummary s = metrics::summarize(group.records);
    const json scenario_json = scenario.empty() ? json(nullptr) : json(scenario);
    rates.push_back({{"config", config},
                     {"human_mode", mode},
                     {"scene", scene},
                     {"scenario", scenario_json},
                     {"episodes", s.episodes},
                     {"success", s.success.rate},
                     {"collision", s.collision.rate},
                     {"timeout", s.timeout.rate},
                     {"success_ci", ci(s.success)},
                     {"collision_ci", ci(s.collision)},
                     {"timeout_ci", ci(s.timeout)},
                     {"collisions_by_kind",
                      {{"wall", s.collision_wall.count},
                       {"furniture", s.collision_furniture.count},
                       {"human", s.collision_human.count}}}});
    auto stat_or_null = [](const metrics::Stat& st) { return st.n ? json(st.mean) : json(nullptr); };
    // Centre to centre, as the report's column is defined; the clearance (surface to surface) is that minus 0.43 m.
    std::vector<double> min_centre;
    for (size_t i = 0; i < group.records.size(); ++i) {
      const auto m = metrics::episode_metrics(group.records[i], i);
      if (m.min_centre_distance_m) min_centre.push_back(*m.min_centre_distance_m);
    }
    social.push_back({{"config", config},
                      {"scenario", scenario_json},
                      {"human_mode", mode},
                      {"episodes", s.episodes},
                      {"path_length_m", s.path_length_m.mean},
                      {"time_to_goal_s", stat_or_null(s.time_to_goal_s)},
                      {"min_human_distance_m", min_centre.empty() ? json(nullptr) : json(mean(min_centre))},
                      {"intimate_share", s.intimate_share.n ? s.intimate_share.mean : 0.0},
                      {"personal_share", s.personal_share.n ? s.personal_share.mean : 0.0},
                      {"path_irregularity", s.path_irregularity_rad_per_m.mean},
                      {"mean_jerk", s.mean_jerk_m_per_s3.n ? s.mean_jerk_m_per_s3.mean : 0.0}});
    // An init-capture, not [&]: C++20 lets a lambda capture a structured
    // binding, but clang 14 does not.
    auto add = [&s, &group_config = config](std::map<std::string, std::pair<size_t, size_t>>& to, size_t count) {
      to[group_config].first += count;
      to[group_config].second += s.episodes;
    };
    if (scenario.empty()) {
      add(success_by_config, s.success.count);
      add(collision_by_config, s.collision.count);
    } else {
      add(scenario_success_by_config, s.success.count);
      add(human_collision_by_config, s.collision_human.count);
    }
    collisions += s.collision.count;
    timeouts += s.timeout.count;
  }

  // Trajectories: every scenario and configuration.
  json plots = json::array();
  std::vector<std::string> configs;
  for (const auto& e : episodes) {
    if (std::find(configs.begin(), configs.end(), e.config) == configs.end()) configs.push_back(e.config);
  }
  for (const std::string& sc : scenario_order) {
    const ScenarioInfo& info = scenarios.at(sc);
    const world2d::Scene scene = load_scene_ref(info.scene_ref, ctx.manifest_dir);
    json walls = json::array(), furniture = json::array(), rooms = json::array();
    for (const auto& w : scene.walls) walls.push_back({{"polygon", polygon(w.footprint)}});
    for (const auto& f : scene.furniture) furniture.push_back({{"name", f.name}, {"polygon", polygon(f.footprint)}});
    for (const auto& r : scene.rooms) rooms.push_back({{"name", r.name}, {"polygon", polygon(r.area)}});
    for (const std::string& config : configs) {
      // The furniture ablations (config "NAME/no_furniture") ran without it.
      const bool furnished = config.find("no_furniture") == std::string::npos;
      // Without the human, or with one walking on A* instead (drawn from the
      // episodes), the demonstration's human was not there.
      const bool demo_human = config.find("/no_human") == std::string::npos &&
                              config.find("/opposite_human") == std::string::npos;
      json eps = json::array();
      for (const auto& e : episodes) {
        if (e.config != config || e.data.value("scenario", "") != sc) continue;
        const std::string outcome = e.data.at("outcome").get<std::string>();
        eps.push_back({{"robot", e.data.at("robot")},
                       {"human", e.data.at("human")},
                       {"human_in_view", e.data.at("human_in_view")},
                       {"start", {e.data.at("start")[0], e.data.at("start")[1]}},
                       {"goal", e.data.at("goal")},
                       {"outcome", outcome == "success" ? "goal" : outcome}});
      }
      if (eps.empty()) continue;
      plots.push_back({{"scenario", sc},
                       {"title", sc},
                       {"config", config},
                       {"scene",
                        {{"name", scene.name},
                         {"walls", walls},
                         {"furniture", furnished ? furniture : json::array()},
                         {"rooms", rooms}}},
                       {"demonstration", curve_json(info.drawn)},
                       {"human_demo", demo_human ? curve_json(info.human) : json::array()},
                       {"episodes", eps}});
    }
  }

  // The paper's qualitative claims (Sec. V), checked where we have the data.
  json claims = json::array();
  auto success = [&](const std::string& c) -> std::optional<double> {
    auto it = success_by_config.find(c);
    if (it == success_by_config.end() || it->second.second == 0) return std::nullopt;
    return double(it->second.first) / double(it->second.second);
  };
  auto claim = [&](const std::string& text, const std::string& paper, const std::string& ours, json holds) {
    claims.push_back({{"claim", text}, {"paper", paper}, {"ours", ours}, {"holds", holds}});
  };
  {
    std::string ours, best_config;
    double best = -1;
    for (const auto& [c, n] : success_by_config) {
      const double s = double(n.first) / double(std::max<size_t>(1, n.second));
      ours += (ours.empty() ? "" : ", ") + c + " " + fmt(s);
      if (s > best) best = s, best_config = c;
    }
    claim("The highest success rate belongs to a demonstration-aware VAE controller (VAE-HA, -HU or -NG)",
          "the demonstration-aware VAE architectures (VAE-HA, -HU, -NG) are most capable of avoiding collisions "
          "[Fig. 6: they have the highest success rates]",
          ours.empty() ? "no random-mode episodes" : "success rate (random human modes): " + ours,
          // A tie at zero (no controller reached the goal) is no evidence for the claim.
          ours.empty() ? json(nullptr)
                       : json(best > 0 && (best_config == "VAE-HA" || best_config == "VAE-HU" || best_config == "VAE-NG")));
    const auto nd = success("VAE-ND");
    std::optional<double> demo_min;
    for (const char* c : {"VAE-HA", "VAE-HU", "VAE-NG"}) {
      if (auto s = success(c)) demo_min = demo_min ? std::min(*demo_min, *s) : *s;
    }
    claim("VAE-ND succeeds less often than the demonstration-based VAE controllers",
          "both the VAE-ND without demonstration access and the LSTM-HP controller perform worse",
          nd && demo_min ? "VAE-ND " + fmt(*nd) + " vs the lowest of VAE-HA/HU/NG " + fmt(*demo_min)
                         : "not evaluated",
          nd && demo_min ? json(*nd < *demo_min) : json(nullptr));
  }
  {
    std::string ours, best_config, worst_config;
    double best = 1e9, worst = -1;
    for (const auto& [c, v] : f_star_by_config) {
      const double m = mean(v);
      ours += (ours.empty() ? "" : ", ") + c + " " + fmt(m) + " m";
      if (m < best) best = m, best_config = c;
      if (m > worst) worst = m, worst_config = c;
    }
    const bool have = !f_star_by_config.empty();
    claim("VAE-HA has the smallest deviation-aware Fréchet distance f(t*)",
          "over all four navigation scenarios, VAE-HA exhibits the smallest deviation-aware Fréchet distance",
          have ? "mean f(t*): " + ours : "no scenario episodes", have && f_star_by_config.count("VAE-HA")
                                                                     ? json(best_config == "VAE-HA")
                                                                     : json(nullptr));
    claim("VAE-ND reflects the preference worst (largest f(t*))",
          "the worst preference-reflection can be assigned to the plain TD3 architecture VAE-ND",
          have ? "largest mean f(t*): " + worst_config : "no scenario episodes",
          have && f_star_by_config.count("VAE-ND") ? json(worst_config == "VAE-ND") : json(nullptr));
  }
  {
    std::vector<double> followed;
    for (const char* sc : {"couch_static", "desk_static", "armchair_encounter"}) {
      auto it = t_star_by_config_scenario.find({"VAE-HA", sc});
      if (it != t_star_by_config_scenario.end()) followed.insert(followed.end(), it->second.begin(), it->second.end());
    }
    std::sort(followed.begin(), followed.end());
    const bool have = !followed.empty();
    const double median = have ? followed[followed.size() / 2] : 0;
    claim("t* is near 100 % where the robot follows the demonstration (scenarios 1-3, VAE-HA)",
          "the majority of navigation scenarios in Fig. 8.1-3 fully follow the demonstration, t* close to 100 %",
          have ? "median t* " + fmt(median) + " over " + std::to_string(followed.size()) + " episodes" : "not evaluated",
          have ? json(median >= 0.9) : json(nullptr));
  }
  claim("Collisions are more frequent than timeouts", "generally, we observe more collision than timeout events",
        std::to_string(collisions) + " collisions, " + std::to_string(timeouts) + " timeouts",
        collisions + timeouts ? json(collisions > timeouts) : json(nullptr));
  auto rate_of = [](const std::map<std::string, std::pair<size_t, size_t>>& by, const std::string& c)
      -> std::optional<metrics::Rate> {
    auto it = by.find(c);
    if (it == by.end() || it->second.second == 0) return std::nullopt;
    return metrics::wilson_rate(it->second.first, it->second.second);
  };
  auto with_ci = [](const metrics::Rate& r) {
    return fmt(r.rate) + " [" + fmt(r.lo95) + ", " + fmt(r.hi95) + "] of " + std::to_string(r.total);
  };
  {
    std::string ours, lowest;
    double low = 2.0;
    for (const auto& [c, n] : collision_by_config) {
      const double r = double(n.first) / double(std::max<size_t>(1, n.second));
      ours += (ours.empty() ? "" : ", ") + c + " " + fmt(r);
      if (r < low) low = r, lowest = c;
    }
    claim("The lowest collision rate belongs to a demonstration-aware VAE controller (VAE-HA, -HU or -NG)",
          "we determine the demonstration-aware VAE architectures (VAE-HA, -HU, -NG) most capable of avoiding "
          "collisions with scene objects and the dynamic user",
          ours.empty() ? "no random-mode episodes" : "collision rate (random human modes): " + ours,
          ours.empty() ? json(nullptr) : json(lowest == "VAE-HA" || lowest == "VAE-HU" || lowest == "VAE-NG"));
  }
  {
    const auto random = rate_of(success_by_config, "VAE-HA"), demo = rate_of(scenario_success_by_config, "VAE-HA");
    claim("Demonstration-behaviour humans (mode 5) give the best success",
          "as expected the demonstration-related mode 5 perform best",
          random && demo ? "VAE-HA success: demo behaviour " + with_ci(*demo) + ", random behaviour " + with_ci(*random)
                         : "not evaluated (VAE-HA needs random and scenario episodes)",
          random && demo ? json(demo->rate > random->rate) : json(nullptr));
  }
  {
    const auto wide = rate_of(collision_by_config, "VAE-FOV-120"), base = rate_of(collision_by_config, "VAE-HA");
    claim("The wider field of view (VAE-FOV-120) does not improve collision avoidance",
          "increasing the field of view does not lead to better collision avoidance",
          wide && base ? "collision rate: VAE-FOV-120 " + with_ci(*wide) + ", VAE-HA " + with_ci(*base)
                       : "not evaluated",
          // "Does not improve": its collision rate is not clearly below VAE-HA's (intervals overlap or above).
          wide && base ? json(wide->hi95 >= base->lo95) : json(nullptr));
  }
  {
    const auto lstm = success("LSTM-HP");
    std::optional<double> demo_min;
    for (const char* c : {"VAE-HA", "VAE-HU", "VAE-NG"}) {
      if (auto s = success(c)) demo_min = demo_min ? std::min(*demo_min, *s) : *s;
    }
    claim("LSTM-HP succeeds less often than the demonstration-based VAE controllers",
          "both the VAE-ND without demonstration access and the LSTM-HP controller perform worse",
          lstm && demo_min ? "LSTM-HP " + fmt(*lstm) + " vs the lowest of VAE-HA/HU/NG " + fmt(*demo_min)
                           : "not evaluated",
          lstm && demo_min ? json(*lstm < *demo_min) : json(nullptr));
  }
  {
    const auto ng = rate_of(success_by_config, "VAE-NG"), ha = rate_of(success_by_config, "VAE-HA");
    claim("Removing d_G (VAE-NG) does not deteriorate the performance",
          "removing the goal distance (VAE-NG) interestingly does not deteriorate the performance",
          ng && ha ? "success: VAE-NG " + with_ci(*ng) + ", VAE-HA " + with_ci(*ha) : "not evaluated",
          // Not clearly worse: VAE-NG's interval reaches VAE-HA's.
          ng && ha ? json(ng->hi95 >= ha->lo95) : json(nullptr));
  }
  {
    const auto opposite = rate_of(human_collision_by_config, "VAE-HA/opposite_human");
    const auto passed = rate_of(scenario_success_by_config, "VAE-HA/opposite_human");
    // Giving way means meeting the human and still reaching the goal, not
    // crashing elsewhere before the two meet.
    claim("With the human walking towards it on A*, the robot mostly gives way (Fig. 8 D)",
          "in most cases, the robot intuitively gives way to the approaching human",
          opposite ? "VAE-HA collisions with the human " + with_ci(*opposite) + "; reached the goal " + with_ci(*passed)
                   : "not evaluated",
          opposite ? json(opposite->rate < 0.5 && passed->rate >= 0.5) : json(nullptr));
  }

  write_file_atomic(ctx.out_dir / "rates.json", rates.dump(1) + "\n");
  write_file_atomic(ctx.out_dir / "frechet.json", frechet.dump(1) + "\n");
  write_file_atomic(ctx.out_dir / "social.json", social.dump(1) + "\n");
  write_file_atomic(ctx.out_dir / "trajectories.json", json{{"scenarios", plots}}.dump() + "\n");
  write_file_atomic(ctx.out_dir / "claims.json", claims.dump(1) + "\n");
  std::printf("analysis: %zu episodes, %zu rate rows, %zu Fréchet rows, %zu trajectory plots\n", episodes.size(),
              rates.size(), frechet.size(), plots.size());
  ctx.progress.finish();
}

// The analysis reads every evaluation.
void plan_analysis(Planner& p) {
  std::vector<std::string> evals;
  for (const Job& j : p.g.jobs()) {
    if (j.stage == "eval") evals.push_back(j.name);
  }
  if (evals.empty()) return;
  Job job;
  job.stage = "analysis";
  job.name = "analysis";
  job.params = {{"frechet", "continuous"}};
  job.inputs = evals;
  p.g.add(std::move(job));
}

}  // namespace runner
