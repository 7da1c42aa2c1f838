// pernav.Env and pernav.VecEnv over runner::NavEnv (pipeline/env.h), with
// Gymnasium 1.0's calls: reset(*, seed, options) -> (obs, info) and
// step(action) -> (obs, reward, terminated, truncated, info).
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <atomic>
#include <barrier>
#include <cmath>
#include <filesystem>
#include <functional>
#include <optional>
#include <random>
#include <thread>

#include "bindings.h"
#include "pipeline/env.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace pernav_py {
namespace {

std::string default_scenes_dir() { return std::string(PERNAV_SOURCE_DIR) + "/experiments/scenes"; }

// A manifest in experiments/ plans its demonstration files relative to
// itself, and that name keys the scenario's episodes: a file under
// experiments/ keeps that name so that its episodes are the runner's.
std::string demonstration_key(const std::string& file) {
  std::error_code ec;
  const fs::path experiments = fs::weakly_canonical(fs::path(PERNAV_SOURCE_DIR) / "experiments", ec);
  const fs::path rel = fs::weakly_canonical(file, ec).lexically_relative(experiments);
  if (ec || rel.empty() || *rel.begin() == "..") return file;
  return rel.generic_string();
}

// One environment's episode stream as Gymnasium seeds it: reset(seed=s)
// starts episode 0 of seed s's stream, reset() the stream's next episode,
// and a first reset without a seed draws one.
class Slot {
 public:
  explicit Slot(const runner::EnvSettings& s) : env_(s) {}

  void reset(std::optional<uint64_t> seed, std::optional<uint64_t> episode) {
    if (seed || !seeded_) {
      seed_ = seed ? *seed : (uint64_t(std::random_device{}()) << 32) ^ std::random_device{}();
      seeded_ = true;
      next_ = 0;
    }
    index_ = episode.value_or(next_);
    next_ = index_ + 1;
    env_.reset(seed_, index_);
  }

  struct Step {
    double reward = 0;
    bool terminated = false, truncated = false;
  };
  Step step(const world2d::Action& command) {
    const world2d::StepResult r = env_.step(command);
    using T = world2d::Termination;
    return {r.reward, r.termination == T::collision || r.termination == T::goal, r.termination == T::timeout};
  }

  runner::NavEnv& env() { return env_; }
  uint64_t seed() const { return seed_; }
  uint64_t index() const { return index_; }

