// Demonstration and index files (format in experiments/demos/README.md). Every
// problem becomes "FILE:LINE: KEY: problem".
#include <toml++/toml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "common/toml.h"
#include "demos/demos.h"
#include "vec.h"

namespace demos {

namespace {

// The demonstrations' own checks on top of the shared TOML reading (common/toml.h).
class Reader : public common::TomlReader {
 public:
  using common::TomlReader::TomlReader;

  std::string line_of_text(const toml::node& n, const std::string& key) const {
    std::string s = string(n, key);
    if (s.empty()) fail(&n, key, "must not be empty");
    if (s.find('\n') != std::string::npos) fail(&n, key, "must be one line");
    return s;
  }
  Vec2 point(const toml::node& n, const std::string& key) const {
    const auto v = numbers(n, key, 2, "a point [x, y]");
    return {v[0], v[1]};
  }
};

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw DemonstrationError(path + ":0: (file): cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

Pose2 Demonstration::start_pose() const {
  const Vec2 p = path.position_at(0.0);
  return {p.x, p.y, path.heading_at(0.0)};
}

Vec2 Demonstration::goal() const { return path.position_at(path.length_m()); }

namespace {

Demonstration parse_checked(const std::string& text, const std::string& source_name) {
  const Reader r(source_name);
  const toml::table root = r.parse(text);
  r.only_keys(root, "", {"scene", "scenario", "description", "robot", "human"});
  Demonstration d;
  d.source_path = source_name;
  d.scene = r.line_of_text(r.require(root, "", "scene"), "scene");
  d.scenario = r.line_of_text(r.require(root, "", "scenario"), "scenario");
  d.description = r.line_of_text(r.require(root, "", "description"), "description");

  const toml::table& robot = r.table(r.require(root, "", "robot"), "robot");
  r.only_keys(robot, "robot.", {"path", "cruise_speed_mps", "start_delay_s"});
  const toml::node& path_node = r.require(robot, "robot.", "path");
  const toml::array& path = r.array(path_node, "robot.path");
  std::vector<Vec2> points;
  for (size_t i = 0; i < path.size(); ++i) {
    points.push_back(r.point(*path.get(i), "robot.path[" + std::to_string(i) + "]"));
  }
  try {
    d.path = PathSpline::through(points);
  } catch (const std::invalid_argument& e) {
    r.fail(&path_node, "robot.path", e.what());
  }
  // A cusp or a kink would need a stop and a turn on the spot. Sampled in the
  // segment parameter, which crowds samples where |r'| is small: exactly where
  // a kink's curvature peaks.
  for (size_t seg = 0; seg < d.path.segment_count(); ++seg) {
    for (int k = 0; k <= 2000; ++k) {
      const double u = k / 2000.0;
      const Vec2 r1 = d.path.derivative(seg, u), r2 = d.path.second_derivative(seg, u);
      const double n = norm(r1);
      if (std::abs(cross(r1, r2)) > n * n * n / kMinTurnRadius_m) {
        std::ostringstream m;
        m.precision(3);
        const Vec2 p = d.path.position(seg, u);
        m << "turns tighter than " << kMinTurnRadius_m << " m radius at (" << p.x << ", " << p.y
          << ") between points " << seg << " and " << seg + 1;
        r.fail(&path_node, "robot.path", m.str());
      }
    }
  }
  const toml::node& cruise = r.require(robot, "robot.", "cruise_speed_mps");
  d.cruise_speed_mps = r.number(cruise, "robot.cruise_speed_mps");
  if (!(d.cruise_speed_mps > 0.0 && d.cruise_speed_mps <= world2d::kMaxLinear_mps)) {
    r.fail(&cruise, "robot.cruise_speed_mps", "must lie in (0, 0.5] m/s (the Kobuki's limit)");
  }
  if (const toml::node* delay = robot.get("start_delay_s")) {
    d.start_delay_s = r.number(*delay, "robot.start_delay_s");
    if (d.start_delay_s < 0.0 || d.start_delay_s > 10.0) r.fail(delay, "robot.start_delay_s", "must lie in [0, 10] s");
  }

  const toml::table& human = r.table(r.require(root, "", "human"), "human");
  r.only_keys(human, "human.", {"position", "trajectory"});
  const toml::node* position = human.get("position");
  const toml::node* trajectory = human.get("trajectory");
  if ((position == nullptr) == (trajectory == nullptr)) {
    r.fail(&human, "human", "give exactly one of `position` (static human) or `trajectory` (walking human)");
  }
  if (position != nullptr) {
    d.static_human = r.point(*position, "human.position");
  } else {
    const toml::array& a = r.array(*trajectory, "human.trajectory");
    std::vector<TimedPoint> tp;
    for (size_t i = 0; i < a.size(); ++i) {
      const std::string key = "human.trajectory[" + std::to_string(i) + "]";
      const auto v = r.numbers(*a.get(i), key, 3, "a timed point [t, x, y]");
      if (v[0] < 0.0) r.fail(a.get(i), key, "time must not be negative");
      if (i > 0 && !(v[0] > tp.back().t_s)) r.fail(a.get(i), key, "time must increase");
      tp.push_back({v[0], v[1], v[2]});
    }
    try {
      d.human = HumanSpline::through(tp);
    } catch (const std::invalid_argument& e) {
      r.fail(trajectory, "human.trajectory", e.what());
    }
  }
  return d;
}

std::vector<Scenario> load_index_checked(const std::string& path, const std::string& text) {
  const Reader r(path);
  const toml::table root = r.parse(text);
  // A persona's index (experiments/personas/) names the persona; the pipeline
  // reads only the scenarios.
  r.only_keys(root, "", {"scenario", "persona", "persona_description"});
  for (const char* key : {"persona", "persona_description"}) {
    if (const toml::node* n = root.get(key)) r.line_of_text(*n, key);
  }
  const toml::array& list = r.array(r.require(root, "", "scenario"), "scenario");
  std::vector<Scenario> out;
  std::set<std::string> names;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = "scenario[" + std::to_string(i) + "].";
    const toml::table& t = r.table(*list.get(i), p.substr(0, p.size() - 1));
    r.only_keys(t, p, {"name", "scene", "title", "description", "human", "showcased", "obstacle", "files"});
    Scenario s;
    s.name = r.line_of_text(r.require(t, p, "name"), p + "name");
    if (!names.insert(s.name).second) r.fail(t.get("name"), p + "name", "duplicate scenario '" + s.name + "'");
    s.scene = r.line_of_text(r.require(t, p, "scene"), p + "scene");
    s.title = r.line_of_text(r.require(t, p, "title"), p + "title");
    s.description = r.line_of_text(r.require(t, p, "description"), p + "description");
    const toml::node& h = r.require(t, p, "human");
    const std::string kind = r.string(h, p + "human");
    if (kind != "static" && kind != "dynamic") r.fail(&h, p + "human", "must be \"static\" or \"dynamic\"");
    s.human_static = kind == "static";
    s.showcased = r.boolean(r.require(t, p, "showcased"), p + "showcased");
    if (const toml::node* o = t.get("obstacle")) s.obstacle = r.line_of_text(*o, p + "obstacle");
    const toml::node& f = r.require(t, p, "files");
    const toml::array& files = r.array(f, p + "files");
    if (files.empty()) r.fail(&f, p + "files", "must list at least one demonstration");
    for (size_t k = 0; k < files.size(); ++k) {
      s.files.push_back(r.line_of_text(*files.get(k), p + "files[" + std::to_string(k) + "]"));
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace

Demonstration parse_demonstration(const std::string& text, const std::string& source_name) {
  try {
    return parse_checked(text, source_name);
  } catch (const common::TomlError& e) {
    throw DemonstrationError(e.what());
  }
}

Demonstration load_demonstration(const std::string& path) { return parse_demonstration(read_text(path), path); }

std::vector<Scenario> load_index(const std::string& path) {
  const std::string text = read_text(path);
  try {
    return load_index_checked(path, text);
  } catch (const common::TomlError& e) {
    throw DemonstrationError(e.what());
  }
}

std::vector<ScenarioDemonstrations> load_all(const std::string& index_path) {
  const std::filesystem::path folder = std::filesystem::path(index_path).parent_path();
  std::vector<ScenarioDemonstrations> out;
  for (Scenario& s : load_index(index_path)) {
    ScenarioDemonstrations sd;
    for (const std::string& f : s.files) {
      Demonstration d = load_demonstration((folder / f).string());
      auto differs = [&](const std::string& what, const std::string& file_value, const std::string& index_value) {
        throw DemonstrationError(d.source_path + ": " + what + " '" + file_value + "' differs from its index entry '" +
                                 s.name + "' in " + index_path + " ('" + index_value + "')");
      };
      if (d.scenario != s.name) differs("scenario", d.scenario, s.name);
      if (d.scene != s.scene) differs("scene", d.scene, s.scene);
      if (d.human_is_static() != s.human_static) {
        differs("human", d.human_is_static() ? "static" : "dynamic", s.human_static ? "static" : "dynamic");
      }
      sd.demonstrations.push_back(std::move(d));
    }
    sd.scenario = std::move(s);
    out.push_back(std::move(sd));
  }
  return out;
}

}  // namespace demos
