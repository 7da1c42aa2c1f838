// pernav.read_log: an episode log (MCAP) as numpy arrays, read by the C++
// reader (logs::episode::read_episode_log), which checks what the writer
// guarantees; a file that is not a pernav log is a ValueError naming it.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <filesystem>

#include "bindings.h"
#include "logs/episode_reader.h"

namespace py = pybind11;
namespace ep = logs::episode;

namespace pernav_py {
namespace {

py::tuple pose_tuple(const ep::Pose2& p) { return py::make_tuple(p.x_m, p.y_m, p.yaw_rad); }

// The depth frames of the steps that logged one (uint16 mm, 0: no return)
// and those steps' positions in the episode.
py::dict depth_dict(const ep::LoggedEpisode& e, const std::vector<py::ssize_t>& steps) {
  const ep::DepthFrame& f0 = *e.steps[size_t(steps[0])].depth;
  const size_t pixels = size_t(f0.width) * f0.height;
  const py::ssize_t k = py::ssize_t(steps.size());
  py::array_t<uint16_t> depth({k, py::ssize_t(f0.height), py::ssize_t(f0.width)});
  for (py::ssize_t j = 0; j < k; ++j) {
    const auto& mm = e.steps[size_t(steps[size_t(j)])].depth->depth_mm;
    if (mm.size() != pixels) throw py::value_error("read_log: depth frames of different sizes in one episode");
    std::copy(mm.begin(), mm.end(), depth.mutable_data() + j * py::ssize_t(pixels));
  }
  py::dict d;
  d["depth_mm"] = depth;
  d["depth_step"] = py::array_t<py::ssize_t>(k, steps.data());
  return d;
}

// Per step: the robot (x, y, yaw) and the human (x, y, yaw; NaN where not
// logged), the action (linear, angular normalised; v m/s, omega rad/s), the
// reward and the observation hash; the depth frames where logged.
py::dict steps_dict(const ep::LoggedEpisode& e) {
  const py::ssize_t n = py::ssize_t(e.steps.size());
  py::array_t<double> robot({n, py::ssize_t(3)}), human({n, py::ssize_t(3)}), action({n, py::ssize_t(4)});
  py::array_t<double> reward(n);
  py::array_t<uint64_t> hash(n), time_ns(n);
  double *r = robot.mutable_data(), *h = human.mutable_data(), *a = action.mutable_data();
  std::vector<py::ssize_t> depth_steps;
  for (py::ssize_t i = 0; i < n; ++i) {
    const ep::LoggedStep& s = e.steps[size_t(i)];
    const double hv[3] = {s.human ? s.human->x_m : NAN, s.human ? s.human->y_m : NAN, s.human ? s.human->yaw_rad : NAN};
    const double rv[3] = {s.robot.x_m, s.robot.y_m, s.robot.yaw_rad};
    const double av[4] = {s.action.linear, s.action.angular, s.action.v_mps, s.action.omega_radps};
    std::copy(rv, rv + 3, r + 3 * i);
    std::copy(hv, hv + 3, h + 3 * i);
    std::copy(av, av + 4, a + 4 * i);
    reward.mutable_data()[i] = s.reward;
    hash.mutable_data()[i] = s.observation_hash;
    time_ns.mutable_data()[i] = s.time_ns;
    if (s.depth) depth_steps.push_back(i);
  }
  py::dict d;
  d["time_ns"] = time_ns;
  d["robot"] = robot;
  d["human"] = human;
  d["action"] = action;
  d["reward"] = reward;
  d["observation_hash"] = hash;
  if (!depth_steps.empty()) d.attr("update")(depth_dict(e, depth_steps));
  return d;
}

py::dict episode_dict(const ep::LoggedEpisode& e) {
  py::dict d;
  d["index"] = e.start.episode_index;
  d["seed"] = e.start.seed;
  d["scene"] = e.start.scene;
  d["configuration"] = e.start.configuration;
  d["stage"] = e.start.stage;
  d["human_mode"] = e.start.human_mode;
  d["start"] = pose_tuple(e.start.robot_start);
  d["goal"] = pose_tuple(e.start.goal);
  d["outcome"] = e.end ? py::cast(e.end->outcome) : py::none();
  d["return"] = e.end ? py::cast(e.end->episode_return) : py::none();
  d.attr("update")(steps_dict(e));
  return d;
}

py::dict read_log(const std::string& path, bool depth) {
  if (!std::filesystem::is_regular_file(path)) {
    PyErr_SetString(PyExc_FileNotFoundError, ("read_log: no file " + path).c_str());
    throw py::error_already_set();
  }
  ep::EpisodeLogContents c;
  try {
    py::gil_scoped_release free;
    ep::EpisodeReadOptions options;
    options.depth = depth;
    options.scene = false;
    c = ep::read_episode_log(std::filesystem::path(path), options);
  } catch (const std::runtime_error& e) {  // McapError, EpisodeReadError: not a (whole) pernav log
    throw py::value_error("read_log: " + path + " is not a pernav episode log: " + e.what());
  }
  py::list episodes;
  for (const auto& e : c.episodes) episodes.append(episode_dict(e));
  py::dict attachments;
  for (const auto& a : c.attachments) attachments[py::str(a.name)] = py::bytes(reinterpret_cast<const char*>(a.data.data()), a.data.size());
  py::dict out;
  out["episodes"] = episodes;
  out["attachments"] = attachments;
  if (c.run) out["configuration"] = c.run->configuration;
  return out;
}

}  // namespace

void bind_logs(py::module_& m) {
  m.def("read_log", &read_log, py::arg("path"), py::kw_only(), py::arg("depth") = true,
        "An episode log as {'episodes': [per-episode dicts of numpy arrays], 'attachments': {name: bytes}}.");
}

}  // namespace pernav_py
