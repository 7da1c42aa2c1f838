#include "logs/episode_reader.h"

#include <charconv>
#include <cmath>
#include <cstring>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

namespace logs::episode {

using nlohmann::json;

namespace {

[[noreturn]] void fail(const std::string& what) { throw EpisodeReadError(what); }

const char* type_name(const json& j) {
  switch (j.type()) {
    case json::value_t::number_float: return "a float";
    case json::value_t::number_integer: return "a negative integer";
    case json::value_t::number_unsigned: return "an unsigned integer";
    case json::value_t::string: return "a string";
    case json::value_t::boolean: return "a boolean";
    case json::value_t::object: return "an object";
    case json::value_t::array: return "an array";
    case json::value_t::null: return "null";
    default: return "something else";
  }
}

const json& at(const json& j, const char* key) {
  if (!j.is_object()) fail(std::string("expected an object holding '") + key + "', got " + type_name(j));
  const auto it = j.find(key);
  if (it == j.end()) fail(std::string("missing field '") + key + "'");
  return *it;
}

double num(const json& j, const char* key) {
  const json& v = at(j, key);
  if (!v.is_number()) fail(std::string("field '") + key + "': expected a number, got " + type_name(v));
  return v.get<double>();
}

uint64_t unsigned_int(const json& j, const char* key) {
  const json& v = at(j, key);
  if (!v.is_number_unsigned()) fail(std::string("field '") + key + "': expected an unsigned integer, got " + type_name(v));
  return v.get<uint64_t>();
}

uint32_t u32(const json& j, const char* key) {
  const uint64_t v = unsigned_int(j, key);
  if (v > UINT32_MAX) fail(std::string("field '") + key + "': " + std::to_string(v) + " does not fit 32 bits");
  return uint32_t(v);
}

std::string str(const json& j, const char* key) {
  const json& v = at(j, key);
  if (!v.is_string()) fail(std::string("field '") + key + "': expected a string, got " + type_name(v));
  return v.get<std::string>();
}

const json& first(const json& array, const char* key) {
  const json& a = at(array, key);
  if (!a.is_array() || a.empty()) fail(std::string("field '") + key + "': expected a non-empty array");
  return a[0];
}

json parse(std::string_view text) {
  json j = json::parse(text.begin(), text.end(), nullptr, false);
  if (j.is_discarded()) fail("not valid JSON");
  return j;
}

// A pose as the log holds it: translation and the z, w of a yaw quaternion.
struct Placed {
  double x = 0, y = 0, z = 0, qz = 0, qw = 0;
  bool same_plane_pose(const Placed& o) const { return x == o.x && y == o.y && qz == o.qz && qw == o.qw; }
  Pose2 pose() const { return {x, y, yaw_from_quaternion(qz, qw)}; }
};

Placed placed(const json& position, const json& orientation) {
  if (num(orientation, "x") != 0 || num(orientation, "y") != 0) fail("the rotation is not about z alone");
  return {num(position, "x"), num(position, "y"), num(position, "z"), num(orientation, "z"), num(orientation, "w")};
}

Placed frame_transform(const json& j) { return placed(at(j, "translation"), at(j, "rotation")); }
Placed pose_in_frame(const json& j) { return placed(at(at(j, "pose"), "position"), at(at(j, "pose"), "orientation")); }
Placed human_marker(const json& j) {
  const json& cylinder = first(first(j, "entities"), "cylinders");
  return placed(at(at(cylinder, "pose"), "position"), at(at(cylinder, "pose"), "orientation"));
}

Pose2 pose2(const json& j) { return {num(j, "x_m"), num(j, "y_m"), num(j, "yaw_rad")}; }

uint64_t decimal(const std::string& s, const char* key) {
  uint64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size())
    fail(std::string("field '") + key + "': '" + s + "' is not a decimal unsigned integer");
  return v;
}

uint64_t hex64(const std::string& s) {
  uint64_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v, 16);
  if (s.size() != 16 || ec != std::errc() || end != s.data() + s.size())
    fail("field 'xxh64': '" + s + "' is not 16 hex digits");
  return v;
}