 private:
  runner::NavEnv env_;
  uint64_t seed_ = 0, index_ = 0, next_ = 0;
  bool seeded_ = false;
};

runner::EnvSettings env_settings(std::optional<std::string> scene, int human_mode, double camera_hfov_deg,
                                 int max_steps, std::optional<std::string> scenes_dir,
                                 std::optional<std::string> demonstration, std::optional<std::string> key,
                                 double collision, double goal, double timeout, double bonus) {
  runner::EnvSettings s;
  s.scenes_dir = scenes_dir.value_or(default_scenes_dir());
  s.scene = scene.value_or("");
  s.human_mode = human_mode;
  s.demonstration = demonstration.value_or("");
  s.demonstration_key = key ? *key : (demonstration ? demonstration_key(*demonstration) : "");
  s.camera_hfov_deg = camera_hfov_deg;
  s.max_steps = max_steps;
  s.reward = {collision, goal, timeout, bonus};
  if (s.scene.empty() && s.demonstration.empty()) throw runner::EnvError("scene: give a scene name or a demonstration");
  return s;
}

std::optional<uint64_t> episode_option(const std::optional<py::dict>& options) {
  if (!options) return std::nullopt;
  std::optional<uint64_t> episode;
  for (const auto& [k, v] : *options) {
    const std::string key = py::str(k);
    if (key != "episode") throw py::value_error("options: unknown key '" + key + "' (known: episode)");
    const long long i = v.cast<long long>();
    if (i < 0) throw py::value_error("options: episode " + std::to_string(i) + " is negative");
    episode = uint64_t(i);
  }
  return episode;
}

// Actions as the action space holds them: float32 (float64 taken as well),
// finite, `rows` x 2 (rows 0: one action of shape (2,)).
std::vector<world2d::Action> parse_actions(const py::handle& a, size_t rows) {
  const py::array arr = py::array::ensure(a);
  if (!arr) throw py::value_error("action: not an array of numbers");
  if (arr.dtype().kind() != 'f' || (arr.itemsize() != 4 && arr.itemsize() != 8)) {
    throw py::value_error("action: dtype " + std::string(py::str(arr.dtype())) +
                          ", expected float32 (the action space's) or float64");
  }
  const std::vector<py::ssize_t> want = rows == 0 ? std::vector<py::ssize_t>{2} : std::vector<py::ssize_t>{py::ssize_t(rows), 2};
  const std::vector<py::ssize_t> shape(arr.shape(), arr.shape() + arr.ndim());
  if (shape != want) {
    throw py::value_error("action: shape " + std::string(py::str(py::tuple(py::cast(shape)))) + ", expected " +
                          std::string(py::str(py::tuple(py::cast(want)))));
  }
  const auto values = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(arr);
  std::vector<world2d::Action> out;
  for (size_t i = 0; i < std::max<size_t>(rows, 1); ++i) {
    const double a0 = values.data()[2 * i], a1 = values.data()[2 * i + 1];
    if (!std::isfinite(a0) || !std::isfinite(a1)) {
      throw py::value_error("action: " + std::string(py::str(py::make_tuple(a0, a1))) + " is not finite");
    }
    // Promoted from the policy's float as the runner's to_action does.
    out.push_back(world2d::from_normalized(a0, a1));
  }
  return out;
}

// The observation's parts as the observation space names them.
void write_goal(const runner::Observation& o, double* g) {
  g[0] = o.goal.distance_m;
  g[1] = o.goal.bearing_rad;
}
void write_human(const runner::Observation& o, double* h) {
  h[0] = o.human.k_H;
  h[1] = o.human.d_H_m;
  h[2] = o.human.delta_alpha_H_rad;
}
void write_pose(const runner::Observation& o, double* p) {
  p[0] = o.odometry.x;
  p[1] = o.odometry.y;
  p[2] = o.odometry.yaw;
}

template <class F>
py::array_t<double> small_array(size_t n, F&& write) {
  py::array_t<double> a(static_cast<py::ssize_t>(n));
  write(a.mutable_data());
  return a;
}

// The depth frame is handed over, not copied: the environment observes its
// next frame into a fresh buffer.
py::dict observation_dict(runner::NavEnv& env) {
  runner::Observation& o = env.observation();
  auto* frame = new std::vector<float>(std::move(o.depth_m));
  const py::capsule owner(frame, [](void* p) { delete static_cast<std::vector<float>*>(p); });
  const raycast::CameraSpec& c = env.camera();
  py::dict d;
  d["depth"] = py::array_t<float>({py::ssize_t(c.height), py::ssize_t(c.width)}, frame->data(), owner);
  d["goal"] = small_array(2, [&](double* p) { write_goal(o, p); });
  d["human"] = small_array(3, [&](double* p) { write_human(o, p); });
  d["pose"] = small_array(3, [&](double* p) { write_pose(o, p); });
  return d;
}

py::dict info_dict(Slot& slot) {
  const runner::NavEnv& env = slot.env();
  py::dict i;
  i["outcome"] = env.outcome();
  i["observation_hash"] = env.observation_hash();
  i["step"] = env.episode().step_index();
  i["episode"] = slot.index();
  i["seed"] = slot.seed();
  i["rng_key"] = env.rng_key();
  return i;
}

class Env {
 public:
  explicit Env(const runner::EnvSettings& s) : slot_(s), settings_(s) {}

  py::tuple reset(std::optional<uint64_t> seed, const std::optional<py::dict>& options) {
    const auto episode = episode_option(options);
    {
      py::gil_scoped_release free;
      slot_.reset(seed, episode);
    }
    return py::make_tuple(observation_dict(slot_.env()), info_dict(slot_));
  }

  py::tuple step(const py::handle& action) { return step_command(parse_actions(action, 0)[0]); }

  py::tuple step_command(const world2d::Action& command) {
    if (!slot_.env().started()) throw py::value_error("step before reset(): call reset() first");
    Slot::Step r;
    {
      py::gil_scoped_release free;
      r = slot_.step(command);
    }
    return py::make_tuple(observation_dict(slot_.env()), r.reward, r.terminated, r.truncated, info_dict(slot_));
  }

  const runner::EnvSettings& settings() const { return settings_; }
  const raycast::CameraSpec& camera() { return slot_.env().camera(); }
  std::string scene_name() { return slot_.env().scene().name; }

 private:
  Slot slot_;
  runner::EnvSettings settings_;
};

// n - 1 threads that wait for the next batch; the caller's thread takes index 0.
class Workers {
 public:
  explicit Workers(int n) : start_(n), done_(n) {
    for (int i = 1; i < n; ++i) threads_.emplace_back([this, i] { loop(i); });
  }
  ~Workers() {
    stop_ = true;
    start_.arrive_and_wait();
    for (auto& t : threads_) t.join();
  }
  void run(const std::function<void(int)>& job) {
    job_ = &job;
    start_.arrive_and_wait();
    job(0);
    done_.arrive_and_wait();
  }

