// The studio's HTTP API: scenes, scenarios and demonstrations read through
// the pipeline's own loaders, the live check (demos::drive and
// demos::rejection), saving into experiments/demonstrations, the depth
// preview (raycast::DepthCamera) and training and playback.
#include <httplib.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <memory>
#include <regex>

#include "common/hash.h"
#include "raycast/raycast.h"
#include "studio_internal.h"
#include "world2d/world2d.h"

namespace studio {

namespace {

json points_json(const world2d::Polygon& p) {
  json a = json::array();
  for (const auto& v : p) a.push_back({v.x, v.y});
  return a;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw RequestError(404, p.filename().string() + ": cannot be read");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Scenes and their cameras, loaded once; the camera is not thread-safe and
// the server answers on several threads, hence the lock around both.
class SceneCache {
 public:
  explicit SceneCache(fs::path dir) : dir_(std::move(dir)) {}
  const world2d::Scene& scene(const std::string& name) {
    std::lock_guard lock(mutex_);
    return entry(name).scene;
  }
  std::vector<float> render(const std::string& name, const world2d::Pose2& pose, const raycast::HumanInView& human,
                            raycast::CameraSpec* spec) {
    std::lock_guard lock(mutex_);
    Entry& e = entry(name);
    if (!e.camera) e.camera = std::make_unique<raycast::DepthCamera>(e.scene);
    *spec = e.camera->spec();
    return e.camera->render(pose, human);
  }

 private:
  struct Entry {
    world2d::Scene scene;
    std::unique_ptr<raycast::DepthCamera> camera;
  };
  Entry& entry(const std::string& name) {
    auto it = entries_.find(name);
    if (it != entries_.end()) return it->second;
    if (!fs::exists(dir_ / (name + ".toml"))) throw RequestError(404, "no scene '" + name + "' in " + dir_.string());
    try {
      return entries_[name] = Entry{world2d::load_scene_by_name(dir_.string(), name), nullptr};
    } catch (const std::exception& e) {
      throw RequestError(422, e.what());
    }
  }
  fs::path dir_;
  std::mutex mutex_;
  std::map<std::string, Entry> entries_;
};

json scene_json(const world2d::Scene& s) {
  json walls = json::array(), furniture = json::array(), rooms = json::array(), doors = json::array();
  for (const auto& w : s.walls) walls.push_back(points_json(w.footprint));
  for (const auto& f : s.furniture) furniture.push_back({{"name", f.name}, {"footprint", points_json(f.footprint)}, {"height_m", f.height_m}});
  for (const auto& r : s.rooms) rooms.push_back({{"name", r.name}, {"area", points_json(r.area)}});
  for (const auto& d : s.doors) doors.push_back({{"name", d.name}, {"center", {d.center.x, d.center.y}}, {"width_m", d.width_m}});
  return {{"name", s.name}, {"outline", points_json(s.outline)}, {"walls", walls}, {"furniture", furniture},
          {"rooms", rooms}, {"doors", doors}, {"robot_radius_m", world2d::kRobotRadius_m},
          {"human_radius_m", world2d::kHumanRadius_m}};
}

json scenario_json(const demos::Scenario& s) {
  return {{"name", s.name}, {"scene", s.scene}, {"title", s.title}, {"description", s.description},
          {"human", s.human_static ? "static" : "dynamic"}, {"showcased", s.showcased}, {"files", s.files}};
}

json body_json(const httplib::Request& req) {
  try {
    json j = json::parse(req.body);
    if (!j.is_object()) throw RequestError(400, "the request body must be a JSON object");
    return j;
  } catch (const json::parse_error& e) {
    throw RequestError(400, std::string("malformed JSON: ") + e.what());
  }
}

// The first offending time and place of a rejection message: "t=T s" and the
// last "at (x, y)" in it, else the driven robot at that time.
json where_of(const std::string& message, const demos::DrivenDemonstration* driven) {
  static const std::regex time_re(R"(t=(-?[0-9.]+) s)");
  static const std::regex place_re(R"(at \((-?[0-9.]+), (-?[0-9.]+)\))");
  std::smatch m;
  json where = json::object();
  if (std::regex_search(message, m, time_re)) where["t_s"] = std::stod(m[1]);
  std::optional<world2d::Vec2> place;
  for (auto it = std::sregex_iterator(message.begin(), message.end(), place_re); it != std::sregex_iterator(); ++it) {
    place = world2d::Vec2{std::stod((*it)[1]), std::stod((*it)[2])};
  }
  if (!place && driven != nullptr && !driven->steps.empty()) {
    const double t = where.value("t_s", driven->steps.back().t_s);
    const auto& st = *std::min_element(driven->steps.begin(), driven->steps.end(), [&](const auto& a, const auto& b) {
      return std::abs(a.t_s + 0.1 - t) < std::abs(b.t_s + 0.1 - t);
    });
    place = world2d::Vec2{st.robot_after.x, st.robot_after.y};
  }
  if (place) where["place"] = {place->x, place->y};
  return where;
}

struct Checked {
  json result;
  std::optional<demos::Demonstration> demo;  // set when it parsed
  bool accepted = false;
};

json driven_json(const demos::Demonstration& demo, const demos::DrivenDemonstration& dr, const world2d::Scene& scene) {
  json steps = json::array();
  double v_max = 0, w_max = 0, clearance = 1e300;
  for (const auto& st : dr.steps) {
    json s = {st.t_s, st.robot.x, st.robot.y, st.robot.yaw};
    if (st.human_present) s.push_back(st.human.x), s.push_back(st.human.y);
    steps.push_back(s);
    v_max = std::max(v_max, std::abs(st.command.v_mps));
    w_max = std::max(w_max, std::abs(st.command.omega_rps));
    clearance = std::min(clearance, world2d::distance_to_obstacles(scene, {st.robot_after.x, st.robot_after.y}) - world2d::kRobotRadius_m);
  }
  if (!dr.steps.empty()) {
    const auto& last = dr.steps.back();
    json s = {last.t_s + world2d::kControlDt_s, last.robot_after.x, last.robot_after.y, last.robot_after.yaw};
    if (last.human_present) s.push_back(last.human_after.x), s.push_back(last.human_after.y);
    steps.push_back(s);
  }
  json spline = json::array();
  for (const auto& p : demo.path.sampled(0.05)) spline.push_back({p.x, p.y});
  return {{"steps", steps}, {"spline", spline}, {"length_m", demo.path.length_m()},
          {"duration_s", dr.profile_duration_s}, {"max_v_mps", v_max}, {"max_omega_rps", w_max},
          {"limit_v_mps", world2d::kMaxLinear_mps}, {"limit_omega_rps", world2d::kMaxAngular_rps},
          {"min_clearance_m", dr.steps.empty() ? 0.0 : clearance},
          {"min_human_distance_m", dr.min_human_distance_m}, {"max_path_deviation_m", dr.max_path_deviation_m},
          {"limit_path_deviation_m", demos::kMaxPathDeviation_m},
          {"reached_goal", dr.termination == world2d::Termination::goal}};
}

// Bounds that keep one request's work small: the speed profile's grid and the
// human's sampling grow with the path's length and the human's last time.
constexpr size_t kMaxPoints = 200;
constexpr double kMaxHumanTime_s = 120.0;

void check_bounds(const world2d::Scene& scene, const json& demo) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& v : scene.outline) x0 = std::min(x0, v.x), y0 = std::min(y0, v.y), x1 = std::max(x1, v.x), y1 = std::max(y1, v.y);
  auto inside = [&](double x, double y, const std::string& key) {
    if (!(x >= x0 && x <= x1 && y >= y0 && y <= y1)) throw RequestError(422, key + " lies outside the floor plan of '" + scene.name + "'");
  };
  const json& path = demo.at("robot").at("path");
  if (path.size() > kMaxPoints) throw RequestError(422, "robot.path: more than " + std::to_string(kMaxPoints) + " points");
  for (size_t i = 0; i < path.size(); ++i) inside(path[i][0].get<double>(), path[i][1].get<double>(), "robot.path[" + std::to_string(i) + "]");
  const json& human = demo.at("human");
  if (human.contains("position")) {
    inside(human.at("position")[0].get<double>(), human.at("position")[1].get<double>(), "human.position");
    return;
  }
  const json& t = human.at("trajectory");
  if (t.size() > kMaxPoints) throw RequestError(422, "human.trajectory: more than " + std::to_string(kMaxPoints) + " points");
  for (size_t i = 0; i < t.size(); ++i) {
    const std::string key = "human.trajectory[" + std::to_string(i) + "]";
    if (t[i][0].get<double>() > kMaxHumanTime_s) throw RequestError(422, key + ": the studio takes times up to " + std::to_string(int(kMaxHumanTime_s)) + " s");
    inside(t[i][1].get<double>(), t[i][2].get<double>(), key);
  }
}

Checked check(SceneCache& scenes, const json& demo_json, const std::string& source_name) {
  Checked c;
  // Types first (400 naming the key), then the bounds against the scene.
  const std::string text = demonstration_toml(demo_json);
  check_bounds(scenes.scene(sanitized_name(demo_json.at("scene"), "scene")), demo_json);
  c.result = {{"text", text}};
  auto reject = [&](const std::string& message, const demos::DrivenDemonstration* driven) {
    c.result["ok"] = false;
    c.result["message"] = message;
    c.result["where"] = where_of(message, driven);
  };
  try {
    c.demo = demos::parse_demonstration(text, source_name);
  } catch (const demos::DemonstrationError& e) {
    reject(e.what(), nullptr);
    return c;
  }
  const world2d::Scene& scene = scenes.scene(sanitized_name(demo_json.at("scene"), "scene"));
  demos::DrivenDemonstration driven;
  try {
    driven = demos::drive(*c.demo, scene);
  } catch (const demos::DemonstrationError& e) {
    reject(e.what(), nullptr);
    return c;
  }
  c.result.update(driven_json(*c.demo, driven, scene));
  const std::string why = demos::rejection(*c.demo, driven, scene);
  if (!why.empty()) {
    reject(why, &driven);
    return c;
  }
  c.result["ok"] = true;
  c.result["message"] = "the pipeline accepts this demonstration";
  c.accepted = true;
  return c;
}

// Saving: checks, never overwrites unasked, adds the file to the index.
json save(SceneCache& scenes, const Folders& f, std::mutex& write_mutex, const json& body) {
  const std::string file = sanitized_name(body.value("file", json()), "file") + ".toml";
  if (!body.contains("demo")) throw RequestError(400, "demo: missing");
  const json& demo = body.at("demo");
  if (!demo.is_object()) throw RequestError(400, "demo: expected an object");
  const std::string scenario = sanitized_name(demo.value("scenario", json()), "scenario");
  sanitized_name(demo.value("scene", json()), "scene");
  const fs::path target = f.demonstrations / file;
  Checked c = check(scenes, demo, "demonstrations/" + file);
  if (!c.accepted) throw RequestError(422, "not saved: " + c.result.at("message").get<std::string>());

  std::lock_guard lock(write_mutex);
  std::vector<demos::Scenario> index = demos::load_index(f.index.string());
  auto entry = std::find_if(index.begin(), index.end(), [&](const auto& s) { return s.name == scenario; });
  std::string index_text = read_text(f.index);
  bool listed = false;
  if (entry != index.end()) {
    if (entry->scene != c.demo->scene) throw RequestError(422, "scenario '" + scenario + "' is in scene '" + entry->scene + "', not '" + c.demo->scene + "'");
    if (entry->human_static != c.demo->human_is_static()) {
      throw RequestError(422, "scenario '" + scenario + "' has a " + (entry->human_static ? "standing" : "walking") + " human");
    }
    listed = std::find(entry->files.begin(), entry->files.end(), file) != entry->files.end();
    if (!listed) index_text = index_with_file(index_text, scenario, file);
  } else {
    demos::Scenario s;
    s.name = scenario;
    s.scene = c.demo->scene;
    const json title = body.value("title", json());
    if (!title.is_string() || title.get<std::string>().empty()) throw RequestError(400, "title: a new scenario needs a title");
    s.title = title.get<std::string>();
    s.description = c.demo->description;
    s.human_static = c.demo->human_is_static();
    s.files = {file};
    index_text = index_with_scenario(index_text, s);
  }
  json out = {{"file", file}, {"scenario", scenario}};
  if (fs::exists(target)) {
    const demos::Demonstration existing = demos::load_demonstration(target.string());
    if (same_demonstration(existing, *c.demo)) {
      // Unchanged: the file keeps its bytes (and its comments).
      out["written"] = false;
      out["message"] = file + " is unchanged";
    } else if (body.value("overwrite", false) != true) {
      throw RequestError(409, file + " exists; save again with overwrite to replace it");
    }
  }
  if (!out.contains("written")) {
    demos::write_file_atomically(target.string(), c.result.at("text").get<std::string>());
    out["written"] = true;
    out["message"] = "saved " + file;
  }
  if (entry == index.end() || !listed) {
    // The new index is read back before it replaces the old one.
    const fs::path trial = f.index.string() + ".studio.tmp";
    demos::write_file_atomically(trial.string(), index_text);
    try {
      demos::load_index(trial.string());
    } catch (...) {
      fs::remove(trial);
      throw;
    }
    fs::rename(trial, f.index);
    out["message"] = out["message"].get<std::string>() + "; index lists it under '" + scenario + "'";
  }
  return out;
}

json depth(SceneCache& scenes, const json& body) {
  const std::string name = sanitized_name(body.value("scene", json()), "scene");
  auto num = [&](const char* key) {
    if (!body.contains(key) || !body.at(key).is_number()) throw RequestError(400, std::string(key) + ": expected a number");
    return body.at(key).get<double>();
  };
  const world2d::Pose2 pose{num("x"), num("y"), num("yaw")};
  raycast::HumanInView human;
  if (body.contains("human") && !body.at("human").is_null()) {
    const json& h = body.at("human");
    if (!h.is_array() || h.size() != 2 || !h[0].is_number() || !h[1].is_number()) throw RequestError(400, "human: expected [x, y] or null");
    human = {true, h[0].get<double>(), h[1].get<double>()};
  }
  raycast::CameraSpec spec;
  const std::vector<float> frame = scenes.render(name, pose, human, &spec);
  return {{"width", spec.width}, {"height", spec.height}, {"max_range_m", spec.max_range_m}, {"hfov_deg", spec.hfov_deg},
          {"hash", common::to_hex(common::xxh64_span(std::span<const float>(frame)))}, {"depth_m", frame}};
}

void reply(httplib::Response& res, const json& j) { res.set_content(j.dump(), "application/json"); }

// Every handler's errors become a 4xx with a message; nothing escapes to httplib.
template <class F>
httplib::Server::Handler guarded(F f) {
  return [f](const httplib::Request& req, httplib::Response& res) {
    try {
      reply(res, f(req));
    } catch (const RequestError& e) {
      res.status = e.status;
      reply(res, {{"error", e.what()}});
    } catch (const demos::DemonstrationError& e) {
      res.status = 422;
      reply(res, {{"error", e.what()}});
    } catch (const json::exception& e) {
      res.status = 400;  // a value of the wrong type in the request
      reply(res, {{"error", std::string("bad request: ") + e.what()}});
    } catch (const std::exception& e) {
      res.status = 500;
      reply(res, {{"error", e.what()}});
    }
  };
}

std::string param(const httplib::Request& req, const char* key) {
  if (!req.has_param(key)) throw RequestError(400, std::string("query parameter '") + key + "' missing");
  return req.get_param_value(key);
}

}  // namespace

