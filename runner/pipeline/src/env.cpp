#include "pipeline/env.h"

#include <algorithm>
#include <climits>
#include <filesystem>

#include "demos/demos.h"
#include "episode_logging.h"
#include "nav.h"

namespace runner {
namespace fs = std::filesystem;

namespace {

std::string known_scenes(const std::string& dir) {
  std::vector<std::string> names = world2d::list_scene_names(dir);
  std::sort(names.begin(), names.end());
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

world2d::Scene scene_named(const std::string& dir, const std::string& name) {
  if (!fs::is_directory(dir)) throw EnvFileMissing("scenes_dir: no folder " + dir);
  if (!fs::is_regular_file(fs::path(dir) / (name + ".toml"))) {
    throw EnvError("scene: no scene named '" + name + "' in " + dir + " (known: " + known_scenes(dir) + ")");
  }
  return world2d::load_scene_by_name(dir, name);
}

void check(const EnvSettings& s) {
  if (s.demonstration.empty() && (s.human_mode < 1 || s.human_mode > 4)) {
    throw EnvError("human_mode: " + std::to_string(s.human_mode) +
                   " is not a random episode's (1 towards the robot, 2 random walk, 3 static, 4 absent; "
                   "mode 5 replays a demonstration: give demonstration=)");
  }
  if (s.max_steps < 1) throw EnvError("max_steps: " + std::to_string(s.max_steps) + " is not at least 1");
  if (!(s.camera_hfov_deg > 0 && s.camera_hfov_deg < 180)) {
    throw EnvError("camera_hfov_deg: " + std::to_string(s.camera_hfov_deg) + " is not in (0, 180)");
  }
  if (!s.demonstration.empty() && !fs::is_regular_file(s.demonstration)) {
    throw EnvFileMissing("demonstration: no file " + s.demonstration);
  }
}

// The eval job of one scene and mode (or one scenario), its episode count
// unbounded: eval_episode_spec then plans episode k as that job's k-th.
EvalSpec eval_spec(const EnvSettings& s) {
  EvalSpec spec;
  std::string scene = s.scene;
  if (!s.demonstration.empty()) {
    const std::string demo_scene = demos::load_demonstration(s.demonstration).scene;
    if (!scene.empty() && scene != demo_scene) {
      throw EnvError("scene: '" + scene + "', but the demonstration " + s.demonstration + " is in '" + demo_scene + "'");
    }
    scene = demo_scene;
  }
  spec.nav.scenes = {scene_named(s.scenes_dir, scene)};
  spec.nav.human_modes = {s.human_mode};
  spec.nav.camera_hfov_deg = s.camera_hfov_deg;
  spec.nav.max_steps = s.max_steps;
  spec.nav.reward = s.reward;
  spec.episodes = INT_MAX;
  if (!s.demonstration.empty()) {
    const std::string key = s.demonstration_key.empty() ? s.demonstration : s.demonstration_key;
    spec.demos = {scenario_demo(s.demonstration, key, fs::path(s.demonstration).stem().string(), spec.nav)};
    spec.episodes_per_demo = INT_MAX;
  }
  return spec;
}

}  // namespace

struct NavEnv::Impl {
  EvalSpec spec;
  raycast::DepthCamera camera;
  world2d::Episode episode;
  Observation obs;
  uint64_t hash = 0, key = 0;
  bool started = false;

  explicit Impl(EvalSpec s) : spec(std::move(s)), camera(spec.nav.scenes[0], camera_spec(spec.nav)) {}
  void observe_now() {
    observe(episode, camera, obs);
    hash = runner::observation_hash(obs);
  }
};

NavEnv::NavEnv(const EnvSettings& settings) {
  check(settings);
  impl_ = std::make_unique<Impl>(eval_spec(settings));
}
NavEnv::~NavEnv() = default;
NavEnv::NavEnv(NavEnv&&) noexcept = default;
NavEnv& NavEnv::operator=(NavEnv&&) noexcept = default;

void NavEnv::reset(uint64_t seed, uint64_t index) {
  if (index >= uint64_t(INT_MAX)) throw EnvError("episode: " + std::to_string(index) + " is beyond the eval plan's");
  Impl& m = *impl_;
  m.spec.nav.seed = seed;
  PlannedEpisode planned;
  const world2d::EpisodeSpec spec = eval_episode_spec(m.spec, int(index), planned);
  m.key = planned.key;
  m.episode.reset(m.spec.nav.scenes[0], common::Rng(planned.key), spec);
  m.started = true;
  m.observe_now();
}

world2d::StepResult NavEnv::step(const world2d::Action& command) {
  Impl& m = *impl_;
  if (!m.started) throw std::logic_error("step before the first reset");
  if (m.episode.done()) throw std::logic_error("step after the episode ended (" +
                                               std::string(world2d::to_string(m.episode.termination())) +
                                               "): reset first");
  const world2d::StepResult r = m.episode.step(command);
  m.observe_now();
  return r;
}

const char* NavEnv::outcome() const { return outcome_name(impl_->episode.termination()); }
bool NavEnv::started() const { return impl_->started; }
const world2d::Episode& NavEnv::episode() const { return impl_->episode; }
const world2d::Scene& NavEnv::scene() const { return impl_->spec.nav.scenes[0]; }
const raycast::CameraSpec& NavEnv::camera() const { return impl_->camera.spec(); }
uint64_t NavEnv::rng_key() const { return impl_->key; }
Observation& NavEnv::observation() { return impl_->obs; }
uint64_t NavEnv::observation_hash() const { return impl_->hash; }

}  // namespace runner
