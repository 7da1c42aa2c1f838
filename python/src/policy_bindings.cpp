// pernav.Policy: a train job's controller (runner::NavPolicy, pipeline/policy.h)
// acting on Env's observations, the same action bits as the runner's eval.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <filesystem>
#include <optional>

#include "bindings.h"
#include "pipeline/policy.h"

namespace py = pybind11;

namespace pernav_py {
namespace {

template <class T>
py::array_t<T, py::array::c_style> part(const py::dict& obs, const char* key, std::vector<py::ssize_t> shape) {
  if (!obs.contains(key)) throw py::value_error(std::string("obs: no '") + key + "' (an Env observation has depth, goal, human, pose)");
  const py::array a = py::array::ensure(obs[key]);
  if (!a || !py::isinstance<py::array_t<T>>(a)) {
    throw py::value_error(std::string("obs['") + key + "']: expected an array of " + std::string(py::str(py::dtype::of<T>())));
  }
  if (std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim()) != shape) {
    const std::vector<py::ssize_t> got(a.shape(), a.shape() + a.ndim());
    throw py::value_error(std::string("obs['") + key + "']: shape " + std::string(py::str(py::tuple(py::cast(got)))) +
                          ", expected " + std::string(py::str(py::tuple(py::cast(shape)))));
  }
  return py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
}

// The runner's Observation from an Env observation (its depth exactly; the
// doubles as Env wrote them).
runner::Observation observation(const py::dict& obs) {
  runner::Observation o;
  const auto depth = part<float>(obs, "depth", {80, 128});
  o.depth_m.assign(depth.data(), depth.data() + depth.size());
  const auto goal = part<double>(obs, "goal", {2});
  const auto human = part<double>(obs, "human", {3});
  const auto pose = part<double>(obs, "pose", {3});
  o.goal = {goal.data()[0], goal.data()[1]};
  if (human.data()[0] != 0.0 && human.data()[0] != 1.0) throw py::value_error("obs['human'][0]: k_H is 0 or 1");
  o.human = {int(human.data()[0]), human.data()[1], human.data()[2]};
  o.odometry = {pose.data()[0], pose.data()[1], pose.data()[2]};
  return o;
}

class Policy {
 public:
  explicit Policy(const runner::PolicySettings& s) : policy_(s) {}
  py::array_t<float> act(const py::dict& obs, bool episode_start) {
    const runner::Observation o = observation(obs);
    std::vector<float> a;
    {
      py::gil_scoped_release free;
      a = policy_.act(o, episode_start);
    }
    py::array_t<float> out(py::ssize_t(a.size()));
    std::copy(a.begin(), a.end(), out.mutable_data());
    return out;
  }
  int state_dim() const { return policy_.state_dim(); }

 private:
  runner::NavPolicy policy_;
};

class StateEncoder {
 public:
  StateEncoder(const std::string& dir, std::optional<bool> human_detection) : encoder_(dir, human_detection) {}
  // The last step's action as the policy gave it (normalized) or as the
  // robot took it (the command, as logs and the demos stage hold it).
  py::array_t<float> encode(const py::dict& obs, const py::object& last_action, const py::object& last_command,
                            bool episode_start) {
    const runner::Observation o = observation(obs);
    if (!last_action.is_none() && !last_command.is_none()) {
      throw py::value_error("encode: give last_action or last_command, not both");
    }
    world2d::Action last{};
    const py::object& given = last_action.is_none() ? last_command : last_action;
    if (!given.is_none()) {
      const char* name = last_action.is_none() ? "last_command" : "last_action";
      const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(given);
      if (!a || a.ndim() != 1 || a.shape(0) != 2 || !std::isfinite(a.data()[0]) || !std::isfinite(a.data()[1])) {
        throw py::value_error(std::string(name) + ": expected 2 finite numbers");
      }
      last = last_action.is_none() ? world2d::Action{a.data()[0], a.data()[1]}
                                   : world2d::from_normalized(a.data()[0], a.data()[1]);
    } else if (!episode_start) {
      throw py::value_error("encode: last_action or last_command is needed after an episode's first observation");
    }
    std::vector<float> s;
    {
      py::gil_scoped_release free;
      s = encoder_.encode(o, last, episode_start);
    }
    py::array_t<float> out(py::ssize_t(s.size()));
    std::copy(s.begin(), s.end(), out.mutable_data());
    return out;
  }
  int state_dim() const { return encoder_.state_dim(); }

