#include "validation.h"

#include <chrono>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "common/rng.h"
#include "engine/graph.h"
#include "episode_logging.h"
#include "nav.h"

namespace runner {

ValidationSpec validation_from_params(const nlohmann::json& p) {
  ValidationSpec v;
  if (!p.contains("validation")) return v;
  const nlohmann::json& j = p.at("validation");
  v.every_steps = j.at("every_steps").get<int>();
  v.episodes = j.at("episodes").get<int>();
  v.per_demo = j.at("per_demo").get<int>();
  v.seed = j.at("seed").get<uint64_t>();
  v.keep_best = j.value("keep_best", false);
  return v;
}

double overall_success(const std::vector<logs::episode::ValidationPoint>& points) {
  double successes = 0, episodes = 0;
  for (const auto& p : points) {
    successes += p.success * double(p.episodes);
    episodes += double(p.episodes);
  }
  return episodes > 0 ? successes / episodes : 0.0;
}

namespace {

struct Tally {
  int episodes = 0, success = 0, collision = 0, timeout = 0;
  double speed_sum = 0, return_sum = 0;

  void add(const EpisodeRecord& r) {
    ++episodes;
    success += r.outcome == world2d::Termination::goal;
    collision += r.outcome == world2d::Termination::collision;
    timeout += r.outcome == world2d::Termination::timeout;
    double path_m = 0;
    for (size_t i = 0; i < r.steps.size(); ++i) {
      const world2d::Pose2& a = r.steps[i].robot;
      const world2d::Pose2& b = i + 1 < r.steps.size() ? r.steps[i + 1].robot : r.final_robot;
      path_m += std::hypot(b.x - a.x, b.y - a.y);
    }
    if (!r.steps.empty()) speed_sum += path_m / (double(r.steps.size()) * world2d::kControlDt_s);
    return_sum += r.return_sum;
  }

