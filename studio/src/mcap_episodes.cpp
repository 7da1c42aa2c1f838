// Episodes of an MCAP log (logs/README.md topics) in the shape of an eval
// job's episodes.json, so that the page plays back both the same way.
#include <cmath>

#include "logs/mcap.h"
#include "studio_internal.h"

namespace studio {

namespace {

const char* const kTopics[] = {"/episode/start", "/episode/end", "/robot/pose", "/human/pose"};

json xy_yaw(const json& pose_in_frame) {
  const json& p = pose_in_frame.at("pose");
  const json& q = p.at("orientation");
  return {p.at("position").at("x").get<double>(), p.at("position").at("y").get<double>(),
          2.0 * std::atan2(q.at("z").get<double>(), q.at("w").get<double>())};
}

}  // namespace

json mcap_episodes(const fs::path& file) {
  logs::ReadResult read;
  try {
    logs::ReadOptions options;
    options.topics.assign(std::begin(kTopics), std::end(kTopics));
    read = logs::Reader(file).read(logs::ReadMode::indexed, options);
  } catch (const std::exception& e) {
    throw RequestError(422, file.filename().string() + ": " + e.what());
  }
  json episodes = json::array();
  json* current = nullptr;
  for (const logs::Message& m : read.messages) {
    const std::string& topic = read.channels.at(m.channel_id).topic;
    const json j = json::parse(m.data.begin(), m.data.end(), nullptr, false);
    if (j.is_discarded()) throw RequestError(422, file.filename().string() + ": a " + topic + " message is not JSON");
    if (topic == "/episode/start") {
      const json& s = j.at("robot_start");
      const json& g = j.at("goal");
      episodes.push_back({{"episode", j.at("episode_index")}, {"scene", j.at("scene")}, {"human_mode", j.at("human_mode")},
                          {"stage", j.at("stage")}, {"start", {s.at("x_m"), s.at("y_m"), s.at("yaw_rad")}},
                          {"goal", {g.at("x_m"), g.at("y_m")}}, {"robot", json::array()}, {"robot_yaw", json::array()},
                          {"human", json::array()}, {"outcome", "unfinished"}, {"collided_with", "none"}, {"steps", 0}});
      current = &episodes.back();
    } else if (current == nullptr) {
      continue;  // a message before the first episode start
    } else if (topic == "/robot/pose") {
      const json p = xy_yaw(j);
      (*current)["robot"].push_back({p[0], p[1]});
      (*current)["robot_yaw"].push_back(p[2]);
    } else if (topic == "/human/pose") {
      const json p = xy_yaw(j);
      (*current)["human"].push_back({p[0], p[1]});
    } else if (topic == "/episode/end") {
      (*current)["outcome"] = j.at("outcome");
      (*current)["steps"] = j.at("steps");
      current = nullptr;
    }
  }
  // Only episodes with poses can be drawn.
  json out = json::array();
  for (auto& e : episodes) {
    if (!e.at("robot").empty()) out.push_back(std::move(e));
  }
  return out;
}

}  // namespace studio
