// Episode topics (logs/README.md lists them): plain structs -> JSON message
// bytes, in Foxglove's well-known JSON schemas where one fits (so a log opens
// in Foxglove), our own JSON schemas for the rest. log_time is simulation time
// in nanoseconds; EpisodeLog refuses a time that does not increase on a topic.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "logs/mcap.h"

namespace logs::episode {

// ---- Inputs (no dependency on world2d: the runner converts) ----
struct Pose2 {  // world frame, yaw counter-clockwise
  double x_m = 0, y_m = 0, yaw_rad = 0;
  bool operator==(const Pose2&) const = default;
};
struct Block {  // a wall or piece of furniture: convex footprint extruded to a height
  std::string id;
  std::string kind;  // "wall", "furniture", ...
  std::vector<std::array<double, 2>> footprint_m;  // convex polygon, counter-clockwise
  double height_m = 0;
  bool operator==(const Block&) const = default;
};
struct DepthFrame {
  uint32_t width = 128, height = 80;
  std::vector<uint16_t> depth_mm;  // row-major, width * height; 0 = no return
  bool operator==(const DepthFrame&) const = default;
};
struct Action {
  double linear = 0, angular = 0;    // the policy's normalized action in [-1, 1]
  double v_mps = 0, omega_radps = 0;  // what the robot was commanded
  bool operator==(const Action&) const = default;
};
struct EpisodeStart {
  uint64_t episode_index = 0;
  uint64_t seed = 0;
  std::string scene, configuration, stage;
  int human_mode = 0;  // paper section IV-C: 1..5
  Pose2 robot_start, goal;
  bool operator==(const EpisodeStart&) const = default;
};
struct EpisodeEnd {
  uint64_t episode_index = 0;
  uint32_t steps = 0;
  std::string outcome;  // "success", "collision" or "timeout"
  double episode_return = 0;
  bool operator==(const EpisodeEnd&) const = default;
};
struct Step {
  uint64_t time_ns = 0;
  uint32_t step = 0;
  Pose2 robot;
  std::optional<Pose2> human;     // absent (mode 4): no human topics this step
  const DepthFrame* depth = nullptr;  // optional
  Action action;
  double reward = 0;
  uint64_t observation_hash = 0;  // xxh64 of the observation (replay checks it)
};
struct TrainingPoint {
  std::string stage, metric;  // e.g. "td3bc", "critic_loss"
  uint64_t iteration = 0;
  double value = 0;
  bool operator==(const TrainingPoint&) const = default;
};
// One validation of a policy during training (issue 14's learning curves):
// its rates over one split of the validation episodes at environment step
// `step`, and the losses of the latest update then.
struct ValidationPoint {
  uint64_t step = 0, episode = 0;  // environment steps so far; the training episode just ended
  std::string split;               // "random" (human modes 1-4) or "scenario" (around the demonstrations)
  uint64_t episodes = 0;
  double success = 0, collision = 0, timeout = 0;  // fractions of `episodes`
  double mean_speed_mps = 0, mean_return = 0;
  double critic_loss = 0, actor_loss = 0, bc_loss = 0, q_mean = 0;
  bool operator==(const ValidationPoint&) const = default;
};
struct RunInfo {  // written as Metadata "pernav.run" and attachments
  std::string run_id, code_version, manifest_hash, configuration, checkpoint_hash;
  uint64_t seed = 0;
  std::string manifest_toml;                 // attached as "manifest.toml" when not empty
  std::vector<std::string> checkpoint_hashes;  // attached as "checkpoints.txt" when not empty
  bool operator==(const RunInfo&) const = default;
};

// ---- Topics and their schemas ----
struct TopicDef {
  std::string_view topic;
  std::string_view schema_name;  // "foxglove.X" or "pernav.X"
};
inline constexpr TopicDef kDepth{"/camera/depth", "foxglove.RawImage"};
inline constexpr TopicDef kRobotTf{"/tf/robot", "foxglove.FrameTransform"};   // world -> base_link
inline constexpr TopicDef kHumanTf{"/tf/human", "foxglove.FrameTransform"};   // world -> human
inline constexpr TopicDef kCameraTf{"/tf/camera", "foxglove.FrameTransform"}; // base_link -> camera (episode start)
inline constexpr TopicDef kRobotPose{"/robot/pose", "foxglove.PoseInFrame"};
inline constexpr TopicDef kHumanPose{"/human/pose", "foxglove.PoseInFrame"};
inline constexpr TopicDef kGoalPose{"/goal/pose", "foxglove.PoseInFrame"};
inline constexpr TopicDef kScene{"/scene", "foxglove.SceneUpdate"};           // walls and furniture (episode start)
inline constexpr TopicDef kHumanMarker{"/human/marker", "foxglove.SceneUpdate"};
inline constexpr TopicDef kAction{"/action", "pernav.Action"};
inline constexpr TopicDef kReward{"/reward", "pernav.Reward"};
inline constexpr TopicDef kEpisodeStart{"/episode/start", "pernav.EpisodeStart"};
inline constexpr TopicDef kEpisodeEnd{"/episode/end", "pernav.EpisodeEnd"};
inline constexpr TopicDef kObservationHash{"/observation_hash", "pernav.ObservationHash"};
inline constexpr TopicDef kTraining{"/training", "pernav.TrainingPoint"};
// Registered by the first validation written: logs without one keep their bytes.
inline constexpr TopicDef kValidation{"/training/validation", "pernav.ValidationPoint"};

// JSON schema text (encoding "jsonschema") for a schema name above; throws
// std::out_of_range for an unknown name.
std::string_view json_schema(std::string_view schema_name);

inline constexpr double kCameraHeight_m = 0.45;
inline constexpr double kHumanRadius_m = 0.25, kHumanHeight_m = 1.75;

// ---- Messages (JSON text, message encoding "json") ----
std::string raw_image_json(uint64_t time_ns, const DepthFrame& frame, std::string_view frame_id = "camera");
std::string frame_transform_json(uint64_t time_ns, std::string_view parent, std::string_view child, const Pose2& pose,
                                 double z_m = 0);
std::string camera_transform_json(uint64_t time_ns);  // base_link -> optical frame (z forward, y down)
std::string pose_in_frame_json(uint64_t time_ns, std::string_view frame_id, const Pose2& pose, double z_m = 0);
std::string scene_update_json(uint64_t time_ns, const std::vector<Block>& blocks);  // exact extrusions as triangle lists
std::string human_marker_json(uint64_t time_ns, const Pose2& human, double radius_m = kHumanRadius_m,
                              double height_m = kHumanHeight_m);
std::string action_json(uint64_t time_ns, uint32_t step, const Action& a);
std::string reward_json(uint64_t time_ns, uint32_t step, double reward);
std::string episode_start_json(uint64_t time_ns, const EpisodeStart& e);
std::string episode_end_json(uint64_t time_ns, const EpisodeEnd& e);
std::string observation_hash_json(uint64_t time_ns, uint32_t step, uint64_t hash);
std::string training_point_json(uint64_t time_ns, const TrainingPoint& p);
std::string validation_point_json(uint64_t time_ns, const ValidationPoint& p);

std::string base64(std::span<const uint8_t> bytes);

// Registers every episode topic on a writer and writes steps through the
// helpers above. Invariant: log_time strictly increases on every topic.
class EpisodeLog {
 public:
  explicit EpisodeLog(Writer& writer);
  void run_info(const RunInfo& info, uint64_t time_ns = 0);
  void start(uint64_t time_ns, const EpisodeStart& e, const std::vector<Block>& scene);
  void step(const Step& s);
  void end(uint64_t time_ns, const EpisodeEnd& e);
  void training(uint64_t time_ns, const TrainingPoint& p);
  void validation(uint64_t time_ns, const ValidationPoint& p);
  // Messages written per topic so far (the Node check compares these).
  const std::map<std::string, uint64_t>& message_counts() const { return counts_; }

 private:
  void put(const TopicDef& t, uint64_t time_ns, const std::string& json);
  Writer& w_;
  std::map<std::string_view, uint16_t> channel_;
  std::map<std::string_view, uint64_t> last_time_;
  std::map<std::string, uint64_t> counts_;
};

}  // namespace logs::episode