 private:
  void loop(int i) {
    for (;;) {
      start_.arrive_and_wait();
      if (stop_) return;
      (*job_)(i);
      done_.arrive_and_wait();
    }
  }
  std::barrier<> start_, done_;
  std::atomic<bool> stop_{false};
  const std::function<void(int)>* job_ = nullptr;
  std::vector<std::thread> threads_;
};

// n environments in C++ threads, their arrays stacked. As Gymnasium 1.0's
// vector environments (autoreset "next step"): an environment that ended
// is reset by the next step(), which ignores its action and returns the new
// episode's first observation with reward 0.
class VecEnv {
 public:
  VecEnv(int n, const runner::EnvSettings& s) : settings_(s) {
    if (n < 1) throw py::value_error("n: " + std::to_string(n) + " environments, expected at least 1");
    for (int i = 0; i < n; ++i) slots_.push_back(std::make_unique<Slot>(s));
    ended_.assign(size_t(n), 0);
    workers_ = std::make_unique<Workers>(n);
  }

  py::tuple reset(std::optional<uint64_t> seed, const std::optional<py::dict>& options) {
    if (options && !options->empty()) throw py::value_error("options: VecEnv.reset takes none");
    // Gymnasium's vector convention: environment i takes seed + i.
    Batch b(size());
    run(b, [&](int i) {
      slots_[size_t(i)]->reset(seed ? std::optional<uint64_t>(*seed + uint64_t(i)) : std::nullopt, std::nullopt);
      ended_[size_t(i)] = 0;
    });
    return py::make_tuple(b.observation(), b.info());
  }

  py::tuple step(const py::handle& actions) {
    for (auto& s : slots_) {
      if (!s->env().started()) throw py::value_error("step before reset(): call reset() first");
    }
    const std::vector<world2d::Action> commands = parse_actions(actions, size());
    Batch b(size());
    double* reward = b.reward.mutable_data();
    bool* terminated = b.terminated.mutable_data();
    bool* truncated = b.truncated.mutable_data();
    run(b, [&](int i) {
      Slot& s = *slots_[size_t(i)];
      Slot::Step r;
      if (ended_[size_t(i)]) {
        s.reset(std::nullopt, std::nullopt);
      } else {
        r = s.step(commands[size_t(i)]);
      }
      reward[i] = r.reward;
      terminated[i] = r.terminated;
      truncated[i] = r.truncated;
      ended_[size_t(i)] = r.terminated || r.truncated;
    });
    return py::make_tuple(b.observation(), b.reward, b.terminated, b.truncated, b.info());
  }

  size_t size() const { return slots_.size(); }
  const runner::EnvSettings& settings() const { return settings_; }
  const raycast::CameraSpec& camera() { return slots_[0]->env().camera(); }
  std::string scene_name() { return slots_[0]->env().scene().name; }

 private:
  // The stacked arrays of one call, allocated with the GIL and written without it.
  struct Batch {
    explicit Batch(size_t n)
        : n(n), reward(py::ssize_t(n)), terminated(py::ssize_t(n)), truncated(py::ssize_t(n)),
          hash(py::ssize_t(n)), episode(py::ssize_t(n)), step(py::ssize_t(n)), outcome(n) {}
    size_t n;
    py::array_t<float> depth;
    py::array_t<double> goal, human, pose, reward;
    py::array_t<bool> terminated, truncated;
    py::array_t<uint64_t> hash, episode;
    py::array_t<int64_t> step;
    std::vector<std::string> outcome;
    py::dict observation() const {
      py::dict d;
      d["depth"] = depth;
      d["goal"] = goal;
      d["human"] = human;
      d["pose"] = pose;
      return d;
    }
    py::dict info() const {
      py::dict d;
      d["outcome"] = outcome;
      d["observation_hash"] = hash;
      d["episode"] = episode;
      d["step"] = step;
      return d;
    }
  };

