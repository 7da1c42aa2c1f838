// Replay on the ci manifest's run (fixture ci_run): every episode of every
// log of every stage re-creates bit for bit, and a copy of a log of each
// stage with one message changed, added or removed is named by its step,
// topic and field. The copies are written into a mirror of the run folder
// (its job files, the rewritten log), so the run itself is never touched and
// replay still finds the job's inputs through the job file.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>

#include <nlohmann/json.hpp>

#include "engine/graph.h"
#include "logs/episode_reader.h"
#include "logs/mcap.h"
#include "pipeline/replay.h"

namespace fs = std::filesystem;
using nlohmann::json;
namespace episode_log = logs::episode;

namespace {

const fs::path kRun = PERNAV_CI_RUN_DIR;
const fs::path kMirror = fs::path(PERNAV_TEST_WORK_DIR) / "replay-mirror";
const std::vector<std::string> kStages = {"datactl", "sim", "demos", "train", "eval"};

std::vector<fs::path> logs_of(const std::string& stage) {
  std::vector<fs::path> out;
  if (!fs::exists(kRun / "artifacts" / stage)) return out;
  for (const auto& e : fs::directory_iterator(kRun / "artifacts" / stage)) {
    if (fs::exists(e.path() / "episodes.mcap")) out.push_back(e.path() / "episodes.mcap");
  }
  std::sort(out.begin(), out.end());
  return out;
}

size_t data_rows(const fs::path& csv) {
  const std::string text = runner::read_file(csv);
  return size_t(std::count(text.begin(), text.end(), '\n')) - 1;  // less the header
}

// The episode count of a log from its job's own episode table, which the
// stage writes apart from the log.
size_t tabled_episodes(const fs::path& log, const std::string& stage) {
  const fs::path dir = log.parent_path();
  if (stage == "eval") return json::parse(runner::read_file(dir / "episodes.json")).size();
  return data_rows(dir / (stage == "demos" ? "demos.csv" : "episodes.csv"));
}

int left_out(const runner::ReplayResult& r, const std::string& topic) {
  for (const auto& l : r.left_out) {
    if (l.topic == topic) return l.messages;
  }
  return 0;
}

TEST(CiReplay, EveryEpisodeOfEveryLogOfEveryStageIsBitExact) {
  for (const std::string& stage : kStages) {
    const std::vector<fs::path> logs = logs_of(stage);
    ASSERT_FALSE(logs.empty()) << "no " << stage << " log in " << kRun;
    for (const fs::path& log : logs) {
      const std::vector<runner::ReplayResult> results = runner::replay_every_episode(log);
      EXPECT_EQ(results.size(), tabled_episodes(log, stage)) << log;
      int validations = 0, followed = 0;
      for (size_t i = 0; i < results.size(); ++i) {
        const runner::ReplayResult& r = results[i];
        EXPECT_TRUE(r.bit_exact) << log << " episode " << r.episode << ": step " << r.first_differing_step << " "
                                 << r.topic << " (" << r.field << "): " << r.detail;
        EXPECT_GT(r.messages_compared, 0) << log << " episode " << r.episode;
        validations += left_out(r, "/training/validation");
        followed += i + 1 < results.size() && left_out(r, "/training/validation") > 0;
      }
      if (stage == "train") {
        // Every validation point is counted once, and one (ci.toml validates
        // after step 200 of 300) follows an episode that is not the log's
        // last: its messages lie in that episode's window, at its last step.
        EXPECT_EQ(size_t(validations), data_rows(log.parent_path() / "validation.csv")) << log;
        EXPECT_GT(followed, 0) << log << ": no episode that a validation follows was replayed";
      } else {
        EXPECT_EQ(validations, 0) << log;
      }
    }
  }
}

// A copy of `log` in the mirror run folder, its messages passed through
// `edit` (which may change, drop or add to them).
using Messages = std::vector<logs::Message>;
fs::path rewrite(const fs::path& log, const std::string& name,
                 const std::function<void(Messages&, const std::map<std::string, uint16_t>&)>& edit) {
  const fs::path artifact = log.parent_path();
  const std::string stage = artifact.parent_path().filename().string();
  const fs::path out_dir = kMirror / "artifacts" / stage / artifact.filename();
  fs::create_directories(out_dir);
  fs::create_directories(kMirror / "jobs");
  const fs::path job_file = kRun / "jobs" / (artifact.filename().string() + ".json");
  fs::copy_file(job_file, kMirror / "jobs" / job_file.filename(), fs::copy_options::overwrite_existing);

  logs::ReadResult all = logs::Reader(log).read(logs::ReadMode::indexed);
  std::map<std::string, uint16_t> channel;
  for (const auto& [id, c] : all.channels) channel[c.topic] = id;
  edit(all.messages, channel);
  std::stable_sort(all.messages.begin(), all.messages.end(),
                   [](const logs::Message& a, const logs::Message& b) { return a.log_time_ns < b.log_time_ns; });
  const fs::path out = out_dir / (name + ".mcap");
  logs::Writer w(out);
  for (const auto& [id, s] : all.schemas) w.write(s);
  for (const auto& [id, c] : all.channels) w.write(c);
  for (const auto& a : all.attachments) w.write(a);
  for (const auto& m : all.metadata) w.write(m);
  for (const auto& m : all.messages) w.write(m);
  w.close();
  return out;
}

// The message of `topic` at `time_ns`: exactly one must exist.
logs::Message& message_at(Messages& ms, uint16_t channel, uint64_t time_ns) {
  logs::Message* found = nullptr;
  for (logs::Message& m : ms) {
    if (m.channel_id != channel || m.log_time_ns != time_ns) continue;
    EXPECT_EQ(found, nullptr) << "two messages at " << time_ns;
    found = &m;
  }
  if (!found) throw std::runtime_error("no message on channel " + std::to_string(channel) + " at " + std::to_string(time_ns));
  return *found;
}

void change_json(logs::Message& m, const std::function<void(json&)>& change) {
  json j = json::parse(m.data.begin(), m.data.end());
  change(j);
  const std::string text = j.dump();
  m.data.assign(text.begin(), text.end());
}

// One value of a topic's message changed, and the field replay must name.
struct Change {
  std::string topic;
  std::string field;
  std::function<void(json&)> change;
  enum When { start, step, human_step, depth_step, end } when;
};

json& at_path(json& j, const std::string& dotted) {
  json* p = &j;
  size_t from = 0;
  while (from <= dotted.size()) {
    const size_t dot = std::min(dotted.find('.', from), dotted.size());
    std::string key = dotted.substr(from, dot - from);
    const size_t bracket = key.find('[');
    p = &(*p)[key.substr(0, bracket)];
    for (size_t b = bracket; b != std::string::npos; b = key.find('[', b + 1)) {
      p = &(*p)[std::stoul(key.substr(b + 1))];
    }
    from = dot + 1;
  }
  return *p;
}

Change nudge(const std::string& topic, const std::string& field, Change::When when, double by = 0.01) {
  return {topic, field, [field, by](json& j) { at_path(j, field) = at_path(j, field).get<double>() + by; }, when};
}

// Every topic replay compares, with a field of each (the layouts of logs/README.md).
std::vector<Change> every_compared_topic() {
  return {
      nudge("/episode/start", "robot_start.y_m", Change::start),
      {"/episode/start", "scene", [](json& j) { j["scene"] = "kitchen"; }, Change::start},
      nudge("/scene", "entities[1].triangles[0].points[2].x", Change::start, 0.05),
      nudge("/tf/camera", "translation.z", Change::start),
      nudge("/goal/pose", "pose.position.y", Change::start),
      nudge("/tf/robot", "translation.x", Change::step),
      nudge("/robot/pose", "pose.orientation.z", Change::step, 0.001),
      nudge("/tf/human", "rotation.w", Change::human_step, -0.001),
      nudge("/human/pose", "pose.position.x", Change::human_step),
      nudge("/human/marker", "entities[0].cylinders[0].size.z", Change::human_step),
      {"/camera/depth", "data, pixel 517",
       [](json& j) {
         std::vector<uint8_t> bytes = episode_log::unbase64(j["data"].get<std::string>());
         bytes.at(2 * 517 + 1) ^= 0x01;
         j["data"] = episode_log::base64(bytes);
       },
       Change::depth_step},
      nudge("/action", "angular", Change::step, 0.125),
      nudge("/reward", "reward", Change::step, 0.5),
      {"/observation_hash", "xxh64",
       [](json& j) {
         std::string h = j["xxh64"].get<std::string>();
         h[3] = h[3] == '0' ? '1' : '0';
         j["xxh64"] = h;
       },
       Change::step},
      nudge("/episode/end", "return", Change::end, 1.0),
  };
}

// Where in an episode a change goes: the time and the step replay must name
// (the start's messages count as step 0, the end as the step after the last).
std::optional<std::pair<uint64_t, int>> place(const episode_log::LoggedEpisode& e, Change::When when) {
  if (when == Change::start) return std::pair{e.start_time_ns, 0};
  if (when == Change::end) return std::pair{e.end_time_ns, int(e.steps.size())};
  for (size_t k = e.steps.size() / 2; k < e.steps.size(); ++k) {
    const episode_log::LoggedStep& s = e.steps[k];
    if (when == Change::human_step && !s.human) continue;
    if (when == Change::depth_step && !s.depth) continue;
    return std::pair{s.time_ns, int(s.step)};
  }
  return std::nullopt;
}

// The episode of a stage's first log that a change is made in: its second if
// it has one, so that the episodes before it are skipped as the job did.
struct Target {
  fs::path log;
  episode_log::LoggedEpisode episode;
};
Target target(const std::string& stage) {
  const fs::path log = logs_of(stage).at(0);
  const episode_log::EpisodeLogContents c = episode_log::read_episode_log(logs::Reader(log));
  return {log, c.episodes.at(std::min<size_t>(1, c.episodes.size() - 1))};
}

std::string named(const runner::ReplayResult& r) {
  return "step " + std::to_string(r.first_differing_step) + " in " + r.topic + " (" + r.field + "): " + r.detail;
}

TEST(CiReplay, AChangedValueOfEveryComparedTopicIsNamedInALogOfEachStage) {
  for (const std::string& stage : kStages) {
    const Target t = target(stage);
    int changes = 0;
    for (const Change& c : every_compared_topic()) {
      const auto where = place(t.episode, c.when);
      if (!where) {
        // Only sim jobs log depth; an episode may have no human.
        EXPECT_TRUE(c.topic == "/camera/depth" ? stage != "sim" : c.when == Change::human_step) << stage << " " << c.topic;
        continue;
      }
      const fs::path copy = rewrite(t.log, "changed", [&](Messages& ms, const std::map<std::string, uint16_t>& ch) {
        change_json(message_at(ms, ch.at(c.topic), where->first), c.change);
      });
      const runner::ReplayResult r = runner::replay_episode(copy, int(t.episode.start.episode_index));
      EXPECT_FALSE(r.bit_exact) << stage << " " << c.topic;
      EXPECT_EQ(r.topic, c.topic) << stage << ": " << named(r);
      EXPECT_EQ(r.first_differing_step, where->second) << stage << ": " << named(r);
      EXPECT_EQ(r.field, c.field) << stage << ": " << named(r);
      EXPECT_EQ(r.detail.rfind("logged ", 0), 0u) << stage << ": " << named(r);
      ++changes;
    }
    // Every topic but depth (sim only) and, in a human-free episode, the human's three.
    EXPECT_GE(changes, stage == "sim" ? 12 : 11) << stage;
  }
}

TEST(CiReplay, AnAddedAndARemovedMessageAreNamedInALogOfEachStage) {
  for (const std::string& stage : kStages) {
    const Target t = target(stage);
    // A depth frame where the job logged none (a step's robot pose as its
    // payload: the reader does not decode depth for replay).
    const auto no_depth = std::find_if(t.episode.steps.begin() + long(t.episode.steps.size() / 2), t.episode.steps.end(),
                                       [](const episode_log::LoggedStep& s) { return !s.depth; });
    ASSERT_NE(no_depth, t.episode.steps.end()) << stage;
    const fs::path added = rewrite(t.log, "added", [&](Messages& ms, const std::map<std::string, uint16_t>& ch) {
      logs::Message m = message_at(ms, ch.at("/robot/pose"), no_depth->time_ns);
      m.channel_id = ch.at("/camera/depth");
      ms.push_back(m);
    });
    runner::ReplayResult r = runner::replay_episode(added, int(t.episode.start.episode_index));
    EXPECT_FALSE(r.bit_exact) << stage;
    EXPECT_EQ(named(r), "step " + std::to_string(no_depth->step) + " in /camera/depth (message): logged at " +
                            std::to_string(no_depth->time_ns) + " ns, not replayed")
        << stage;
    // The episode's end dropped (a log that stops inside an episode reads as such).
    const fs::path removed = rewrite(t.log, "removed", [&](Messages& ms, const std::map<std::string, uint16_t>& ch) {
      const logs::Message* m = &message_at(ms, ch.at("/episode/end"), t.episode.end_time_ns);
      ms.erase(ms.begin() + (m - ms.data()));
    });
    r = runner::replay_episode(removed, int(t.episode.start.episode_index));
    EXPECT_FALSE(r.bit_exact) << stage;
    EXPECT_EQ(named(r), "step " + std::to_string(t.episode.steps.size()) + " in /episode/end (message): replayed at " +
                            std::to_string(t.episode.end_time_ns) + " ns, not in the log")
        << stage;
  }
}

// The command's own words on a train log: the summary counts every episode
// and names the topics it left out.
TEST(CiReplay, ReplayAllPrintsASummaryNamingWhatItLeftOut) {
  const fs::path log = logs_of("train").at(0);
  const size_t episodes = tabled_episodes(log, "train");
  const std::string cmd = std::string(PERNAV_RUNNER_EXE) + " replay " + log.string() + " --all 2>&1";
  std::FILE* p = ::popen(cmd.c_str(), "r");
  std::string out(1 << 16, '\0');
  out.resize(std::fread(out.data(), 1, out.size(), p));
  EXPECT_EQ(WEXITSTATUS(::pclose(p)), 0) << out;
  const std::string summary = std::to_string(episodes) + " of " + std::to_string(episodes) + " episodes bit-exact (";
  EXPECT_EQ(out.rfind(summary, 0), 0u) << out;
  EXPECT_NE(out.find("; not re-created: /training ("), std::string::npos) << out;
  EXPECT_NE(out.find(", /training/validation (" + std::to_string(data_rows(log.parent_path() / "validation.csv")) +
                     " messages: "),
            std::string::npos)
      << out;
}

}  // namespace
