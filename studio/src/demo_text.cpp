// The demonstration file written from the page's JSON (format:
// experiments/demos/README.md) and the index edits that list it.
#include <charconv>
#include <cmath>
#include <sstream>

#include "studio_internal.h"

namespace studio {

namespace {

// Shortest text that reads back as the same double: a loaded file re-saved
// without edits gets the same numbers.
std::string number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
      throw RequestError(400, "text must be one line without control characters");
    } else {
      out += c;
    }
  }
  return out + "\"";
}

double number_at(const json& j, const std::string& key) {
  if (!j.is_number()) throw RequestError(400, key + ": expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw RequestError(400, key + ": not finite");
  return v;
}

const json& member(const json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key)) throw RequestError(400, where + key + ": missing");
  return j.at(key);
}

std::string text_at(const json& j, const char* key, const std::string& where) {
  const json& v = member(j, key, where);
  if (!v.is_string()) throw RequestError(400, where + key + ": expected a string");
  return v.get<std::string>();
}

std::string tuple(const json& j, size_t n, const std::string& key) {
  if (!j.is_array() || j.size() != n) throw RequestError(400, key + ": expected " + std::to_string(n) + " numbers");
  std::string s = "[";
  for (size_t i = 0; i < n; ++i) s += (i ? ", " : "") + number(number_at(j[i], key + "[" + std::to_string(i) + "]"));
  return s + "]";
}

}  // namespace

std::string sanitized_name(const json& value, const std::string& what) {
  if (!value.is_string()) throw RequestError(400, what + ": expected a string");
  const std::string s = value.get<std::string>();
  bool ok = !s.empty() && s.size() <= 64 && (std::isalnum(static_cast<unsigned char>(s[0])) != 0);
  for (const char c : s) ok = ok && ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-');
  if (!ok) throw RequestError(400, what + " '" + s + "' is not a name: use 1-64 of a-z, 0-9, _ and -, starting with a letter or digit");
  return s;
}

std::string demonstration_toml(const json& demo) {
  std::ostringstream o;
  o << "# Recorded with the demonstration studio (studio/README.md).\n";
  o << "scene = " << quoted(text_at(demo, "scene", "")) << "\n";
  o << "scenario = " << quoted(text_at(demo, "scenario", "")) << "\n";
  o << "description = " << quoted(text_at(demo, "description", "")) << "\n\n[robot]\n";
  const json& robot = member(demo, "robot", "");
  const json& path = member(robot, "path", "robot.");
  if (!path.is_array()) throw RequestError(400, "robot.path: expected an array of [x, y]");
  o << "path = [";
  for (size_t i = 0; i < path.size(); ++i) o << (i ? ", " : "") << tuple(path[i], 2, "robot.path[" + std::to_string(i) + "]");
  o << "]\n";
  o << "cruise_speed_mps = " << number(number_at(member(robot, "cruise_speed_mps", "robot."), "robot.cruise_speed_mps")) << "\n";
  if (robot.contains("start_delay_s")) {
    o << "start_delay_s = " << number(number_at(robot.at("start_delay_s"), "robot.start_delay_s")) << "\n";
  }
  o << "\n[human]\n";
  const json& human = member(demo, "human", "");
  if (human.contains("position")) {
    o << "position = " << tuple(human.at("position"), 2, "human.position") << "\n";
  } else {
    const json& t = member(human, "trajectory", "human.");
    if (!t.is_array()) throw RequestError(400, "human.trajectory: expected an array of [t, x, y]");
    o << "trajectory = [\n";
    for (size_t i = 0; i < t.size(); ++i) o << "  " << tuple(t[i], 3, "human.trajectory[" + std::to_string(i) + "]") << ",\n";
    o << "]\n";
  }
  return o.str();
}

json demonstration_json(const demos::Demonstration& d) {
  json path = json::array();
  for (const auto& p : d.path.points()) path.push_back({p.x, p.y});
  json robot = {{"path", path}, {"cruise_speed_mps", d.cruise_speed_mps}};
  if (d.start_delay_s != 0.0) robot["start_delay_s"] = d.start_delay_s;
  json human;
  if (d.static_human) {
    human["position"] = {d.static_human->x, d.static_human->y};
  } else {
    json t = json::array();
    for (const auto& p : d.human->points()) t.push_back({p.t_s, p.x, p.y});
    human["trajectory"] = t;
  }
  return {{"scene", d.scene}, {"scenario", d.scenario}, {"description", d.description}, {"robot", robot}, {"human", human}};
}

bool same_demonstration(const demos::Demonstration& a, const demos::Demonstration& b) {
  auto same_points = [](const auto& p, const auto& q) {
    if (p.size() != q.size()) return false;
    for (size_t i = 0; i < p.size(); ++i) {
      if (p[i].x != q[i].x || p[i].y != q[i].y) return false;
    }
    return true;
  };
  if (a.scene != b.scene || a.scenario != b.scenario || a.description != b.description) return false;
  if (!same_points(a.path.points(), b.path.points())) return false;
  if (a.cruise_speed_mps != b.cruise_speed_mps || a.start_delay_s != b.start_delay_s) return false;
  if (a.human_is_static() != b.human_is_static()) return false;
  if (a.static_human) return a.static_human->x == b.static_human->x && a.static_human->y == b.static_human->y;
  const auto &p = a.human->points(), &q = b.human->points();
  if (!same_points(p, q)) return false;
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i].t_s != q[i].t_s) return false;
  }
  return true;
}

std::string index_with_file(const std::string& text, const std::string& scenario, const std::string& file) {
  // The scenario's `name = "..."` line, then its `files = [...]` line (one
  // line in the index's layout), where the new name goes before the `]`.
  const std::string key = "name = " + quoted(scenario);
  size_t at = text.find("\n" + key + "\n");
  if (at == std::string::npos) throw RequestError(422, "scenario '" + scenario + "' not found in the index");
  const size_t files = text.find("\nfiles = [", at);
  const size_t next_block = text.find("[[scenario]]", at);
  if (files == std::string::npos || (next_block != std::string::npos && files > next_block)) {
    throw RequestError(422, "scenario '" + scenario + "': no one-line `files = [...]` in the index to add to");
  }
  const size_t end = text.find('\n', files + 1);
  const size_t close = text.rfind(']', end);
  if (close == std::string::npos || close < files) throw RequestError(422, "scenario '" + scenario + "': `files` is not on one line");
  return text.substr(0, close) + ", " + quoted(file) + text.substr(close);
}

std::string index_with_scenario(const std::string& text, const demos::Scenario& s) {
  std::ostringstream o;
  o << text;
  if (!text.empty() && text.back() != '\n') o << "\n";
  o << "\n[[scenario]]\n";
  o << "name = " << quoted(s.name) << "\n";
  o << "scene = " << quoted(s.scene) << "\n";
  o << "title = " << quoted(s.title) << "\n";
  o << "description = " << quoted(s.description) << "\n";
  o << "human = " << (s.human_static ? "\"static\"" : "\"dynamic\"") << "\n";
  o << "showcased = false\n";
  o << "files = [";
  for (size_t i = 0; i < s.files.size(); ++i) o << (i ? ", " : "") << quoted(s.files[i]);
  o << "]\n";
  return o.str();
}

}  // namespace studio