  template <class F>
  void run(Batch& b, F&& body) {
    const raycast::CameraSpec& c = camera();
    const size_t pixels = size_t(c.width) * size_t(c.height);
    const py::ssize_t n = py::ssize_t(size());
    b.depth = py::array_t<float>({n, py::ssize_t(c.height), py::ssize_t(c.width)});
    b.goal = py::array_t<double>({n, py::ssize_t(2)});
    b.human = py::array_t<double>({n, py::ssize_t(3)});
    b.pose = py::array_t<double>({n, py::ssize_t(3)});
    float* depth = b.depth.mutable_data();
    double *goal = b.goal.mutable_data(), *human = b.human.mutable_data(), *pose = b.pose.mutable_data();
    uint64_t *hash = b.hash.mutable_data(), *episode = b.episode.mutable_data();
    int64_t* step = b.step.mutable_data();
    std::vector<std::exception_ptr> errors(size());
    const std::function<void(int)> job = [&](int i) {
      try {
        body(i);
        Slot& s = *slots_[size_t(i)];
        const runner::Observation& o = s.env().observation();
        std::copy(o.depth_m.begin(), o.depth_m.end(), depth + size_t(i) * pixels);
        write_goal(o, goal + 2 * i);
        write_human(o, human + 3 * i);
        write_pose(o, pose + 3 * i);
        hash[i] = s.env().observation_hash();
        episode[i] = s.index();
        step[i] = s.env().episode().step_index();
        b.outcome[size_t(i)] = s.env().outcome();
      } catch (...) {
        errors[size_t(i)] = std::current_exception();
      }
    };
    {
      py::gil_scoped_release free;
      workers_->run(job);
    }
    for (const auto& e : errors) {
      if (e) std::rethrow_exception(e);
    }
  }

  std::vector<std::unique_ptr<Slot>> slots_;
  std::vector<uint8_t> ended_;  // each written by its own thread: bytes, not vector<bool>'s shared words
  std::unique_ptr<Workers> workers_;
  runner::EnvSettings settings_;
};

// The constructor's keywords, shared by Env and VecEnv; the defaults are the
// manifests' (RewardParams::training(), the paper's camera and step budget).
template <class Class, class Make, class... Lead>
void def_init(Class& cls, Make make, Lead... lead) {
  const world2d::RewardParams r = world2d::RewardParams::training();
  cls.def(py::init(make), lead..., py::kw_only(), py::arg("scene") = py::none(), py::arg("human_mode") = 1,
          py::arg("camera_hfov_deg") = 87.0, py::arg("max_steps") = world2d::kMaxEpisodeSteps,
          py::arg("scenes_dir") = py::none(), py::arg("demonstration") = py::none(),
          py::arg("demonstration_key") = py::none(), py::arg("reward_collision") = r.collision,
          py::arg("reward_goal") = r.goal, py::arg("reward_timeout") = r.timeout,
          py::arg("reward_demonstration_state_bonus") = r.demonstration_state_bonus);
}

template <class Class>
void def_settings(Class& cls) {
  cls.def_property_readonly("scene", [](typename Class::type& e) { return e.scene_name(); })
      .def_property_readonly("camera_rows", [](typename Class::type& e) { return e.camera().height; })
      .def_property_readonly("camera_cols", [](typename Class::type& e) { return e.camera().width; })
      .def_property_readonly("max_range_m", [](typename Class::type& e) { return e.camera().max_range_m; })
      .def_property_readonly("max_steps", [](const typename Class::type& e) { return e.settings().max_steps; })
      .def_property_readonly("human_mode", [](const typename Class::type& e) { return e.settings().human_mode; })
      .def_property_readonly("camera_hfov_deg",
                             [](const typename Class::type& e) { return e.settings().camera_hfov_deg; });
}

}  // namespace

void bind_env(py::module_& m) {
  py::class_<Env> env(m, "_Env");
  def_init(env, [](std::optional<std::string> scene, int mode, double hfov, int steps, std::optional<std::string> dir,
                   std::optional<std::string> demo, std::optional<std::string> key, double c, double g, double t,
                   double b) { return Env(env_settings(scene, mode, hfov, steps, dir, demo, key, c, g, t, b)); });
  env.def("reset", &Env::reset, py::kw_only(), py::arg("seed") = py::none(), py::arg("options") = py::none())
      .def("step", &Env::step, py::arg("action"))
      .def(
          "step_command",
          [](Env& e, double v_mps, double omega_rps) { return e.step_command({v_mps, omega_rps}); },
          py::arg("v_mps"), py::arg("omega_rps"),
          "One step with the robot's command itself (m/s, rad/s), as the logs hold it; for re-driving a log.");
  def_settings(env);

  py::class_<VecEnv> vec(m, "_VecEnv");
  def_init(vec, [](int n, std::optional<std::string> scene, int mode, double hfov, int steps,
                   std::optional<std::string> dir, std::optional<std::string> demo, std::optional<std::string> key,
                   double c, double g, double t, double b) {
    return std::make_unique<VecEnv>(n, env_settings(scene, mode, hfov, steps, dir, demo, key, c, g, t, b));
  }, py::arg("n"));
  vec.def("reset", &VecEnv::reset, py::kw_only(), py::arg("seed") = py::none(), py::arg("options") = py::none())
      .def("step", &VecEnv::step, py::arg("actions"))
      .def_property_readonly("num_envs", &VecEnv::size);
  def_settings(vec);
}

}  // namespace pernav_py