DepthFrame raw_image(const json& j) {
  DepthFrame f;
  f.width = u32(j, "width");
  f.height = u32(j, "height");
  if (str(j, "encoding") != "16UC1") fail("encoding '" + str(j, "encoding") + "', expected '16UC1'");
  if (unsigned_int(j, "step") != uint64_t(f.width) * 2) fail("step is not 2 bytes per pixel");
  const json& data = at(j, "data");
  if (!data.is_string()) fail(std::string("field 'data': expected a string, got ") + type_name(data));
  const std::vector<uint8_t> bytes = unbase64(data.get_ref<const std::string&>());
  if (bytes.size() != uint64_t(f.width) * f.height * 2) {
    fail("data holds " + std::to_string(bytes.size()) + " bytes, not " + std::to_string(f.width) + " x " +
         std::to_string(f.height) + " x 2");
  }
  f.depth_mm.resize(size_t(f.width) * f.height);
  std::memcpy(f.depth_mm.data(), bytes.data(), bytes.size());  // 16UC1 is little-endian, as x86-64
  return f;
}

// The inverse of scene_update_json's extrusion: the side quads come after
// the 2 (n - 2) cap triangles, and side i starts at footprint point i.
std::vector<Block> scene_update(const json& j) {
  std::vector<Block> blocks;
  for (const json& e : at(j, "entities")) {
    Block b;
    b.id = str(e, "id");
    b.kind = str(first(e, "metadata"), "value");
    const json& points = at(first(e, "triangles"), "points");
    const size_t n = (points.size() + 12) / 12;
    if (n < 3 || points.size() != 12 * n - 12) fail("block " + b.id + ": not an extruded convex footprint");
    b.height_m = num(points[0], "z");
    for (size_t i = 0; i < n; ++i) {
      const json& p = points[6 * (n - 2) + 6 * i];
      b.footprint_m.push_back({num(p, "x"), num(p, "y")});
    }
    blocks.push_back(std::move(b));
  }
  return blocks;
}

EpisodeStart episode_start(const json& j) {
  EpisodeStart e;
  e.episode_index = unsigned_int(j, "episode_index");
  e.seed = decimal(str(j, "seed"), "seed");
  e.scene = str(j, "scene");
  e.configuration = str(j, "configuration");
  e.stage = str(j, "stage");
  e.human_mode = int(unsigned_int(j, "human_mode"));
  e.robot_start = pose2(at(j, "robot_start"));
  e.goal = pose2(at(j, "goal"));
  return e;
}

EpisodeEnd episode_end(const json& j) {
  return {unsigned_int(j, "episode_index"), u32(j, "steps"), str(j, "outcome"), num(j, "return")};
}

TrainingPoint training_point(const json& j) {
  return {str(j, "stage"), str(j, "metric"), unsigned_int(j, "iteration"), num(j, "value")};
}

ValidationPoint validation_point(const json& j) {
  auto loss = [&](const char* key) { return at(j, key).is_null() ? NAN : num(j, key); };
  ValidationPoint p;
  p.step = unsigned_int(j, "step");
  p.episode = unsigned_int(j, "episode");
  p.split = str(j, "split");
  p.episodes = unsigned_int(j, "episodes");
  p.success = num(j, "success");
  p.collision = num(j, "collision");
  p.timeout = num(j, "timeout");
  p.mean_speed_mps = num(j, "mean_speed_mps");
  p.mean_return = num(j, "mean_return");
  p.critic_loss = loss("critic_loss");
  p.actor_loss = loss("actor_loss");
  p.bc_loss = loss("bc_loss");
  p.q_mean = loss("q_mean");
  return p;
}

