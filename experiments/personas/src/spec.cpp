// The preference spec (experiments/persona-specs/NAME.toml): every problem is
// "FILE:LINE: KEY: problem", found before any planning starts.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "common/toml.h"
#include "personas/personas.h"

namespace personas {

const char* to_string(Side s) {
  switch (s) {
    case Side::left: return "left";
    case Side::right: return "right";
    case Side::any: return "any";
  }
  return "?";
}

namespace {

Side side_of(const common::TomlReader& r, const toml::node& n, const std::string& key, bool allow_any) {
  const std::string w = r.string(n, key);
  if (w == "left") return Side::left;
  if (w == "right") return Side::right;
  if (w == "any" && allow_any) return Side::any;
  r.fail(&n, key, "'" + w + "' is not a side: use " + std::string(allow_any ? "\"left\", \"right\" or \"any\"" : "\"left\" or \"right\""));
}

std::string one_line(const common::TomlReader& r, const toml::node& n, const std::string& key) {
  const std::string s = r.string(n, key);
  if (s.empty()) r.fail(&n, key, "must not be empty");
  if (s.find('\n') != std::string::npos) r.fail(&n, key, "must be one line");
  return s;
}

PersonaSpec parse_checked(const std::string& text, const std::string& source, const std::string& paper_index,
                          const std::string& scenes_dir) {
  const common::TomlReader r(source);
  const toml::table root = r.parse(text);
  r.only_keys(root, "", {"name", "description", "scenario"});
  PersonaSpec spec;
  spec.source_path = source;
  const toml::node& name = r.require(root, "", "name");
  spec.name = one_line(r, name, "name");
  for (char c : spec.name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) {
      r.fail(&name, "name", "use letters, digits, '_' and '-' only (it names a folder)");
    }
  }
  spec.description = one_line(r, r.require(root, "", "description"), "description");

