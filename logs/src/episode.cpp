#include "logs/episode.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/hash.h"

namespace logs::episode {

using nlohmann::json;

namespace {

// Compact JSON schemas: the field names and types of @foxglove/schemas 2.1.0
// (descriptions left out; Foxglove picks the decoder by the schema name), and
// our own records. The Node check validates messages against the package's
// full schemas, so a field missing here would be caught there.
#define PERNAV_TIME R"({"type":"object","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}},"required":["sec","nsec"]})"
#define PERNAV_VEC3 R"({"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}},"required":["x","y","z"]})"
#define PERNAV_QUAT R"({"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}},"required":["x","y","z","w"]})"
#define PERNAV_COLOR R"({"type":"object","properties":{"r":{"type":"number"},"g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}},"required":["r","g","b","a"]})"
#define PERNAV_POSE R"({"type":"object","properties":{"position":)" PERNAV_VEC3 R"(,"orientation":)" PERNAV_QUAT R"(},"required":["position","orientation"]})"

constexpr std::string_view kSchemaRawImage =
    R"({"title":"foxglove.RawImage","type":"object","properties":{"timestamp":)" PERNAV_TIME
    R"(,"frame_id":{"type":"string"},"width":{"type":"integer","minimum":0},"height":{"type":"integer","minimum":0},"encoding":{"type":"string"},"step":{"type":"integer","minimum":0},"data":{"type":"string","contentEncoding":"base64"}},"required":["timestamp","frame_id","width","height","encoding","step","data"]})";
constexpr std::string_view kSchemaFrameTransform =
    R"({"title":"foxglove.FrameTransform","type":"object","properties":{"timestamp":)" PERNAV_TIME
    R"(,"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":)" PERNAV_VEC3
    R"(,"rotation":)" PERNAV_QUAT R"(},"required":["timestamp","parent_frame_id","child_frame_id","translation","rotation"]})";
constexpr std::string_view kSchemaPoseInFrame =
    R"({"title":"foxglove.PoseInFrame","type":"object","properties":{"timestamp":)" PERNAV_TIME
    R"(,"frame_id":{"type":"string"},"pose":)" PERNAV_POSE R"(},"required":["timestamp","frame_id","pose"]})";
constexpr std::string_view kSchemaSceneUpdate =
    R"({"title":"foxglove.SceneUpdate","type":"object","properties":{"deletions":{"type":"array","items":{"type":"object","properties":{"timestamp":)" PERNAV_TIME
    R"(,"type":{"type":"integer","enum":[0,1]},"id":{"type":"string"}},"required":["timestamp","type","id"]}},"entities":{"type":"array","items":{"type":"object","properties":{"timestamp":)" PERNAV_TIME
    R"(,"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer","minimum":0,"maximum":999999999}},"required":["sec","nsec"]},"frame_locked":{"type":"boolean"},"metadata":{"type":"array","items":{"type":"object","properties":{"key":{"type":"string"},"value":{"type":"string"}},"required":["key","value"]}},"arrows":{"type":"array"},"cubes":{"type":"array","items":{"type":"object","properties":{"pose":)" PERNAV_POSE
    R"(,"size":)" PERNAV_VEC3 R"(,"color":)" PERNAV_COLOR R"(},"required":["pose","size","color"]}},"spheres":{"type":"array"},"cylinders":{"type":"array","items":{"type":"object","properties":{"pose":)" PERNAV_POSE
    R"(,"size":)" PERNAV_VEC3 R"(,"bottom_scale":{"type":"number"},"top_scale":{"type":"number"},"color":)" PERNAV_COLOR
    R"(},"required":["pose","size","bottom_scale","top_scale","color"]}},"lines":{"type":"array"},"triangles":{"type":"array","items":{"type":"object","properties":{"pose":)" PERNAV_POSE
    R"(,"points":{"type":"array","items":)" PERNAV_VEC3 R"(},"color":)" PERNAV_COLOR R"(,"colors":{"type":"array","items":)" PERNAV_COLOR
    R"(},"indices":{"type":"array","items":{"type":"integer","minimum":0}}},"required":["pose","points","color","colors","indices"]}},"texts":{"type":"array"},"models":{"type":"array"}},"required":["timestamp","frame_id","id","lifetime","frame_locked","metadata","arrows","cubes","spheres","cylinders","lines","triangles","texts","models"]}}},"required":["deletions","entities"]})";

constexpr std::string_view kSchemaAction =
    R"({"title":"pernav.Action","type":"object","properties":{"timestamp":)" PERNAV_TIME
    R"(,"step":{"type":"integer","minimum":0},"linear":{"type":"number","minimum":-1,"maximum":1},"angular":{"type":"number","minimum":-1,"maximum":1},"v_mps":{"type":"number"},"omega_radps":{"type":"number"}},"required":["timestamp","step","linear","angular","v_mps","omega_radps"],"additionalProperties":false})";
constexpr std::string_view kSchemaReward =
    R"({"title":"pernav.Reward","type":"object","properties":{"timestamp":)" PERNAV_TIME
    R"(,"step":{"type":"integer","minimum":0},"reward":{"type":"number"}},"required":["timestamp","step","reward"],"additionalProperties":false})";
constexpr std::string_view kSchemaEpisodeStart =
    R"({"title":"pernav.EpisodeStart","type":"object","properties":{"timestamp":)" PERNAV_TIME
    R"(,"episode_index":{"type":"integer","minimum":0},"seed":{"type":"string","pattern":"^[0-9]+$"},"scene":{"type":"string"},"configuration":{"type":"string"},"stage":{"type":"string"},"human_mode":{"type":"integer","minimum":1,"maximum":5},"robot_start":{"type":"object","properties":{"x_m":{"type":"number"},"y_m":{"type":"number"},"yaw_rad":{"type":"number"}},"required":["x_m","y_m","yaw_rad"]},"goal":{"type":"object","properties":{"x_m":{"type":"number"},"y_m":{"type":"number"},"yaw_rad":{"type":"number"}},"required":["x_m","y_m","yaw_rad"]}},"required":["timestamp","episode_index","seed","scene","configuration","stage","human_mode","robot_start","goal"],"additionalProperties":false})";
constexpr std::string_view kSchemaEpisodeEnd =
    R"({"title":"pernav.EpisodeEnd","type":"object","properties":{"timestamp":)" PERNAV_TIME
    R"(,"episode_index":{"type":"integer","minimum":0},"steps":{"type":"integer","minimum":0},"outcome":{"enum":["success","collision","timeout"]},"return":{"type":"number"}},"required":["timestamp","episode_index","steps","outcome","return"],"additionalProperties":false})";
constexpr std::string_view kSchemaObservationHash =
    R"({"title":"pernav.ObservationHash","type":"object","properties":{"timestamp":)" PERNAV_TIME
    R"(,"step":{"type":"integer","minimum":0},"xxh64":{"type":"string","pattern":"^[0-9a-f]{16}$"}},"required":["timestamp","step","xxh64"],"additionalProperties":false})";
constexpr std::string_view kSchemaTrainingPoint =
    R"({"title":"pernav.TrainingPoint","type":"object","properties":{"timestamp":)" PERNAV_TIME
    R"(,"stage":{"type":"string"},"metric":{"type":"string"},"iteration":{"type":"integer","minimum":0},"value":{"type":"number"}},"required":["timestamp","stage","metric","iteration","value"],"additionalProperties":false})";

// Losses are null before the first update (JSON has no NaN).
#define PERNAV_LOSS R"({"type":["number","null"]})"
constexpr std::string_view kSchemaValidationPoint =
    R"({"title":"pernav.ValidationPoint","type":"object","properties":{"timestamp":)" PERNAV_TIME
    R"(,"step":{"type":"integer","minimum":0},"episode":{"type":"integer","minimum":0},"split":{"enum":["random","scenario"]},"episodes":{"type":"integer","minimum":0},"success":{"type":"number","minimum":0,"maximum":1},"collision":{"type":"number","minimum":0,"maximum":1},"timeout":{"type":"number","minimum":0,"maximum":1},"mean_speed_mps":{"type":"number"},"mean_return":{"type":"number"},"critic_loss":)" PERNAV_LOSS
    R"(,"actor_loss":)" PERNAV_LOSS R"(,"bc_loss":)" PERNAV_LOSS R"(,"q_mean":)" PERNAV_LOSS
    R"(},"required":["timestamp","step","episode","split","episodes","success","collision","timeout","mean_speed_mps","mean_return","critic_loss","actor_loss","bc_loss","q_mean"],"additionalProperties":false})";

#undef PERNAV_LOSS
#undef PERNAV_TIME
#undef PERNAV_VEC3
#undef PERNAV_QUAT
#undef PERNAV_COLOR
#undef PERNAV_POSE

json stamp(uint64_t time_ns) { return {{"sec", time_ns / 1000000000u}, {"nsec", time_ns % 1000000000u}}; }
json vec3(double x, double y, double z) { return {{"x", x}, {"y", y}, {"z", z}}; }
json yaw_quat(double yaw) { return {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(yaw / 2)}, {"w", std::cos(yaw / 2)}}; }
json identity_quat() { return {{"x", 0.0}, {"y", 0.0}, {"z", 0.0}, {"w", 1.0}}; }
json color(double r, double g, double b, double a) { return {{"r", r}, {"g", g}, {"b", b}, {"a", a}}; }
json pose2(const Pose2& p) { return {{"x_m", p.x_m}, {"y_m", p.y_m}, {"yaw_rad", p.yaw_rad}}; }

// An entity with every list the schema requires, empty.
json entity(uint64_t time_ns, std::string_view id, std::string_view kind) {
  return {{"timestamp", stamp(time_ns)}, {"frame_id", "world"}, {"id", id},
          {"lifetime", {{"sec", 0}, {"nsec", 0}}}, {"frame_locked", false},
          {"metadata", json::array({{{"key", "kind"}, {"value", kind}}})},
          {"arrows", json::array()}, {"cubes", json::array()}, {"spheres", json::array()},
          {"cylinders", json::array()}, {"lines", json::array()}, {"triangles", json::array()},
          {"texts", json::array()}, {"models", json::array()}};
}

std::string dump(const json& j) { return j.dump(); }

}  // namespace