// What one step's messages said, checked and folded when the step is complete.
struct PendingStep {
  uint64_t time_ns = 0;
  std::optional<Placed> robot_tf, robot_pose, human_tf, human_pose, human_marker;
  std::optional<DepthFrame> depth;
  std::optional<Action> action;
  std::optional<double> reward;
  std::optional<uint64_t> hash;
  std::map<std::string_view, uint32_t> step_of;  // step number per topic that carries one

  bool complete() const { return robot_tf && robot_pose && action && reward && hash; }
  LoggedStep fold(bool agreement) const {
    if (!robot_tf || !robot_pose) fail("the step lacks /tf/robot or /robot/pose");
    if (!action || !reward || !hash) fail("the step lacks its /action, /reward or /observation_hash");
    if (agreement && !robot_tf->same_plane_pose(*robot_pose)) fail("/robot/pose and /tf/robot disagree");
    const int humans = int(bool(human_tf)) + int(bool(human_pose)) + int(bool(human_marker));
    if (agreement && humans != 0 && humans != 3) fail("the human is on only some of /tf/human, /human/pose, /human/marker");
    if (agreement && human_tf &&
        (!human_tf->same_plane_pose(*human_pose) || !human_tf->same_plane_pose(*human_marker)))
      fail("/tf/human, /human/pose and /human/marker disagree");
    LoggedStep s;
    s.time_ns = time_ns;
    s.step = step_of.begin()->second;
    for (const auto& [topic, k] : step_of) {
      if (k != s.step) fail(std::string(topic) + " says step " + std::to_string(k) + ", not " + std::to_string(s.step));
    }
    s.robot = robot_tf->pose();
    if (human_tf) s.human = human_tf->pose();
    s.depth = depth;
    s.action = *action;
    s.reward = *reward;
    s.observation_hash = *hash;
    return s;
  }
};

class Decoder {
 public:
  Decoder(const std::string& file, const EpisodeReadOptions& o) : file_(file), o_(o) {}

  void message(std::string_view topic, uint64_t t, std::string_view text) {
    topic_ = topic;
    time_ = t;
    if (topic == kEpisodeStart.topic) return start(t, episode_start(parse(text)));
    if (topic == kTraining.topic) {
      out_.training.push_back({t, training_point(parse(text))});
      return;
    }
    if (topic == kValidation.topic) {
      out_.validation.push_back({t, validation_point(parse(text))});
      return;
    }
    if (out_.episodes.empty()) fail("before the first /episode/start");
    LoggedEpisode& ep = out_.episodes.back();
    if (topic == kScene.topic || topic == kCameraTf.topic || topic == kGoalPose.topic) return at_start(ep, t, text);
    if (topic == kEpisodeEnd.topic) return end(ep, t, episode_end(parse(text)));
    if (ep.end) fail("a step after the episode's /episode/end");
    if (!pending_ || pending_->time_ns != t) {
      flush();
      pending_.emplace();
      pending_->time_ns = t;
    }
    step_message(*pending_, topic, text);
  }

  // The last step of an unfinished file, or of an episode a crash cut (no
  // /episode/end, as in a file `runner recover` wrote), may have lost its
  // tail: it is dropped, not an error.
  EpisodeLogContents finish(bool complete) {
    const bool cut = !complete || (!out_.episodes.empty() && !out_.episodes.back().end);
    if (pending_ && cut && !pending_->complete()) pending_.reset();
    flush();
    return std::move(out_);
  }

  std::string where() const { return file_ + ": " + std::string(topic_) + " at log_time " + std::to_string(time_); }

 private:
  void start(uint64_t t, EpisodeStart e) {
    flush();
    LoggedEpisode ep;
    ep.start_time_ns = t;
    ep.start = std::move(e);
    out_.episodes.push_back(std::move(ep));
  }

  void at_start(LoggedEpisode& ep, uint64_t t, std::string_view text) {
    if (t != ep.start_time_ns) fail("not at its episode's start (log_time " + std::to_string(ep.start_time_ns) + ")");
    if (topic_ == kScene.topic) {
      if (o_.scene) ep.scene = scene_update(parse(text));
    } else if (topic_ == kCameraTf.topic) {
      if (o_.agreement && text != camera_transform_json(t)) fail("not the camera mounting EpisodeLog writes");
    } else if (o_.agreement && text != pose_in_frame_json(t, "world", ep.start.goal)) {
      fail("not the goal of the episode's /episode/start");
    }
  }

