// The `sim` stage: episodes of one scene and human mode, with the scripted
// controller or (sim.controller = "td3") the datactl job's policy.
#include "sim.h"
#include "pipeline/pipeline.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include "common/hash.h"
#include "datactl.h"
#include "dataset.h"
#include "episode_logging.h"
#include "engine/graph.h"
#include "images.h"
#include "plan.h"
#include "world2d/scripted.h"
#include "job_names.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
constexpr int kDepthStripEpisodes = 3;  // PNG strips for the first episodes only
constexpr int kDepthStripFrames = 10;

raycast::CameraSpec camera_spec(const SimSpec& s) {
  raycast::CameraSpec c;
  c.hfov_deg = s.camera_hfov_deg;
  return c;
}

world2d::EpisodeSpec episode_spec(const SimSpec& s) {
  world2d::EpisodeSpec e;
  e.human_mode = world2d::HumanMode(s.human_mode);
  e.max_steps = s.max_steps;
  return e;
}

double path_length(const EpisodeRecord& r) {
  double len = 0;
  for (size_t i = 1; i < r.steps.size(); ++i) {
    len += std::hypot(r.steps[i].robot.x - r.steps[i - 1].robot.x, r.steps[i].robot.y - r.steps[i - 1].robot.y);
  }
  if (!r.steps.empty()) len += std::hypot(r.final_robot.x - r.steps.back().robot.x, r.final_robot.y - r.steps.back().robot.y);
  return len;
}

double min_human_distance(const EpisodeRecord& r) {
  double d = std::numeric_limits<double>::infinity();
  for (const auto& s : r.steps) {
    if (s.human_present) d = std::min(d, std::hypot(s.robot.x - s.human.x, s.robot.y - s.human.y));
  }
  return d;
}

Controller scripted_controller() {
  auto ctrl = std::make_shared<world2d::ScriptedController>();
  return [ctrl](const world2d::Episode& ep, const Observation&) { return ctrl->act(ep); };
}

Controller or_scripted(const Controller& controller) { return controller ? controller : scripted_controller(); }
}  // namespace

SimSpec sim_spec_from_params(const json& p, const fs::path& manifest_dir) {
  SimSpec s;
  s.scene = load_scene_ref(p.at("scene"), manifest_dir);
  s.seed = p.at("seed").get<uint64_t>();
  s.human_mode = p.at("human_mode").get<int>();
  s.episodes = p.at("episodes").get<int>();
  s.max_steps = p.at("max_steps").get<int>();
  s.camera_hfov_deg = p.at("camera_hfov_deg").get<double>();
  s.depth_every = p.at("depth_every").get<int>();
  s.dataset_every = p.value("dataset_every", 0);
  s.controller = p.value("controller", "scripted");
  return s;
}

uint64_t sim_episode_key(const SimSpec& spec, int k) {
  return common::stream_key(spec.seed, "sim/" + spec.scene.name + "/mode" + std::to_string(spec.human_mode),
                            uint64_t(k));
}

std::string describe(const EpisodeRecord& r) {
  char buf[256];
  const double t = double(r.steps.size()) * world2d::kControlDt_s;
  const double dh = min_human_distance(r);
  char human[32] = "no human";
  if (std::isfinite(dh)) std::snprintf(human, sizeof human, "%.2f m", dh);
  std::string outcome = outcome_name(r.outcome);
  if (r.outcome == world2d::Termination::collision) {
    outcome += std::string(" with ") + world2d::to_string(r.collided_with.kind);
    if (!r.collided_with.furniture_name.empty()) outcome += " (" + r.collided_with.furniture_name + ")";
  }
  std::snprintf(buf, sizeof buf, "episode %d: %s after %zu steps (%.1f s), path %.2f m, min distance to human %s, return %.2f",
                r.index, outcome.c_str(), r.steps.size(), t, path_length(r), human, r.return_sum);
  return buf;
}

namespace {

// Step `step` of episode k as a dataset.bin frame.
DatasetFrame dataset_frame(int k, int step, const StepRecord& s, const Observation& obs) {
  DatasetFrame f;
  f.episode = uint32_t(k);
  f.step = uint32_t(step);
  f.k_H = float(s.detection.k_H);
  f.d_H_m = float(s.detection.d_H_m);
  f.delta_alpha_H_rad = float(s.detection.delta_alpha_H_rad);
  const auto [a0, a1] = to_normalized(s.action);
  f.a0 = float(a0);
  f.a1 = float(a1);
  f.depth_mm = depth_to_mm(obs.depth_m);
  return f;
}

// An episode on trajectories.svg: the robot's path, and the human's
// (human mode 3 stands: its one position).
TrajectoryPlot trajectory_plot(const EpisodeRecord& r, int human_mode) {
  TrajectoryPlot p;
  for (const auto& s : r.steps) {
    p.robot.push_back({s.robot.x, s.robot.y});
    p.human_in_view.push_back(s.detection.k_H == 1);
    if (s.human_present && human_mode != 3) p.human.push_back(s.human);
  }
  p.robot.push_back({r.final_robot.x, r.final_robot.y});
  p.human_in_view.push_back(false);
  if (human_mode == 3 && !r.steps.empty()) p.human.push_back(r.steps.front().human);
  p.start = {r.start.x, r.start.y};
  p.goal = r.goal;
  p.label = std::to_string(r.index);
  return p;
}

}  // namespace