void add_api_routes(httplib::Server& server, const Folders& f, Training& training) {
  auto scenes = std::make_shared<SceneCache>(f.scenes);
  auto write_mutex = std::make_shared<std::mutex>();
  server.Get("/api/scenes", guarded([f](const httplib::Request&) { return json(world2d::list_scene_names(f.scenes.string())); }));
  server.Get("/api/scene", guarded([scenes](const httplib::Request& req) {
    return scene_json(scenes->scene(sanitized_name(param(req, "name"), "scene")));
  }));
  server.Get("/api/scenarios", guarded([f](const httplib::Request&) {
    json out = json::array();
    for (const auto& s : demos::load_index(f.index.string())) out.push_back(scenario_json(s));
    return out;
  }));
  server.Get("/api/demonstration", guarded([f](const httplib::Request& req) {
    std::string file = param(req, "file");
    if (file.size() > 5 && file.ends_with(".toml")) file.resize(file.size() - 5);
    file = sanitized_name(file, "file");
    const fs::path p = f.demonstrations / (file + ".toml");
    if (!fs::exists(p)) throw RequestError(404, "no demonstration " + file + ".toml");
    return json{{"file", file}, {"demo", demonstration_json(demos::load_demonstration(p.string()))}, {"text", read_text(p)}};
  }));
  server.Post("/api/check", guarded([scenes](const httplib::Request& req) {
    const json body = body_json(req);
    return check(*scenes, body.value("demo", json()), "(drawn demonstration)").result;
  }));
  server.Post("/api/save", guarded([scenes, f, write_mutex](const httplib::Request& req) {
    return save(*scenes, f, *write_mutex, body_json(req));
  }));
  server.Post("/api/depth", guarded([scenes](const httplib::Request& req) { return depth(*scenes, body_json(req)); }));
  server.Post("/api/train", guarded([&training](const httplib::Request& req) {
    const json body = body_json(req);
    const std::string name = sanitized_name(body.value("name", json()), "name");
    std::vector<std::string> use;
    const json list = body.value("scenarios", json());
    if (!list.is_array() || list.empty()) throw RequestError(400, "scenarios: expected a list of scenario names");
    for (const auto& s : list) use.push_back(sanitized_name(s, "scenario"));
    return training.start(name, use);
  }));
  server.Get("/api/train", guarded([&training](const httplib::Request& req) {
    const std::string since = req.has_param("since") ? req.get_param_value("since") : "0";
    if (since.empty() || since.size() > 9 || since.find_first_not_of("0123456789") != std::string::npos) {
      throw RequestError(400, "since: expected a line number");
    }
    return training.status(std::stoul(since));
  }));
  server.Get("/api/runs", guarded([f](const httplib::Request&) { return list_runs(f); }));
  server.Get("/api/episodes", guarded([f](const httplib::Request& req) {
    return run_episodes(f, param(req, "run"), req.has_param("stage") ? req.get_param_value("stage") : "eval", param(req, "job"));
  }));
}

}  // namespace studio