  void end(LoggedEpisode& ep, uint64_t t, EpisodeEnd e) {
    flush();
    if (e.episode_index != ep.start.episode_index) {
      fail("ends episode " + std::to_string(e.episode_index) + " inside episode " +
           std::to_string(ep.start.episode_index) + "'s time window");
    }
    ep.end = std::move(e);
    ep.end_time_ns = t;
  }

  void step_message(PendingStep& p, std::string_view topic, std::string_view text) {
    if (topic == kDepth.topic) {
      if (o_.depth) p.depth = raw_image(parse(text));
      return;
    }
    const json j = parse(text);
    if (topic == kRobotTf.topic) p.robot_tf = frame_transform(j);
    else if (topic == kRobotPose.topic) p.robot_pose = pose_in_frame(j);
    else if (topic == kHumanTf.topic) p.human_tf = frame_transform(j);
    else if (topic == kHumanPose.topic) p.human_pose = pose_in_frame(j);
    else if (topic == kHumanMarker.topic) p.human_marker = human_marker(j);
    else if (topic == kAction.topic) p.action = Action{num(j, "linear"), num(j, "angular"), num(j, "v_mps"), num(j, "omega_radps")};
    else if (topic == kReward.topic) p.reward = num(j, "reward");
    else if (topic == kObservationHash.topic) p.hash = hex64(str(j, "xxh64"));
    else return;  // a topic EpisodeLog does not write: not ours to judge
    if (j.contains("step")) p.step_of[topic] = u32(j, "step");
  }

  void flush() {
    if (!pending_) return;
    LoggedEpisode& ep = out_.episodes.back();
    LoggedStep s;
    try {
      s = pending_->fold(o_.agreement);
    } catch (const EpisodeReadError& e) {
      fail("the step at log_time " + std::to_string(pending_->time_ns) + ": " + e.what());
    }
    if (!ep.steps.empty() && s.step <= ep.steps.back().step) {
      fail("step " + std::to_string(s.step) + " after step " + std::to_string(ep.steps.back().step) +
           " (do two episodes share a time window?)");
    }
    ep.steps.push_back(std::move(s));
    pending_.reset();
  }

  std::string file_;
  EpisodeReadOptions o_;
  EpisodeLogContents out_;
  std::optional<PendingStep> pending_;
  std::string_view topic_;
  uint64_t time_ = 0;
};

std::optional<RunInfo> run_info(const ReadResult& r) {
  std::optional<RunInfo> info;
  for (const Metadata& m : r.metadata) {
    if (m.name != "pernav.run") continue;
    auto get = [&](const char* key) {
      const auto it = m.metadata.find(key);
      return it == m.metadata.end() ? std::string() : it->second;
    };
    info.emplace();
    info->run_id = get("run_id");
    info->code_version = get("code_version");
    info->manifest_hash = get("manifest_hash");
    info->configuration = get("configuration");
    info->checkpoint_hash = get("checkpoint_hash");
    const std::string seed = get("seed");
    info->seed = seed.empty() ? 0 : decimal(seed, "seed");
  }
  if (!info) return info;
  for (const Attachment& a : r.attachments) {
    const std::string text(a.data.begin(), a.data.end());
    if (a.name == "manifest.toml") info->manifest_toml = text;
    if (a.name != "checkpoints.txt") continue;
    std::istringstream lines(text);
    for (std::string line; std::getline(lines, line);) info->checkpoint_hashes.push_back(line);
  }
  return info;
}

}  // namespace