EpisodeRecord simulate_one(const SimSpec& spec, int k, const StepHook& hook, const Controller& controller) {
  world2d::Episode episode;
  raycast::DepthCamera camera(spec.scene, camera_spec(spec));
  return rollout(episode, camera, spec.scene, k, sim_episode_key(spec, k), episode_spec(spec), or_scripted(controller),
                 hook);
}

std::vector<EpisodeRecord> simulate(const SimSpec& spec, const fs::path& out_dir, const json& job,
                                    Progress* progress, std::FILE* lines, const Controller& controller) {
  fs::create_directories(out_dir);
  world2d::Episode episode;
  raycast::DepthCamera camera(spec.scene, camera_spec(spec));
  EpisodeLogger logger(out_dir / "episodes.mcap", job, spec.controller);
  if (progress) progress->start("episodes", spec.episodes);

  std::vector<EpisodeRecord> records;
  Dataset dataset;
  dataset.width = uint32_t(camera.spec().width);
  dataset.height = uint32_t(camera.spec().height);
  std::string csv =
      "episode,rng_key,human_mode,start_x,start_y,start_yaw,goal_x,goal_y,outcome,collided_with,steps,time_s,"
      "path_length_m,min_human_distance_m,return\n";
  for (int k = 0; k < spec.episodes; ++k) {
    std::vector<std::vector<float>> strip;
    EpisodeRecord r = rollout(
        episode, camera, spec.scene, k, sim_episode_key(spec, k), episode_spec(spec), or_scripted(controller),
        [&](const StepRecord& s, const Observation& obs) {
          const int step = int(std::lround(s.t_s / world2d::kControlDt_s));
          logger.step(s, obs, spec.depth_every > 0 && step % spec.depth_every == 0);
          if (spec.dataset_every > 0 && step % spec.dataset_every == 0) {
            dataset.frames.push_back(dataset_frame(k, step, s, obs));
          }
          if (k < kDepthStripEpisodes && step % 10 == 0 && int(strip.size()) < kDepthStripFrames) {
            strip.push_back(obs.depth_m);
          }
        },
        [&](const EpisodeRecord& head) { logger.begin(head, spec.scene, "sim"); });
    logger.end(r);
    if (lines) std::fprintf(lines, "%s\n", describe(r).c_str());
    char row[512];
    const double dh = min_human_distance(r);
    std::snprintf(row, sizeof row, "%d,%s,%d,%.6f,%.6f,%.6f,%.6f,%.6f,%s,%s,%zu,%.1f,%.6f,%s,%.6f\n", k,
                  common::to_hex(r.rng_key).c_str(), spec.human_mode, r.start.x, r.start.y, r.start.yaw, r.goal.x,
                  r.goal.y, outcome_name(r.outcome), world2d::to_string(r.collided_with.kind), r.steps.size(),
                  double(r.steps.size()) * world2d::kControlDt_s, path_length(r),
                  std::isfinite(dh) ? std::to_string(dh).c_str() : "", r.return_sum);
    csv += row;
    if (!strip.empty()) {
      const auto& cs = camera.spec();
      write_file_atomic(out_dir / ("depth_episode_" + std::to_string(k) + ".png"),
                        encode_png(depth_mosaic(strip, cs.width, cs.height, float(cs.max_range_m), 5)));
    }
    records.push_back(std::move(r));
    if (progress) progress->update(k + 1);
  }
  logger.close();
  write_file_atomic(out_dir / "episodes.csv", csv);
  if (spec.dataset_every > 0) write_dataset(out_dir / "dataset.bin", dataset);

  std::vector<TrajectoryPlot> plots;
  for (const auto& r : records) plots.push_back(trajectory_plot(r, spec.human_mode));
  const std::string title = spec.scene.name + ", human mode " + std::to_string(spec.human_mode) + " (" +
                            world2d::to_string(world2d::HumanMode(spec.human_mode)) + "), " +
                            std::to_string(spec.episodes) + " episodes, seed " + std::to_string(spec.seed);
  write_file_atomic(out_dir / "trajectories.svg", floorplan_svg(spec.scene, plots, title));
  if (progress) progress->finish();
  return records;
}

