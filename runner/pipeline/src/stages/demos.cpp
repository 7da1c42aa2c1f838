// The `demos` stage: the demonstration buffer (paper Sec. III-A, IV-B). Each
// demonstration is driven with its analytic commands, checked (a colliding or
// off-path one fails the job, naming the file and the time), and replayed
// through the perception pipeline so that its (s, a, r, s') carry the
// controller's state; rewards are the demonstration ones (goal +c, +c/100 per
// state). Outputs: demos.bin (transitions), demos.csv, episodes.mcap.
#include <cstdio>

#include "common/binary.h"
#include "common/hash.h"
#include "demos/demos.h"
#include "episode_logging.h"
#include "engine/graph.h"
#include "nav.h"
#include "plan.h"
#include "job_names.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
constexpr std::string_view kMagic = "PNDEMO01";
}  // namespace

world2d::EpisodeSpec demonstration_episode_spec(const demos::Demonstration& demo, const json& params) {
  world2d::EpisodeSpec spec = demos::episode_spec(demo, params.at("max_steps").get<int>());
  spec.reward = reward_from_params(params.at("reward"));
  return spec;
}

uint64_t demonstration_key(const fs::path& file) {
  return common::stream_key(0, "demonstration", common::xxh64(file.filename().string()));
}

// magic "PNDEMO01", u32 state size, u64 count, then f32 states, actions,
// rewards, next states and u8 dones, each array whole.
void write_demo_buffer(const fs::path& path, const DemoBuffer& b) {
  common::BinaryWriter w;
  w.put_bytes(kMagic);
  w.put(uint32_t(b.state_dim)).put(uint64_t(b.rewards.size()));
  w.put_array(b.states).put_array(b.actions).put_array(b.rewards).put_array(b.next_states).put_array(b.dones);
  write_file_atomic(path, w.take());
}

DemoBuffer read_demo_buffer(const fs::path& path) {
  const std::string s = read_file(path);
  common::BinaryReader r(s, path.string());
  r.expect_magic(kMagic, "a demonstration buffer (magic PNDEMO01)");
  DemoBuffer b;
  const uint32_t dim = r.get<uint32_t>("state size");
  const uint64_t n = r.get<uint64_t>("transition count");
  if (dim == 0 || dim > 4096) r.fail("state size " + std::to_string(dim) + " at byte offset 8 is not in [1, 4096]");
  const size_t transition_bytes = size_t(dim) * 2 * sizeof(float) + 3 * sizeof(float) + 1;
  if (n > r.remaining() / transition_bytes) r.too_many(n, transition_bytes, "transitions");
  b.state_dim = int(dim);
  b.states = r.get_vector<float>(n * dim, "states");
  b.actions = r.get_vector<float>(n * 2, "actions");
  b.rewards = r.get_vector<float>(n, "rewards");
  b.next_states = r.get_vector<float>(n * dim, "next states");
  b.dones = r.get_vector<uint8_t>(n, "dones");
  r.expect_end("the dones");
  return b;
}