std::string_view json_schema(std::string_view name) {
  static const std::map<std::string_view, std::string_view> schemas = {
      {"foxglove.RawImage", kSchemaRawImage},       {"foxglove.FrameTransform", kSchemaFrameTransform},
      {"foxglove.PoseInFrame", kSchemaPoseInFrame}, {"foxglove.SceneUpdate", kSchemaSceneUpdate},
      {"pernav.Action", kSchemaAction},             {"pernav.Reward", kSchemaReward},
      {"pernav.EpisodeStart", kSchemaEpisodeStart}, {"pernav.EpisodeEnd", kSchemaEpisodeEnd},
      {"pernav.ObservationHash", kSchemaObservationHash}, {"pernav.TrainingPoint", kSchemaTrainingPoint},
      {"pernav.ValidationPoint", kSchemaValidationPoint}};
  return schemas.at(name);
}

namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

void base64_into(std::span<const uint8_t> in, char* out) {
  size_t o = 0, i = 0;
  for (; i + 3 <= in.size(); i += 3) {
    const uint32_t v = uint32_t(in[i]) << 16 | uint32_t(in[i + 1]) << 8 | in[i + 2];
    out[o++] = kAlphabet[v >> 18];
    out[o++] = kAlphabet[(v >> 12) & 63];
    out[o++] = kAlphabet[(v >> 6) & 63];
    out[o++] = kAlphabet[v & 63];
  }
  if (i < in.size()) {
    const uint32_t v = uint32_t(in[i]) << 16 | (i + 1 < in.size() ? uint32_t(in[i + 1]) << 8 : 0);
    out[o++] = kAlphabet[v >> 18];
    out[o++] = kAlphabet[(v >> 12) & 63];
    out[o++] = i + 1 < in.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out[o++] = '=';
  }
}

}  // namespace

