#include "pipeline/replay.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "common/hash.h"
#include "datactl.h"
#include "episode_logging.h"
#include "engine/graph.h"
#include "logs/mcap.h"
#include "demos/demos.h"
#include "nav.h"
#include "plan.h"
#include "sim.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// What the log says about one step.
struct LoggedStep {
  std::optional<std::string> observation;
  std::optional<std::pair<double, double>> robot, human, action;
  std::optional<double> reward;
};

json parse(const logs::Message& m) { return json::parse(m.data.begin(), m.data.end()); }

// The job file of a log inside a run folder: RUN/artifacts/STAGE/KEY16/x.mcap
// -> RUN/jobs/KEY16.json (it holds the manifest folder and the input paths).
json find_job_file(const fs::path& log, const json& job) {
  const fs::path artifact = fs::absolute(log).parent_path();
  const fs::path job_file = artifact.parent_path().parent_path().parent_path() / "jobs" /
                            (artifact.filename().string() + ".json");
  if (fs::is_regular_file(job_file)) {
    json spec = json::parse(read_file(job_file));
    if (spec.value("key", "") == job.value("key", "")) return spec;
  }
  return json();
}

std::string pair_text(const std::pair<double, double>& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.17g, %.17g)", p.first, p.second);
  return buf;
}

}  // namespace