 private:
  runner::StateEncoder encoder_;
};

// demos.bin as numpy arrays, read by the runner's own reader.
py::dict read_demonstrations(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) {
    PyErr_SetString(PyExc_FileNotFoundError, ("read_demonstrations: no file " + path).c_str());
    throw py::error_already_set();
  }
  runner::DemoBuffer b;
  try {
    b = runner::read_demo_buffer(path);
  } catch (const std::runtime_error& e) {
    throw py::value_error("read_demonstrations: " + path + " is not a demonstration buffer: " + e.what());
  }
  const py::ssize_t n = py::ssize_t(b.rewards.size()), dim = b.state_dim;
  auto array = [](const auto& v, std::vector<py::ssize_t> shape) {
    using T = typename std::decay_t<decltype(v)>::value_type;
    py::array_t<T> a(shape);
    std::copy(v.begin(), v.end(), a.mutable_data());
    return a;
  };
  py::dict d;
  d["states"] = array(b.states, {n, dim});
  d["actions"] = array(b.actions, {n, 2});
  d["rewards"] = array(b.rewards, {n});
  d["next_states"] = array(b.next_states, {n, dim});
  d["dones"] = array(b.dones, {n}).attr("astype")("bool");
  return d;
}

}  // namespace

void bind_policy(py::module_& m) {
  py::class_<Policy>(m, "Policy")
      .def_static(
          "load",
          [](const std::string& train_dir, std::optional<bool> human_detection, std::optional<std::string> manifest_dir) {
            runner::PolicySettings s;
            s.train_dir = train_dir;
            s.manifest_dir = manifest_dir.value_or(std::string(PERNAV_SOURCE_DIR) + "/experiments");
            s.human_detection = human_detection;
            try {
              return std::make_unique<Policy>(s);
            } catch (const std::invalid_argument&) {
              throw;  // EnvError and EnvFileMissing: translated by the module
            } catch (const std::runtime_error& e) {  // a checkpoint or artifact the agent cannot take
              throw py::value_error("Policy.load: " + train_dir + ": " + e.what());
            }
          },
          py::arg("train_dir"), py::kw_only(), py::arg("human_detection") = py::none(),
          py::arg("manifest_dir") = py::none(),
          "A train artifact's controller with its VAE (and predictor) from the same run folder.")
      .def("act", &Policy::act, py::arg("obs"), py::kw_only(), py::arg("episode_start"),
           "The normalized action (float32, (2,)) for an Env observation; episode_start=True at an episode's first.")
      .def_property_readonly("state_dim", &Policy::state_dim);
  py::class_<StateEncoder>(m, "StateEncoder")
      .def(py::init([](const std::string& dir, std::optional<bool> human_detection) {
             try {
               return std::make_unique<StateEncoder>(dir, human_detection);
             } catch (const std::invalid_argument&) {
               throw;  // EnvError and EnvFileMissing: translated by the module
             } catch (const std::runtime_error& e) {  // a VAE or predictor the encoder cannot take
               throw py::value_error("StateEncoder: " + dir + ": " + e.what());
             }
           }),
           py::arg("artifact_dir"), py::kw_only(),
           py::arg("human_detection") = py::none(),
           "The state of Env observations as a demos or train artifact's job builds it (its VAE, predictor, state space).")
      .def("encode", &StateEncoder::encode, py::arg("obs"), py::kw_only(), py::arg("last_action") = py::none(),
           py::arg("last_command") = py::none(), py::arg("episode_start"),
           "The state (float32, (state_dim,)) of an Env observation; last_action: the normalized action that led to "
           "it, or last_command: its (v m/s, omega rad/s).")
      .def_property_readonly("state_dim", &StateEncoder::state_dim);
  m.def("read_demonstrations", &read_demonstrations, py::arg("path"),
        "A demos job's demos.bin: {'states', 'actions', 'rewards', 'next_states', 'dones'} as numpy arrays, row by row.");
  m.def(
      "to_command",
      [](double linear, double angular) {
        const world2d::Action a = world2d::from_normalized(linear, angular);
        return py::make_tuple(a.v_mps, a.omega_rps);
      },
      py::arg("linear"), py::arg("angular"), "The robot's command (m/s, rad/s) of a normalized action, as Env.step takes it.");
}

}  // namespace pernav_py
