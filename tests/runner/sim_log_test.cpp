// `runner sim` writes a log whose message counts follow from its episode table
// alone; the sidecar written here lets the official MCAP implementation check
// the real file (tests/logs/mcap-check).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "engine/graph.h"

namespace fs = std::filesystem;

TEST(SimLog, CountsFollowFromTheEpisodeTable) {
  const fs::path dir = PERNAV_SIM_CHECK_DIR;
  fs::remove_all(dir);
  const int depth_every = 3;
  const std::string cmd = std::string(PERNAV_RUNNER_EXE) + " sim --scenes " + PERNAV_SOURCE_DIR +
                          "/experiments/scenes --scene living_room --episodes 3 --seed 5 --human-mode 2 "
                          "--depth-every " + std::to_string(depth_every) + " --out " + dir.string() + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);

  std::istringstream csv(runner::read_file(dir / "episodes.csv"));
  std::string line;
  std::getline(csv, line);  // header
  int episodes = 0;
  uint64_t steps = 0, depth = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> cols;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cols.push_back(c);
    ASSERT_GE(cols.size(), 11u);
    const int n = std::stoi(cols[10]);
    ++episodes;
    steps += uint64_t(n);
    depth += uint64_t((n + depth_every - 1) / depth_every);
  }
  ASSERT_EQ(episodes, 3);
  const uint64_t e = uint64_t(episodes);
  // Human mode 2 walks every step; the camera transform, scene and goal come once an episode.
  const std::map<std::string, uint64_t> counts = {
      {"/action", steps},        {"/camera/depth", depth}, {"/episode/end", e},      {"/episode/start", e},
      {"/goal/pose", e},         {"/human/marker", steps}, {"/human/pose", steps},   {"/observation_hash", steps},
      {"/reward", steps},        {"/robot/pose", steps},   {"/scene", e},            {"/tf/camera", e},
      {"/tf/human", steps},      {"/tf/robot", steps}};
  nlohmann::json expect = {{"message_counts", counts},
                           {"validated_schemas",
                            {"foxglove.RawImage", "foxglove.FrameTransform", "foxglove.PoseInFrame",
                             "foxglove.SceneUpdate", "pernav.Action", "pernav.Reward", "pernav.EpisodeStart",
                             "pernav.EpisodeEnd", "pernav.ObservationHash"}}};
  runner::write_file_atomic(dir / "episodes.expect.json", expect.dump(2) + "\n");
  // Only the log goes to the check.
  for (const auto& f : fs::directory_iterator(dir)) {
    const std::string ext = f.path().extension().string();
    if (ext != ".mcap" && f.path().filename() != "episodes.expect.json") fs::remove(f.path());
  }
}