  logs::episode::ValidationPoint point(int step, int episode, const char* split,
                                       const learn::Td3UpdateStats& last) const {
    const double n = std::max(1, episodes);
    return {uint64_t(step), uint64_t(episode), split, uint64_t(episodes), success / n, collision / n, timeout / n,
            speed_sum / n, return_sum / n, last.critic_loss, last.actor_loss, last.bc_loss, last.q_mean};
  }
};

}  // namespace

std::vector<ValidationEpisode> validation_episodes(const TrainSpec& spec) {
  const ValidationSpec& v = spec.validation;
  std::vector<ValidationEpisode> out;
  for (size_t s = 0; s < spec.nav.scenes.size(); ++s) {
    for (int mode : v.human_modes) {
      const std::string purpose = "validation/" + spec.nav.scenes[s].name + "/mode" + std::to_string(mode);
      for (int i = 0; i < v.episodes; ++i) {
        PlannedEpisode pe;
        pe.scene = int(s);
        pe.human_mode = mode;
        pe.key = common::stream_key(v.seed, purpose, uint64_t(i));
        out.push_back({int(s), "random", i, pe.key, episode_spec(spec.nav, pe)});
      }
    }
  }
  // Always jittered: the evaluation's first scenario episode starts where the demonstration did.
  for (const ScenarioDemo& d : spec.replay_demos) {
    for (int j = 0; j < v.per_demo; ++j) {
      const uint64_t key = common::stream_key(v.seed, "validation-scenario/" + d.file, uint64_t(j));
      world2d::EpisodeSpec es = d.spec;
      es.start = jittered_start(spec.nav.scenes[size_t(d.scene)], *d.spec.start, key);
      out.push_back({d.scene, "scenario", j, key, es});
    }
  }
  return out;
}

std::vector<logs::episode::ValidationPoint> validate(const TrainSpec& spec,
                                                     const std::vector<std::unique_ptr<raycast::DepthCamera>>& cameras,
                                                     learn::Td3Agent& agent, const PolicyState& state_of, int step,
                                                     int episode, const learn::Td3UpdateStats& last,
                                                     EpisodeLogger& logger) {
  const auto began = std::chrono::steady_clock::now();
  const std::clock_t began_cpu = std::clock();
  world2d::Episode world;
  std::vector<float> action;
  const Controller policy = [&](const world2d::Episode& e, const Observation& obs) {
    const bool start = e.step_index() == 0;
    const world2d::Action previous = start ? world2d::Action{} : world2d::from_normalized(action[0], action[1]);
    action = agent.act(state_of(obs, previous, start), nullptr);
    return world2d::from_normalized(action[0], action[1]);
  };
  Tally random, scenario;
  for (const ValidationEpisode& ve : validation_episodes(spec)) {
    const world2d::Scene& scene = spec.nav.scenes[size_t(ve.scene)];
    const EpisodeRecord r = rollout(world, *cameras[size_t(ve.scene)], scene, ve.index, ve.key, ve.spec, policy);
    (ve.split == "random" ? random : scenario).add(r);
  }
  std::vector<logs::episode::ValidationPoint> points{random.point(step, episode, "random", last)};
  if (scenario.episodes > 0) points.push_back(scenario.point(step, episode, "scenario", last));
  for (const auto& p : points) logger.validation(p);
  // The job log's wall and CPU time of each validation, and the job's CPU time
  // so far: what validating costs against training (docs/diagnosis.md).
  const std::clock_t now_cpu = std::clock();
  std::printf("validation at step %d: %d episodes in %.1f s (%.1f s CPU; the job so far: %.1f s CPU)\n", step,
              random.episodes + scenario.episodes,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count(),
              double(now_cpu - began_cpu) / CLOCKS_PER_SEC, double(now_cpu) / CLOCKS_PER_SEC);
  return points;
}

std::string validation_header() {
  return "step,episode,split,episodes,success,collision,timeout,mean_speed_mps,mean_return,critic_loss,actor_loss,"
         "bc_loss,q_mean\n";
}

std::string validation_rows(const std::vector<logs::episode::ValidationPoint>& points) {
  std::string out;
  for (const auto& p : points) {
    char buf[320];
    std::snprintf(buf, sizeof buf, "%llu,%llu,%s,%llu,%.4f,%.4f,%.4f,%.4f,%.4f,%.6g,%.6g,%.6g,%.6g\n",
                  (unsigned long long)p.step, (unsigned long long)p.episode, p.split.c_str(),
                  (unsigned long long)p.episodes, p.success, p.collision, p.timeout, p.mean_speed_mps, p.mean_return,
                  p.critic_loss, p.actor_loss, p.bc_loss, p.q_mean);
    out += buf;
  }
  return out;
}

std::vector<logs::episode::ValidationPoint> read_validation_csv(const std::filesystem::path& path) {
  const std::string text = read_file(path);
  std::istringstream lines(text);
  std::string line;
  auto fail = [&](int at, const std::string& what) {
    throw std::runtime_error(path.string() + ":" + std::to_string(at) + ": " + what);
  };
  if (!std::getline(lines, line) || line + "\n" != validation_header()) fail(1, "not validation.csv's header");
  std::vector<logs::episode::ValidationPoint> out;
  for (int at = 2; std::getline(lines, line); ++at) {
    std::vector<std::string> f;
    std::istringstream cells(line);
    for (std::string c; std::getline(cells, c, ',');) f.push_back(c);
    if (f.size() != 13) fail(at, std::to_string(f.size()) + " fields, expected 13");
    auto number = [&](size_t i) {
      size_t used = 0;
      double v = 0;
      try {
        v = std::stod(f[i], &used);
      } catch (const std::exception&) {
      }
      if (used == 0 || used != f[i].size()) fail(at, "field " + std::to_string(i + 1) + " '" + f[i] + "' is not a number");
      return v;
    };
    if (f[2] != "random" && f[2] != "scenario") fail(at, "split '" + f[2] + "', expected random or scenario");
    out.push_back({uint64_t(number(0)), uint64_t(number(1)), f[2], uint64_t(number(3)), number(4), number(5),
                   number(6), number(7), number(8), number(9), number(10), number(11), number(12)});
  }
  return out;
}

}  // namespace runner