ReplayResult replay_episode(const fs::path& log, int episode, const fs::path& manifest_dir_in,
                            const fs::path& detail_log) {
  const logs::Reader reader(log);
  const logs::ReadResult all = reader.read(logs::ReadMode::indexed);
  json job;
  for (const auto& a : all.attachments) {
    if (a.name == "job.json") job = json::parse(a.data.begin(), a.data.end());
  }
  if (job.is_null()) throw std::runtime_error(log.string() + ": no job.json attachment: not a runner job log");
  const std::string stage = job.at("stage").get<std::string>();

  // The episode's time window: from its start message to the next one.
  std::map<uint16_t, std::string> topic;
  for (const auto& [id, ch] : all.channels) topic[id] = ch.topic;
  uint64_t t0 = UINT64_MAX, t1 = UINT64_MAX;
  int episodes_in_log = 0;
  if (episode < 0) {  // the last episode of the log
    for (const auto& m : all.messages) {
      if (topic[m.channel_id] == logs::episode::kEpisodeStart.topic) {
        episode = std::max(episode, parse(m).at("episode_index").get<int>());
      }
    }
  }
  for (const auto& m : all.messages) {
    if (topic[m.channel_id] != logs::episode::kEpisodeStart.topic) continue;
    const int k = parse(m).at("episode_index").get<int>();
    ++episodes_in_log;
    if (k == episode) t0 = m.log_time_ns;
    else if (k == episode + 1) t1 = m.log_time_ns;
  }
  if (t0 == UINT64_MAX) {
    throw std::runtime_error(log.string() + ": no episode " + std::to_string(episode) + " (the log has " +
                             std::to_string(episodes_in_log) + ")");
  }
  std::map<int, LoggedStep> logged;
  for (const auto& m : all.messages) {
    if (m.log_time_ns < t0 || m.log_time_ns >= t1) continue;
    const std::string& t = topic[m.channel_id];
    if (t == logs::episode::kObservationHash.topic) {
      const json j = parse(m);
      logged[j.at("step").get<int>()].observation = j.at("xxh64").get<std::string>();
    } else if (t == logs::episode::kAction.topic) {
      const json j = parse(m);
      logged[j.at("step").get<int>()].action = {j.at("v_mps").get<double>(), j.at("omega_radps").get<double>()};
    } else if (t == logs::episode::kReward.topic) {
      const json j = parse(m);
      logged[j.at("step").get<int>()].reward = j.at("reward").get<double>();
    }
  }
  // Poses carry no step number: their times do (step k at t0 + k dt + 1 ns).
  for (const auto& m : all.messages) {
    if (m.log_time_ns < t0 || m.log_time_ns >= t1) continue;
    const std::string& t = topic[m.channel_id];
    const bool robot = t == logs::episode::kRobotTf.topic, human = t == logs::episode::kHumanTf.topic;
    if (!robot && !human) continue;
    const json j = parse(m);
    const int k = int(std::llround(double(m.log_time_ns - t0 - 1) * 1e-9 / world2d::kControlDt_s));
    const std::pair<double, double> xy{j.at("translation").at("x").get<double>(),
                                       j.at("translation").at("y").get<double>()};
    (robot ? logged[k].robot : logged[k].human) = xy;
  }

  const json job_file = find_job_file(log, job);
  const fs::path manifest_dir = !manifest_dir_in.empty()   ? manifest_dir_in
                                : job_file.is_null() ? fs::current_path()
                                                     : fs::path(job_file.at("manifest_dir").get<std::string>());
  auto input_dir = [&](const std::string& stage_name) -> fs::path {
    if (job_file.is_null()) {
      throw std::runtime_error(log.string() + ": replaying a " + stage + " episode needs the job's inputs; keep the "
                               "log inside its run folder");
    }
    for (const auto& [name, dir] : job_file.at("input_dirs").items()) {
      if (name == stage_name || name.rfind(stage_name + "/", 0) == 0) return dir.get<std::string>();
    }
    throw std::runtime_error(log.string() + ": the job has no " + stage_name + " input");
  };

  ReplayResult result;
  result.episode = episode;
  std::vector<std::pair<StepRecord, Observation>> replayed;
  const StepHook keep = [&](const StepRecord& s, const Observation& obs) { replayed.emplace_back(s, obs); };
  EpisodeRecord rec;
  const world2d::Scene* scene = nullptr;
  std::unique_ptr<SimSpec> sim;
  std::unique_ptr<TrainSpec> train;
  std::unique_ptr<EvalSpec> eval;
  std::unique_ptr<world2d::Scene> owned_scene;
  if (stage == "sim") {
    sim = std::make_unique<SimSpec>(sim_spec_from_params(job.at("params"), manifest_dir));
    if (sim->controller == "td3") {
      const TrainedDatactl datactl = load_datactl(input_dir("datactl"), manifest_dir);
      rec = simulate_one(*sim, episode, keep, datactl_controller(*datactl.agent, datactl.spec));
    } else {
      rec = simulate_one(*sim, episode, keep);
    }
    scene = &sim->scene;
  } else if (stage == "train" || stage == "datactl") {
    // The policy changed while it trained: drive with the logged actions and
    // check that the world, the camera and the detection reproduce.
    train = std::make_unique<TrainSpec>(stage == "train"
                                            ? train_spec_from_params(job.at("params"), manifest_dir)
                                            : datactl_spec_from_params(job.at("params"), manifest_dir).train);
    const PlannedEpisode pe = train_episode(*train, episode);
    scene = &train->nav.scenes[size_t(pe.scene)];
    world2d::Episode ep;
    raycast::DepthCamera camera(*scene, camera_spec(train->nav));
    int k = 0;
    const Controller logged_actions = [&](const world2d::Episode&, const Observation&) {
      auto it = logged.find(k++);
      if (it == logged.end() || !it->second.action) return world2d::Action{};
      return world2d::Action{it->second.action->first, it->second.action->second};
    };
    rec = rollout(ep, camera, *scene, episode, pe.key, train_episode_spec(*train, pe), logged_actions, keep);
  } else if (stage == "demos") {
    // A demonstration replays its own analytic commands.
    const json& files = job.at("params").at("files");
    if (episode >= int(files.size())) throw std::runtime_error(log.string() + ": no demonstration " + std::to_string(episode));
    const fs::path file = manifest_dir / files[size_t(episode)].at("file").get<std::string>();
    const demos::Demonstration demo = demos::load_demonstration(file.string());
    owned_scene = std::make_unique<world2d::Scene>(load_scene_ref(files[size_t(episode)].at("scene"), manifest_dir));
    scene = owned_scene.get();
    const demos::DrivenDemonstration driven = demos::drive(demo, *scene);
    raycast::CameraSpec cs;
    cs.hfov_deg = job.at("params").at("camera_hfov_deg").get<double>();
    raycast::DepthCamera camera(*scene, cs);
    world2d::Episode ep;
    size_t k = 0;
    const Controller commands = [&](const world2d::Episode&, const Observation&) { return driven.steps.at(k++).command; };
    rec = rollout(ep, camera, *scene, episode, demonstration_key(file),
                  demonstration_episode_spec(demo, job.at("params")), commands, keep);
  } else if (stage == "eval") {
    eval = std::make_unique<EvalSpec>(eval_spec_from_params(job.at("params"), manifest_dir));
    PlannedEpisode pe;
    const world2d::EpisodeSpec ep_spec = eval_episode_spec(*eval, episode, pe);
    scene = &eval->nav.scenes[size_t(pe.scene)];
    const fs::path vae_dir = input_dir("vae"), train_dir = input_dir("train");
    auto vae = load_vae(vae_dir);
    const auto agent = load_agent(train_dir, manifest_dir);
    world2d::Episode ep;
    raycast::DepthCamera camera(*scene, camera_spec(eval->nav));
    const auto predictor = eval->nav.state.predicted_pose ? load_predictor(input_dir("predictor")) : nullptr;
    rec = rollout(ep, camera, *scene, episode, pe.key, ep_spec,
                  policy_controller(*agent, *vae, eval->nav.state, predictor.get()), keep);
  } else {
    throw std::runtime_error(log.string() + ": replay of stage '" + stage + "' is not supported");
  }
  if (!detail_log.empty()) {
    EpisodeLogger d(detail_log, job, "replay of " + log.filename().string());
    d.begin(rec, *scene, stage);
    for (const auto& [s, obs] : replayed) d.step(s, obs, true);
    d.end(rec);
    d.close();
  }

  if (replayed.size() != logged.size()) {
    result.first_differing_step = int(std::min(replayed.size(), logged.size()));
    result.field = "episode length";
    result.detail = "logged " + std::to_string(logged.size()) + " steps, replayed " + std::to_string(replayed.size());
  }
  for (size_t k = 0; k < replayed.size() && k < logged.size(); ++k) {
    const StepRecord& s = replayed[k].first;
    const LoggedStep& l = logged[int(k)];
    auto differ = [&](const std::string& field, const std::string& a, const std::string& b) {
      if (result.field.empty() || int(k) < result.first_differing_step) {
        result.first_differing_step = int(k);
        result.field = field;
        result.detail = "logged " + a + ", replayed " + b;
      }
      return true;
    };
    ++result.steps_compared;
    const std::string obs = common::to_hex(s.observation_hash);
    const std::pair<double, double> robot{s.robot.x, s.robot.y}, human{s.human.x, s.human.y},
        action{s.action.v_mps, s.action.omega_rps};
    if (l.observation != obs && differ("observation", l.observation.value_or("none"), obs)) break;
    if (l.robot != robot && differ("robot position", l.robot ? pair_text(*l.robot) : "none", pair_text(robot))) break;
    if (s.human_present && l.human != human &&
        differ("human position", l.human ? pair_text(*l.human) : "none", pair_text(human)))
      break;
    if (l.action != action && differ("action", l.action ? pair_text(*l.action) : "none", pair_text(action))) break;
    if (l.reward != s.reward &&
        differ("reward", l.reward ? std::to_string(*l.reward) : "none", std::to_string(s.reward)))
      break;
  }
  result.bit_exact = result.field.empty();
  return result;
}

}  // namespace runner