std::string base64(std::span<const uint8_t> in) {
  std::string out((in.size() + 2) / 3 * 4, '=');
  base64_into(in, out.data());
  return out;
}

std::string raw_image_json(uint64_t time_ns, const DepthFrame& f, std::string_view frame_id) {
  if (f.depth_mm.size() != size_t(f.width) * f.height) {
    throw std::invalid_argument("DepthFrame holds " + std::to_string(f.depth_mm.size()) + " pixels, not " +
                                std::to_string(f.width) + " x " + std::to_string(f.height));
  }
  // 16UC1 is little-endian uint16, which is the in-memory layout on x86-64.
  const std::span<const uint8_t> bytes(reinterpret_cast<const uint8_t*>(f.depth_mm.data()), f.depth_mm.size() * 2);
  // The 27 KB base64 string is written in place: going through a json value
  // would copy and escape-scan it, which dominated the writer's time.
  const json head = {{"timestamp", stamp(time_ns)}, {"frame_id", frame_id}, {"width", f.width}, {"height", f.height},
                     {"encoding", "16UC1"}, {"step", f.width * 2}, {"data", ""}};
  const std::string text = head.dump();
  const std::string_view marker = R"("data":"")";
  const size_t at = text.find(marker) + marker.size() - 1;  // between the two quotes
  const size_t b64 = (bytes.size() + 2) / 3 * 4;
  std::string out;
  out.reserve(text.size() + b64);
  out.append(text, 0, at);
  out.resize(at + b64);
  base64_into(bytes, out.data() + at);
  out.append(text, at, std::string::npos);
  return out;
}