void run_demos_stage(StageContext& ctx) {
  const json& p = ctx.job.params;
  const auto vae_dir = ctx.input_of("vae");
  auto vae = load_vae(vae_dir);
  const StateSpec state = state_spec_from_params(p);
  const auto predictor = state.predicted_pose ? load_predictor(ctx.input_of("predictor")) : nullptr;
  StateBuilder states(*vae, state, predictor.get());
  raycast::CameraSpec camera_spec;
  camera_spec.hfov_deg = p.at("camera_hfov_deg").get<double>();

  DemoBuffer buffer;
  buffer.state_dim = state.dim();
  std::string csv = "demonstration,scenario,scene,steps,outcome,return\n";
  EpisodeLogger logger(ctx.out_dir / "episodes.mcap",
                       {{"stage", ctx.job.stage}, {"name", ctx.job.name}, {"key", ctx.job.key}, {"params", p}},
                       "demonstration");
  world2d::Episode episode;
  const auto& files = p.at("files");
  ctx.progress.start("demonstrations", int64_t(files.size()));
  for (size_t i = 0; i < files.size(); ++i) {
    const DrivenFile checked = drive_demonstration(files[i], ctx.manifest_dir);
    const fs::path& file = checked.file;
    const demos::Demonstration& demo = checked.demo;
    const world2d::Scene& scene = checked.scene;
    const demos::DrivenDemonstration& driven = checked.driven;

    raycast::DepthCamera camera(scene, camera_spec);
    std::vector<float> prev;
    size_t k = 0;
    float reward = 0.0f;
    auto add = [&](const std::vector<float>& s, const double* a, float r, const std::vector<float>& next, bool done) {
      buffer.states.insert(buffer.states.end(), s.begin(), s.end());
      buffer.actions.insert(buffer.actions.end(), {float(a[0]), float(a[1])});
      buffer.rewards.push_back(r);
      buffer.next_states.insert(buffer.next_states.end(), next.begin(), next.end());
      buffer.dones.push_back(done ? 1 : 0);
    };
    states.reset();
    const Controller commands = [&](const world2d::Episode&, const Observation& obs) {
      std::vector<float> s = states.next(obs, k == 0 ? world2d::Action{} : driven.steps[k - 1].command);
      if (!prev.empty()) add(prev, driven.steps[k - 1].normalized, reward, s, false);
      prev = std::move(s);
      return driven.steps.at(k++).command;
    };
    const uint64_t key = demonstration_key(file);
    const world2d::EpisodeSpec spec = demonstration_episode_spec(demo, p);
    EpisodeRecord r = rollout(
        episode, camera, scene, int(i), key, spec, commands,
        [&](const StepRecord& step, const Observation& obs) {
          logger.step(step, obs, false);
          reward = float(step.reward);
          if (episode.done()) add(prev, driven.steps[k - 1].normalized, reward, prev, true);
        },
        [&](const EpisodeRecord& head) { logger.begin(head, scene, "demos"); });
    logger.end(r);
    if (r.outcome != world2d::Termination::goal) {
      throw std::runtime_error(file.string() + ": replayed through the perception pipeline it ended in " +
                               outcome_name(r.outcome) + " at t=" + std::to_string(double(r.steps.size()) * world2d::kControlDt_s) + " s");
    }
    char row[512];
    std::snprintf(row, sizeof row, "%s,%s,%s,%zu,%s,%.6f\n", file.filename().c_str(), demo.scenario.c_str(),
                  demo.scene.c_str(), r.steps.size(), outcome_name(r.outcome), r.return_sum);
    csv += row;
    ctx.progress.update(int64_t(i + 1));
  }
  logger.close();
  write_demo_buffer(ctx.out_dir / "demos.bin", buffer);
  write_file_atomic(ctx.out_dir / "demos.csv", csv);
  std::printf("demos: %zu demonstrations, %zu transitions of state size %d\n", files.size(), buffer.rewards.size(),
              buffer.state_dim);
  ctx.progress.finish();
}

const settings::Fields<DemosSettings>& demos_fields() {
  using settings::field;
  using D = DemosSettings;
  static const settings::Fields<D> f = {
      field("index", &D::index,
            "index of the demonstration scenarios (e.g. demonstrations/index.toml); empty: no demonstrations")
          .path(),
      field("use", &D::use, "scenario names to use (empty: every scenario of the index)"),
  };
  return f;
}

void demos_keys(Schema& schema) { settings::append_keys(schema, "demos", demos_fields()); }
void read_demos_settings(const Manifest& m, DemosSettings& s) { settings::read(m, "demos", demos_fields(), s); }

// One demonstration buffer per state space that a controller learning from
// demonstrations uses (with or without d_G, S-VAE or S-LSTM, per field of view).
void plan_demos(Planner& p) {
  if (p.demo_files.empty()) return;
  for (const std::string& controller : p.controllers) {
    const ControllerSettings& c = p.controller(controller);
    if (!c.train_as.empty() || !c.demonstrations) continue;
    if (p.vae_jobs.empty() || p.g.find(p.demos_job(controller))) continue;
    Job job;
    job.stage = "demos";
    job.name = p.demos_job(controller);
    job.params = {{"files", p.demo_files_of(controller)},
                  {"camera_hfov_deg", p.own_fov(controller)},
                  {"max_steps", p.s.train.max_steps},
                  {"reward", reward_params(p.s.controller_reward.at(controller).demonstration)}};
    job.params.update(p.state_params(controller));
    job.inputs = p.state_inputs(controller);
    p.g.add(std::move(job));
  }
}

}  // namespace runner