double yaw_from_quaternion(double z, double w) {
  const double h0 = std::atan2(z, w);
  // Half-angles are exact (a division by 2), so searching them is searching yaws.
  double below = h0, above = h0;
  for (int i = 0; i <= 16; ++i) {
    if (std::sin(below) == z && std::cos(below) == w) return 2 * below;
    if (std::sin(above) == z && std::cos(above) == w) return 2 * above;
    below = std::nextafter(below, -INFINITY);
    above = std::nextafter(above, INFINITY);
  }
  return 2 * h0;
}

std::vector<uint8_t> unbase64(std::string_view s) {
  if (s.size() % 4 != 0) fail("base64 text of " + std::to_string(s.size()) + " characters (not a multiple of 4)");
  const size_t pad = s.empty() ? 0 : s.back() != '=' ? 0 : s[s.size() - 2] == '=' ? 2 : 1;
  auto value = [&](size_t i) -> uint32_t {
    const char c = s[i];
    if (c >= 'A' && c <= 'Z') return uint32_t(c - 'A');
    if (c >= 'a' && c <= 'z') return uint32_t(c - 'a' + 26);
    if (c >= '0' && c <= '9') return uint32_t(c - '0' + 52);
    if (c == '+') return 62;
    if (c == '/') return 63;
    if (c == '=' && i >= s.size() - pad) return 0;
    fail("base64 text holds '" + std::string(1, c) + "' at " + std::to_string(i));
  };
  std::vector<uint8_t> out;
  out.reserve(s.size() / 4 * 3);
  for (size_t i = 0; i < s.size(); i += 4) {
    const uint32_t v = value(i) << 18 | value(i + 1) << 12 | value(i + 2) << 6 | value(i + 3);
    out.push_back(uint8_t(v >> 16));
    out.push_back(uint8_t(v >> 8));
    out.push_back(uint8_t(v));
  }
  out.resize(out.size() - pad);
  // base64() leaves the bits after the last byte zero; other text is not its output.
  const uint32_t last = s.empty() ? 0 : value(s.size() - 1 - pad);
  if ((pad == 1 && (last & 3)) || (pad == 2 && (last & 15))) fail("base64 text with non-zero padding bits");
  return out;
}

const Attachment* EpisodeLogContents::attachment(std::string_view name) const {
  for (const Attachment& a : attachments) {
    if (a.name == name) return &a;
  }
  return nullptr;
}

const LoggedEpisode* EpisodeLogContents::episode(uint64_t episode_index) const {
  for (const LoggedEpisode& e : episodes) {
    if (e.start.episode_index == episode_index) return &e;
  }
  return nullptr;
}

EpisodeLogContents read_episode_log(const Reader& reader, const EpisodeReadOptions& o) {
  ReadOptions ro;
  ro.check_crcs = o.check_crcs;
  ReadResult r = reader.read(o.mode, ro);
  std::map<uint16_t, std::string_view> topic;
  for (const auto& [id, ch] : r.channels) topic[id] = ch.topic;
  Decoder d(reader.name(), o);
  for (const Message& m : r.messages) {
    const auto it = topic.find(m.channel_id);
    if (it == topic.end()) continue;  // the MCAP reader has already judged the channel ids
    if (!o.depth && it->second == kDepth.topic) continue;
    const std::string_view text(reinterpret_cast<const char*>(m.data.data()), m.data.size());
    try {
      d.message(it->second, m.log_time_ns, text);
    } catch (const EpisodeReadError& e) {
      throw EpisodeReadError(d.where() + ": " + e.what());
    }
  }
  EpisodeLogContents out;
  try {
    out = d.finish(r.complete);
  } catch (const EpisodeReadError& e) {
    throw EpisodeReadError(reader.name() + ": " + e.what());
  }
  out.run = run_info(r);
  out.attachments = std::move(r.attachments);
  out.complete = r.complete;
  out.problems = std::move(r.problems);
  return out;
}

EpisodeLogContents read_episode_log(const std::filesystem::path& path, const EpisodeReadOptions& o) {
  return read_episode_log(Reader(path), o);
}

}  // namespace logs::episode