std::string frame_transform_json(uint64_t time_ns, std::string_view parent, std::string_view child, const Pose2& p,
                                 double z_m) {
  return dump({{"timestamp", stamp(time_ns)}, {"parent_frame_id", parent}, {"child_frame_id", child},
               {"translation", vec3(p.x_m, p.y_m, z_m)}, {"rotation", yaw_quat(p.yaw_rad)}});
}

std::string camera_transform_json(uint64_t time_ns) {
  // Optical frame: z forward (base_link x), x right (-y), y down (-z).
  return dump({{"timestamp", stamp(time_ns)}, {"parent_frame_id", "base_link"}, {"child_frame_id", "camera"},
               {"translation", vec3(0, 0, kCameraHeight_m)},
               {"rotation", {{"x", -0.5}, {"y", 0.5}, {"z", -0.5}, {"w", 0.5}}}});
}

std::string pose_in_frame_json(uint64_t time_ns, std::string_view frame_id, const Pose2& p, double z_m) {
  return dump({{"timestamp", stamp(time_ns)}, {"frame_id", frame_id},
               {"pose", {{"position", vec3(p.x_m, p.y_m, z_m)}, {"orientation", yaw_quat(p.yaw_rad)}}}});
}

std::string scene_update_json(uint64_t time_ns, const std::vector<Block>& blocks) {
  json entities = json::array();
  for (const Block& b : blocks) {
    const auto& fp = b.footprint_m;
    if (fp.size() < 3) throw std::invalid_argument("block " + b.id + ": a footprint needs at least 3 points");
    // Exact extrusion of the convex footprint: top and bottom fans, two triangles per side.
    json pts = json::array();
    auto pt = [&](size_t i, double z) { pts.push_back(vec3(fp[i][0], fp[i][1], z)); };
    for (size_t i = 1; i + 1 < fp.size(); ++i) {
      pt(0, b.height_m), pt(i, b.height_m), pt(i + 1, b.height_m);
      pt(0, 0), pt(i + 1, 0), pt(i, 0);
    }
    for (size_t i = 0; i < fp.size(); ++i) {
      const size_t j = (i + 1) % fp.size();
      pt(i, 0), pt(j, 0), pt(j, b.height_m);
      pt(i, 0), pt(j, b.height_m), pt(i, b.height_m);
    }
    json e = entity(time_ns, b.id, b.kind);
    const bool wall = b.kind == "wall";
    e["triangles"].push_back({{"pose", {{"position", vec3(0, 0, 0)}, {"orientation", identity_quat()}}},
                              {"points", std::move(pts)},
                              {"color", wall ? color(0.75, 0.75, 0.78, 1) : color(0.55, 0.4, 0.25, 1)},
                              {"colors", json::array()},
                              {"indices", json::array()}});
    entities.push_back(std::move(e));
  }
  return dump({{"deletions", json::array()}, {"entities", std::move(entities)}});
}