  std::vector<demos::Scenario> paper;
  try {
    paper = demos::load_index(paper_index);
  } catch (const std::exception& e) {
    throw PersonaError(source + ": the paper's index: " + e.what());
  }
  const toml::node* list_node = root.get("scenario");
  if (list_node == nullptr) return spec;
  const toml::array& list = r.array(*list_node, "scenario");
  std::set<std::string> seen;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string p = "scenario[" + std::to_string(i) + "].";
    const toml::table& t = r.table(*list.get(i), p.substr(0, p.size() - 1));
    r.only_keys(t, p, {"name", "person_side", "obstacle", "obstacle_side", "clearance_m", "cruise_speed_mps",
                       "start_delay_s", "title", "description"});
    ScenarioRequest q;
    const toml::node& n = r.require(t, p, "name");
    q.scenario = one_line(r, n, p + "name");
    q.line = static_cast<int>(n.source().begin.line);
    const auto it = std::find_if(paper.begin(), paper.end(), [&](const auto& s) { return s.name == q.scenario; });
    if (it == paper.end()) {
      std::string names;
      for (const auto& s : paper) names += (names.empty() ? "" : ", ") + s.name;
      r.fail(&n, p + "name", "no scenario '" + q.scenario + "' in " + paper_index + " (" + names + ")");
    }
    if (!seen.insert(q.scenario).second) r.fail(&n, p + "name", "scenario '" + q.scenario + "' given twice");
    q.person_side = side_of(r, r.require(t, p, "person_side"), p + "person_side", true);
    if (const toml::node* o = t.get("obstacle")) {
      q.obstacle = one_line(r, *o, p + "obstacle");
      const world2d::Scene scene = world2d::load_scene_by_name(scenes_dir, it->scene);
      bool found = false;
      std::string names;
      for (const auto& b : scene.furniture) {
        found = found || b.name == q.obstacle;
        names += (names.empty() ? "" : ", ") + b.name;
      }
      if (!found) r.fail(o, p + "obstacle", "no furniture '" + q.obstacle + "' in scene " + it->scene + " (" + names + ")");
      q.obstacle_side = side_of(r, r.require(t, p, "obstacle_side"), p + "obstacle_side", false);
    } else if (const toml::node* os = t.get("obstacle_side")) {
      r.fail(os, p + "obstacle_side", "needs `obstacle` (the furniture it refers to)");
    }
    if (const toml::node* c = t.get("clearance_m")) {
      q.clearance_m = r.number(*c, p + "clearance_m");
      if (*q.clearance_m < kMinClearance_m || *q.clearance_m > kMaxClearance_m) {
        std::ostringstream m;
        m << "must lie in [" << kMinClearance_m << ", " << kMaxClearance_m << "] m (centre to centre), got " << *q.clearance_m;
        r.fail(c, p + "clearance_m", m.str());
      }
    }
    if (const toml::node* v = t.get("cruise_speed_mps")) {
      q.cruise_speed_mps = r.number(*v, p + "cruise_speed_mps");
      if (!(*q.cruise_speed_mps > 0.0 && *q.cruise_speed_mps <= world2d::kMaxLinear_mps)) {
        r.fail(v, p + "cruise_speed_mps", "must lie in (0, 0.5] m/s (the Kobuki's limit)");
      }
    }
    if (const toml::node* v = t.get("start_delay_s")) {
      if (v->is_string()) {
        if (r.string(*v, p + "start_delay_s") != "any") r.fail(v, p + "start_delay_s", "must be a number of seconds or \"any\"");
        q.start_delay_any = true;
      } else {
        q.start_delay_s = r.number(*v, p + "start_delay_s");
        if (!(*q.start_delay_s >= 0.0 && *q.start_delay_s <= kMaxStartDelay_s)) {
          std::ostringstream m;
          m << "must lie in [0, " << kMaxStartDelay_s << "] s (or be \"any\"), got " << *q.start_delay_s;
          r.fail(v, p + "start_delay_s", m.str());
        }
      }
    }
    if (const toml::node* s = t.get("title")) q.title = one_line(r, *s, p + "title");
    if (const toml::node* s = t.get("description")) q.description = one_line(r, *s, p + "description");
    if (q.person_side == Side::any && q.obstacle.empty() && !q.clearance_m) {
      r.fail(&n, p + "name", "asks for nothing: give person_side, obstacle or clearance_m, or leave the scenario out");
    }
    spec.scenarios.push_back(std::move(q));
  }
  return spec;
}

}  // namespace

std::vector<double> start_delays_to_try(const ScenarioRequest& q, double paper_delay_s) {
  if (q.start_delay_s) return {*q.start_delay_s};
  std::vector<double> out{paper_delay_s};
  if (!q.start_delay_any) return out;
  std::vector<double> grid;
  const int n = static_cast<int>(std::lround(kMaxSearchedStartDelay_s / kStartDelayStep_s));
  for (int i = 0; i <= n; ++i) {
    if (i * kStartDelayStep_s != paper_delay_s) grid.push_back(i * kStartDelayStep_s);
  }
  std::stable_sort(grid.begin(), grid.end(),
                   [&](double a, double b) { return std::abs(a - paper_delay_s) < std::abs(b - paper_delay_s); });
  out.insert(out.end(), grid.begin(), grid.end());
  return out;
}

PersonaSpec parse_persona_spec(const std::string& text, const std::string& source_name, const std::string& paper_index,
                               const std::string& scenes_dir) {
  try {
    return parse_checked(text, source_name, paper_index, scenes_dir);
  } catch (const common::TomlError& e) {
    throw PersonaError(e.what());
  } catch (const world2d::SceneError& e) {
    throw PersonaError(source_name + ": " + e.what());
  }
}

PersonaSpec load_persona_spec(const std::string& path, const std::string& paper_index, const std::string& scenes_dir) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw PersonaError(path + ":0: (file): cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return parse_persona_spec(s.str(), path, paper_index, scenes_dir);
}

}  // namespace personas