void run_sim_stage(StageContext& ctx) {
  const SimSpec spec = sim_spec_from_params(ctx.job.params, ctx.manifest_dir);
  const nlohmann::json job = {{"stage", ctx.job.stage}, {"name", ctx.job.name}, {"key", ctx.job.key},
                              {"params", ctx.job.params}};
  if (spec.controller == "td3") {
    const TrainedDatactl datactl = load_datactl(ctx.input_of("datactl"), ctx.manifest_dir);
    simulate(spec, ctx.out_dir, job, &ctx.progress, stdout, datactl_controller(*datactl.agent, datactl.spec));
  } else {
    simulate(spec, ctx.out_dir, job, &ctx.progress, stdout);
  }
}

void run_scripted_episodes(const ScriptedEpisodes& e) {
  SimSpec spec;
  spec.scene = world2d::load_scene(e.scene_file.string());
  spec.seed = e.seed;
  spec.human_mode = e.human_mode;
  spec.episodes = e.episodes;
  spec.camera_hfov_deg = e.camera_hfov_deg;
  spec.depth_every = e.depth_every;
  // The same description a sim job would carry, so `runner replay` can rebuild it.
  nlohmann::json params = {{"seed", e.seed},
                           {"scene", {{"name", e.scene_name},
                                      {"file", fs::absolute(e.scene_file).lexically_normal().string()},
                                      {"sha256", sha256_file(e.scene_file)}}},
                           {"human_mode", e.human_mode},
                           {"episodes", e.episodes},
                           {"max_steps", spec.max_steps},
                           {"camera_hfov_deg", e.camera_hfov_deg},
                           {"depth_every", e.depth_every}};
  nlohmann::json job = {{"stage", "sim"}, {"name", "runner sim"}, {"key", ""}, {"params", params}};
  simulate(spec, e.out_dir, job, nullptr, stdout);
}

namespace {

const settings::Fields<SimSettings>& sim_fields() {
  using settings::field;
  using S = SimSettings;
  static const settings::Fields<S> f = {
      field("episodes", &S::episodes, "episodes per scene and human mode with the sim controller (0: no sim stage)",
            0, 100000),
      field("controller", &S::controller,
            "who drives the sim episodes: scripted (A* and pure pursuit) or td3 (the datactl job's policy, paper III-B)")
          .one_of({"scripted", "td3"}),
      field("human_modes", &S::human_modes, "human behaviour modes (paper IV-C: 1-4)", 1, 4),
      field("max_steps", &S::max_steps, "N_ep, steps per episode at most", 1, 100000),
      field("camera_hfov_deg", &S::camera_hfov_deg, "horizontal field of view of the depth camera", 30.0, 170.0),
      field("depth_every", &S::depth_every, "log every k-th depth frame in the job's MCAP (0: none)", 0, 1000),
      field("dataset_every", &S::dataset_every,
            "keep every k-th step's frame in the job's dataset.bin (0: no dataset)", 0, 1000),
  };
  return f;
}

}  // namespace

void sim_keys(Schema& schema) { settings::append_keys(schema, "sim", sim_fields()); }
void read_sim_settings(const Manifest& m, SimSettings& s) { settings::read(m, "sim", sim_fields(), s); }

// One job per scene and human mode, for every data source.
void plan_sim(Planner& p, const DataSource& source) {
  const SimSettings& sim = p.s.sim;
  const double fov = source.fov;
  std::vector<std::string>& sim_jobs = p.sim_jobs[source];
  if (sim.episodes == 0) return;
  std::string folder = "sim/" + (fov == p.sim_fov ? "" : job_names::fov_tag(fov) + "/");
  if (!source.scene_set.empty()) folder += job_names::scene_set_tag(source.scene_set) + "/";
  for (const json& scene : p.scene_refs_of(source)) {
    for (int mode : sim.human_modes) {
      Job job;
      job.stage = "sim";
      job.name = folder + scene.at("name").get<std::string>() + "/mode" + std::to_string(mode);
      job.params = {{"seed", p.seed},
                    {"scene", scene},
                    {"human_mode", mode},
                    {"episodes", sim.episodes},
                    {"max_steps", sim.max_steps},
                    {"camera_hfov_deg", fov},
                    {"depth_every", sim.depth_every},
                    {"dataset_every", sim.dataset_every}};
      if (p.datactl_jobs.count(source)) {
        job.params["controller"] = "td3";  // only then: scripted jobs keep their keys
        job.inputs = {p.datactl_jobs.at(source)};
      }
      sim_jobs.push_back(p.g.add(std::move(job)).name);
    }
  }
}

}  // namespace runner