std::string human_marker_json(uint64_t time_ns, const Pose2& h, double radius_m, double height_m) {
  json e = entity(time_ns, "human", "human");
  e["cylinders"].push_back({{"pose", {{"position", vec3(h.x_m, h.y_m, height_m / 2)}, {"orientation", yaw_quat(h.yaw_rad)}}},
                            {"size", vec3(2 * radius_m, 2 * radius_m, height_m)},
                            {"bottom_scale", 1.0},
                            {"top_scale", 1.0},
                            {"color", color(0.9, 0.3, 0.2, 0.9)}});
  return dump({{"deletions", json::array()}, {"entities", json::array({std::move(e)})}});
}

std::string action_json(uint64_t time_ns, uint32_t step, const Action& a) {
  return dump({{"timestamp", stamp(time_ns)}, {"step", step}, {"linear", a.linear}, {"angular", a.angular},
               {"v_mps", a.v_mps}, {"omega_radps", a.omega_radps}});
}

std::string reward_json(uint64_t time_ns, uint32_t step, double reward) {
  return dump({{"timestamp", stamp(time_ns)}, {"step", step}, {"reward", reward}});
}

std::string episode_start_json(uint64_t time_ns, const EpisodeStart& e) {
  // The seed is a decimal string: JSON readers lose integers above 2^53.
  return dump({{"timestamp", stamp(time_ns)}, {"episode_index", e.episode_index}, {"seed", std::to_string(e.seed)},
               {"scene", e.scene}, {"configuration", e.configuration}, {"stage", e.stage},
               {"human_mode", e.human_mode}, {"robot_start", pose2(e.robot_start)}, {"goal", pose2(e.goal)}});
}

std::string episode_end_json(uint64_t time_ns, const EpisodeEnd& e) {
  return dump({{"timestamp", stamp(time_ns)}, {"episode_index", e.episode_index}, {"steps", e.steps},
               {"outcome", e.outcome}, {"return", e.episode_return}});
}

std::string observation_hash_json(uint64_t time_ns, uint32_t step, uint64_t hash) {
  return dump({{"timestamp", stamp(time_ns)}, {"step", step}, {"xxh64", common::to_hex(hash)}});
}

std::string training_point_json(uint64_t time_ns, const TrainingPoint& p) {
  return dump({{"timestamp", stamp(time_ns)}, {"stage", p.stage}, {"metric", p.metric}, {"iteration", p.iteration},
               {"value", p.value}});
}

std::string validation_point_json(uint64_t time_ns, const ValidationPoint& p) {
  auto loss = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  return dump({{"timestamp", stamp(time_ns)}, {"step", p.step}, {"episode", p.episode}, {"split", p.split},
               {"episodes", p.episodes}, {"success", p.success}, {"collision", p.collision}, {"timeout", p.timeout},
               {"mean_speed_mps", p.mean_speed_mps}, {"mean_return", p.mean_return},
               {"critic_loss", loss(p.critic_loss)}, {"actor_loss", loss(p.actor_loss)},
               {"bc_loss", loss(p.bc_loss)}, {"q_mean", loss(p.q_mean)}});
}

EpisodeLog::EpisodeLog(Writer& writer) : w_(writer) {
  for (const TopicDef* t : {&kDepth, &kRobotTf, &kHumanTf, &kCameraTf, &kRobotPose, &kHumanPose, &kGoalPose, &kScene,
                            &kHumanMarker, &kAction, &kReward, &kEpisodeStart, &kEpisodeEnd, &kObservationHash,
                            &kTraining}) {
    const uint16_t schema = w_.add_schema(t->schema_name, "jsonschema", json_schema(t->schema_name));
    channel_[t->topic] = w_.add_channel(schema, t->topic, "json");
  }
}

void EpisodeLog::put(const TopicDef& t, uint64_t time_ns, const std::string& json_text) {
  auto [it, first] = last_time_.try_emplace(t.topic, time_ns);
  if (!first) {
    if (time_ns <= it->second) {
      throw std::logic_error("EpisodeLog: log_time " + std::to_string(time_ns) + " on " + std::string(t.topic) +
                             " does not increase (last " + std::to_string(it->second) + ")");
    }
    it->second = time_ns;
  }
  w_.write_message(channel_.at(t.topic), time_ns, json_text);
  ++counts_[std::string(t.topic)];
}

void EpisodeLog::run_info(const RunInfo& info, uint64_t time_ns) {
  w_.write(Metadata{"pernav.run",
                    {{"run_id", info.run_id},
                     {"code_version", info.code_version},
                     {"manifest_hash", info.manifest_hash},
                     {"configuration", info.configuration},
                     {"checkpoint_hash", info.checkpoint_hash},
                     {"seed", std::to_string(info.seed)}}});
  if (!info.manifest_toml.empty()) {
    w_.write(Attachment{time_ns, 0, "manifest.toml", "application/toml",
                        std::vector<uint8_t>(info.manifest_toml.begin(), info.manifest_toml.end())});
  }
  if (!info.checkpoint_hashes.empty()) {
    std::string text;
    for (const auto& h : info.checkpoint_hashes) text += h + "\n";
    w_.write(Attachment{time_ns, 0, "checkpoints.txt", "text/plain", std::vector<uint8_t>(text.begin(), text.end())});
  }
}

void EpisodeLog::start(uint64_t time_ns, const EpisodeStart& e, const std::vector<Block>& scene) {
  put(kEpisodeStart, time_ns, episode_start_json(time_ns, e));
  put(kScene, time_ns, scene_update_json(time_ns, scene));
  put(kCameraTf, time_ns, camera_transform_json(time_ns));
  put(kGoalPose, time_ns, pose_in_frame_json(time_ns, "world", e.goal));
}

void EpisodeLog::step(const Step& s) {
  const uint64_t t = s.time_ns;
  put(kRobotTf, t, frame_transform_json(t, "world", "base_link", s.robot));
  put(kRobotPose, t, pose_in_frame_json(t, "world", s.robot));
  if (s.human) {
    put(kHumanTf, t, frame_transform_json(t, "world", "human", *s.human));
    put(kHumanPose, t, pose_in_frame_json(t, "world", *s.human));
    put(kHumanMarker, t, human_marker_json(t, *s.human));
  }
  if (s.depth) put(kDepth, t, raw_image_json(t, *s.depth));
  put(kAction, t, action_json(t, s.step, s.action));
  put(kReward, t, reward_json(t, s.step, s.reward));
  put(kObservationHash, t, observation_hash_json(t, s.step, s.observation_hash));
}

void EpisodeLog::end(uint64_t time_ns, const EpisodeEnd& e) { put(kEpisodeEnd, time_ns, episode_end_json(time_ns, e)); }

void EpisodeLog::training(uint64_t time_ns, const TrainingPoint& p) { put(kTraining, time_ns, training_point_json(time_ns, p)); }

void EpisodeLog::validation(uint64_t time_ns, const ValidationPoint& p) {
  if (!channel_.count(kValidation.topic)) {
    const uint16_t schema = w_.add_schema(kValidation.schema_name, "jsonschema", json_schema(kValidation.schema_name));
    channel_[kValidation.topic] = w_.add_channel(schema, kValidation.topic, "json");
  }
  put(kValidation, time_ns, validation_point_json(time_ns, p));
}

}  // namespace logs::episode
