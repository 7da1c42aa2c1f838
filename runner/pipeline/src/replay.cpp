#include "pipeline/replay.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <optional>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "datactl.h"
#include "demos/demos.h"
#include "engine/graph.h"
#include "episode_logging.h"
#include "logs/episode_reader.h"
#include "logs/mcap.h"
#include "nav.h"
#include "plan.h"
#include "sim.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;
namespace episode_log = logs::episode;

namespace {

// What replay needs of the job that wrote the log.
struct JobContext {
  fs::path log;
  json job;       // the job.json attachment
  json job_file;  // RUN/jobs/KEY16.json when the log is inside its run folder, else null
  fs::path manifest_dir;
  std::string stage;

  fs::path input_dir(const std::string& stage_name) const {
    if (job_file.is_null()) {
      throw std::runtime_error(log.string() + ": replaying a " + stage + " episode needs the job's inputs; keep the "
                               "log inside its run folder");
    }
    for (const auto& [name, dir] : job_file.at("input_dirs").items()) {
      if (name == stage_name || name.rfind(stage_name + "/", 0) == 0) return dir.get<std::string>();
    }
    throw std::runtime_error(log.string() + ": the job has no " + stage_name + " input");
  }
};

// The job file of a log inside a run folder: RUN/artifacts/STAGE/KEY16/x.mcap
// -> RUN/jobs/KEY16.json (it holds the manifest folder and the input paths).
json find_job_file(const fs::path& log, const json& job) {
  const fs::path artifact = fs::absolute(log).parent_path();
  const fs::path job_file = artifact.parent_path().parent_path().parent_path() / "jobs" /
                            (artifact.filename().string() + ".json");
  if (fs::is_regular_file(job_file)) {
    json spec = json::parse(read_file(job_file));
    if (spec.value("key", "") == job.value("key", "")) return spec;
  }
  return json();
}

// Every planned file (an object with "file" and "sha256") in a job's parameters.
void planned_files(const json& j, std::vector<std::string>& out) {
  if (j.is_object() && j.contains("file") && j.contains("sha256") && j.at("file").is_string()) {
    out.push_back(j.at("file").get<std::string>());
  }
  if (j.is_structured()) {
    for (const auto& item : j) planned_files(item, out);
  }
}

JobContext job_context(const fs::path& log, const episode_log::EpisodeLogContents& contents,
                       const fs::path& manifest_dir) {
  JobContext c;
  c.log = log;
  const logs::Attachment* a = contents.attachment("job.json");
  if (!a) throw std::runtime_error(log.string() + ": no job.json attachment: not a runner job log");
  c.job = json::parse(a->data.begin(), a->data.end());
  c.stage = c.job.at("stage").get<std::string>();
  c.job_file = find_job_file(log, c.job);
  c.manifest_dir = !manifest_dir.empty() ? manifest_dir
                   : c.job_file.is_null() ? fs::current_path()
                                          : fs::path(c.job_file.at("manifest_dir").get<std::string>());
  std::vector<std::string> files;
  planned_files(c.job.value("params", json::object()), files);
  for (const std::string& f : files) {
    if (fs::exists(c.manifest_dir / f)) continue;
    throw std::runtime_error(log.string() + ": the job's file " + f + " is not found from " + c.manifest_dir.string() +
                             (manifest_dir.empty() ? "" : " (--manifest-dir)") +
                             ": pass --manifest-dir with the folder of the manifest that planned the job");
  }
  return c;
}

// The trained models a log's episodes are driven by, loaded once per log:
// replaying every episode of an eval log must not load them once an episode.
struct Models {
  std::optional<TrainedDatactl> datactl;
  std::unique_ptr<learn::BetaVae> vae;
  std::unique_ptr<learn::Td3Agent> agent;
  std::unique_ptr<learn::Predictor> predictor;
};

// One episode re-run from the job's description.
struct Recreated {
  EpisodeRecord rec;
  std::vector<std::pair<StepRecord, Observation>> steps;
  world2d::Scene scene;
  std::string configuration;  // as the stage names it in its log
  std::string stage;          // as its log names it (a datactl job's training episodes say "train")
  int depth_every = 0;        // depth frames logged every k-th step (0: none)
};

StepHook keep_steps(Recreated& r) {
  return [&r](const StepRecord& s, const Observation& obs) { r.steps.emplace_back(s, obs); };
}

Recreated recreate_sim(const JobContext& c, int episode, Models& models) {
  const SimSpec sim = sim_spec_from_params(c.job.at("params"), c.manifest_dir);
  Recreated r;
  r.scene = sim.scene;
  r.configuration = sim.controller;
  r.stage = "sim";
  r.depth_every = sim.depth_every;
  if (sim.controller == "td3") {
    if (!models.datactl) models.datactl = load_datactl(c.input_dir("datactl"), c.manifest_dir);
    r.rec = simulate_one(sim, episode, keep_steps(r), datactl_controller(*models.datactl->agent, models.datactl->spec));
  } else {
    r.rec = simulate_one(sim, episode, keep_steps(r));
  }
  return r;
}

// The policy changed while it trained: drive with the logged commands and
// check that the world, the camera and the detection reproduce.
Recreated recreate_training(const JobContext& c, int episode, const episode_log::LoggedEpisode& logged) {
  const TrainSpec train = c.stage == "train" ? train_spec_from_params(c.job.at("params"), c.manifest_dir)
                                             : datactl_spec_from_params(c.job.at("params"), c.manifest_dir).train;
  const PlannedEpisode pe = train_episode(train, episode);
  Recreated r;
  r.scene = train.nav.scenes[size_t(pe.scene)];
  r.configuration = train.nav.controller;
  r.stage = "train";  // train_agent's, for datactl jobs too
  world2d::Episode ep;
  raycast::DepthCamera camera(r.scene, camera_spec(train.nav));
  size_t k = 0;
  const Controller logged_commands = [&](const world2d::Episode&, const Observation&) {
    if (k >= logged.steps.size()) return world2d::Action{};
    const episode_log::Action& a = logged.steps[k++].action;
    return world2d::Action{a.v_mps, a.omega_radps};
  };
  r.rec = rollout(ep, camera, r.scene, episode, pe.key, train_episode_spec(train, pe), logged_commands, keep_steps(r));
  return r;
}

// A demonstration replays its own analytic commands.
Recreated recreate_demonstration(const JobContext& c, int episode) {
  const json& params = c.job.at("params");
  const json& files = params.at("files");
  if (episode >= int(files.size())) throw std::runtime_error(c.log.string() + ": no demonstration " + std::to_string(episode));
  const fs::path file = c.manifest_dir / files[size_t(episode)].at("file").get<std::string>();
  const demos::Demonstration demo = demos::load_demonstration(file.string());
  Recreated r;
  r.scene = load_scene_ref(files[size_t(episode)].at("scene"), c.manifest_dir);
  r.configuration = "demonstration";
  r.stage = "demos";
  const demos::DrivenDemonstration driven = demos::drive(demo, r.scene);
  raycast::CameraSpec cs;
  cs.hfov_deg = params.at("camera_hfov_deg").get<double>();
  raycast::DepthCamera camera(r.scene, cs);
  world2d::Episode ep;
  size_t k = 0;
  const Controller commands = [&](const world2d::Episode&, const Observation&) { return driven.steps.at(k++).command; };
  r.rec = rollout(ep, camera, r.scene, episode, demonstration_key(file), demonstration_episode_spec(demo, params),
                  commands, keep_steps(r));
  return r;
}

Recreated recreate_evaluation(const JobContext& c, int episode, Models& models) {
  const EvalSpec eval = eval_spec_from_params(c.job.at("params"), c.manifest_dir);
  PlannedEpisode pe;
  const world2d::EpisodeSpec ep_spec = eval_episode_spec(eval, episode, pe);
  Recreated r;
  r.scene = eval.nav.scenes[size_t(pe.scene)];
  r.configuration = eval.nav.controller;
  r.stage = "eval";
  if (!models.agent) {
    models.vae = load_vae(c.input_dir("vae"));
    models.agent = load_agent(c.input_dir("train"), c.manifest_dir);
    if (eval.nav.state.predicted_pose) models.predictor = load_predictor(c.input_dir("predictor"));
  }
  world2d::Episode ep;
  raycast::DepthCamera camera(r.scene, camera_spec(eval.nav));
  r.rec = rollout(ep, camera, r.scene, episode, pe.key, ep_spec,
                  policy_controller(*models.agent, *models.vae, eval.nav.state, models.predictor.get()), keep_steps(r));
  return r;
}

Recreated recreate(const JobContext& c, int episode, const episode_log::LoggedEpisode& logged, Models& models) {
  if (c.stage == "sim") return recreate_sim(c, episode, models);
  if (c.stage == "train" || c.stage == "datactl") return recreate_training(c, episode, logged);
  if (c.stage == "demos") return recreate_demonstration(c, episode);
  if (c.stage == "eval") return recreate_evaluation(c, episode, models);
  throw std::runtime_error(c.log.string() + ": replay of stage '" + c.stage + "' is not supported");
}

// Writes the re-created episode as its stage did: after `before` (the step
// counts of the episodes the log holds before it), so that its messages carry
// the times the job gave them.
void write_recreation(const fs::path& path, const JobContext& c, const Recreated& r,
                      const std::vector<size_t>& before, bool every_depth) {
  EpisodeLogger logger(path, c.job, r.configuration);
  for (size_t steps : before) logger.skip(steps);
  logger.begin(r.rec, r.scene, r.stage);
  for (const auto& [s, obs] : r.steps) {
    const long step = std::lround(s.t_s / world2d::kControlDt_s);
    logger.step(s, obs, every_depth || (r.depth_every > 0 && step % r.depth_every == 0));
  }
  logger.end(r.rec);
  logger.close();
}

// A file removed when replay is done with it.
struct ScratchFile {
  fs::path path;
  explicit ScratchFile(const std::string& what)
      : path(fs::temp_directory_path() / ("pernav-replay-" + std::to_string(::getpid()) + "-" + what + ".mcap")) {}
  ~ScratchFile() {
    std::error_code ec;
    fs::remove(path, ec);
  }
};

// One message of an episode, named by its log time and topic (a topic holds
// one message per log time).
struct Entry {
  uint64_t time_ns = 0;
  std::string topic;
  const std::vector<uint8_t>* data = nullptr;
  bool operator<(const Entry& o) const { return std::tie(time_ns, topic) < std::tie(o.time_ns, o.topic); }
};

// The topics a job logs that replay does not re-create, and why: they come
// from the learner at the time, not from the episode. A training episode
// is replayed with its logged commands, so the policy that validated at that
// step is not there to validate again (its weights are not logged).
struct NotReplayed {
  std::string_view topic;
  std::string_view why;
};
constexpr NotReplayed kNotReplayed[] = {
    {episode_log::kTraining.topic, "the learner's losses, not the episode's"},
    {episode_log::kValidation.topic, "the learner's validation at that step; its weights are not logged"},
};

const NotReplayed* not_replayed(const std::string& topic) {
  for (const NotReplayed& n : kNotReplayed) {
    if (n.topic == topic) return &n;
  }
  return nullptr;
}

// The messages of [from_ns, to_ns) that replay compares, sorted; those of the
// topics it does not re-create are counted into left_out instead.
std::vector<Entry> entries(const logs::ReadResult& all, uint64_t from_ns, uint64_t to_ns,
                           std::vector<LeftOutTopic>* left_out) {
  std::map<uint16_t, std::string> topic;
  for (const auto& [id, ch] : all.channels) topic[id] = ch.topic;
  std::vector<Entry> out;
  for (const logs::Message& m : all.messages) {
    if (m.log_time_ns < from_ns || m.log_time_ns >= to_ns) continue;
    const std::string& t = topic[m.channel_id];
    if (const NotReplayed* n = not_replayed(t)) {
      if (left_out) add_left_out(*left_out, {t, 1, std::string(n->why)});
      continue;
    }
    out.push_back({m.log_time_ns, t, &m.data});
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The step numbers of an episode's log times (its start messages: step 0).
std::map<uint64_t, int> step_times(const episode_log::LoggedEpisode& e) {
  std::map<uint64_t, int> m;
  for (const auto& s : e.steps) m[s.time_ns] = int(s.step);
  return m;
}

int step_at(const std::map<uint64_t, int>& steps, uint64_t time_ns) {
  auto it = steps.upper_bound(time_ns);
  if (it == steps.begin()) return 0;
  --it;
  return it->first == time_ns ? it->second : it->second + 1;
}

std::string text_of(const std::vector<uint8_t>* d) { return d ? std::string(d->begin(), d->end()) : std::string(); }

// The first leaf where two JSON values differ, as a path (`pose.position.x`),
// with both values; depth images are compared pixel by pixel.
std::string value_text(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

bool first_difference(const json& a, const json& b, const std::string& path, ReplayResult& r) {
  auto found = [&](const std::string& where, const std::string& logged, const std::string& replayed) {
    r.field = where.empty() ? "message" : where;
    r.detail = "logged " + logged + ", replayed " + replayed;
    return true;
  };
  if (a.type() != b.type()) return found(path, value_text(a), value_text(b));
  if (a.is_object()) {
    for (const auto& [key, value] : a.items()) {
      const std::string p = path.empty() ? key : path + "." + key;
      if (!b.contains(key)) return found(p, value.dump(), "nothing");
      if (first_difference(value, b.at(key), p, r)) return true;
    }
    for (const auto& [key, value] : b.items()) {
      if (!a.contains(key)) return found(path.empty() ? key : path + "." + key, "nothing", value.dump());
    }
    return false;
  }
  if (a.is_array()) {
    for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
      if (first_difference(a[i], b[i], path + "[" + std::to_string(i) + "]", r)) return true;
    }
    if (a.size() != b.size()) {
      return found(path, std::to_string(a.size()) + " items", std::to_string(b.size()) + " items");
    }
    return false;
  }
  if (a == b) return false;
  if (path == "data" && a.is_string()) {
    // A RawImage's pixels: name the first one that differs (16UC1, little-endian).
    try {
      const auto pa = episode_log::unbase64(a.get<std::string>()), pb = episode_log::unbase64(b.get<std::string>());
      for (size_t i = 0; i < pa.size() && i < pb.size(); ++i) {
        if (pa[i] == pb[i]) continue;
        const size_t px = i / 2;
        auto mm = [&](const std::vector<uint8_t>& d) { return std::to_string(d[2 * px] | d[2 * px + 1] << 8) + " mm"; };
        return found("data, pixel " + std::to_string(px), mm(pa), mm(pb));
      }
    } catch (const episode_log::EpisodeReadError&) {
    }
  }
  return found(path, value_text(a), value_text(b));
}

// Names what differs between two messages at the same time and topic.
void describe_difference(const std::string& logged, const std::string& replayed, ReplayResult& r) {
  const json a = json::parse(logged, nullptr, false), b = json::parse(replayed, nullptr, false);
  if (!a.is_discarded() && !b.is_discarded() && first_difference(a, b, "", r)) return;
  size_t i = 0;
  while (i < logged.size() && i < replayed.size() && logged[i] == replayed[i]) ++i;
  r.field = "byte " + std::to_string(i);
  r.detail = "the JSON is " + std::string(a == b ? "equal" : "unreadable") + ", the bytes differ";
}


// Walks both episodes' messages in (time, topic) order to the first that
// differs or that one side lacks.
void compare(const std::vector<Entry>& a, const std::vector<Entry>& b, const std::map<uint64_t, int>& steps,
             ReplayResult& result) {
  size_t i = 0, j = 0;
  for (; i < a.size() && j < b.size(); ++i, ++j) {
    if (a[i] < b[j] || b[j] < a[i]) break;
    if (*a[i].data != *b[j].data) {
      result.first_differing_step = step_at(steps, a[i].time_ns);
      result.topic = a[i].topic;
      describe_difference(text_of(a[i].data), text_of(b[j].data), result);
      return;
    }
    ++result.messages_compared;
  }
  if (i == a.size() && j == b.size()) {
    result.bit_exact = true;
    return;
  }
  const bool logged_extra = j == b.size() || (i < a.size() && a[i] < b[j]);
  const Entry& e = logged_extra ? a[i] : b[j];
  result.first_differing_step = step_at(steps, e.time_ns);
  result.topic = e.topic;
  result.field = "message";
  result.detail = logged_extra ? "logged at " + std::to_string(e.time_ns) + " ns, not replayed"
                               : "replayed at " + std::to_string(e.time_ns) + " ns, not in the log";
}

}  // namespace

namespace {

// A job's log, read once, and the models its episodes need, loaded once.
class LogReplay {
 public:
  LogReplay(const fs::path& log, const fs::path& manifest_dir)
      : reader_(log), contents_(episode_log::read_episode_log(reader_, read_options())),
        logged_all_(reader_.read(logs::ReadMode::indexed)) {
    if (contents_.episodes.empty()) throw std::runtime_error(log.string() + ": no episode in the log");
    context_ = job_context(log, contents_, manifest_dir);
  }

  const episode_log::EpisodeLogContents& contents() const { return contents_; }

  // The position in the log of the episode with this index.
  size_t position_of(int episode) const {
    for (size_t at = 0; at < contents_.episodes.size(); ++at) {
      if (contents_.episodes[at].start.episode_index == uint64_t(episode)) return at;
    }
    throw std::runtime_error(context_.log.string() + ": no episode " + std::to_string(episode) + " (the log has " +
                             std::to_string(contents_.episodes.size()) + ")");
  }

  ReplayResult replay(size_t at, const fs::path& detail_log) {
    std::vector<size_t> before;  // the step counts of the episodes before it
    for (size_t i = 0; i < at; ++i) {
      const auto& e = contents_.episodes[i];
      before.push_back(e.end ? e.end->steps : e.steps.size());
    }
    const episode_log::LoggedEpisode& logged = contents_.episodes[at];
    const int episode = int(logged.start.episode_index);
    const Recreated r = recreate(context_, episode, logged, models_);
    if (!detail_log.empty()) write_recreation(detail_log, context_, r, {}, true);

    const ScratchFile scratch(std::to_string(episode));
    write_recreation(scratch.path, context_, r, before, false);
    const logs::Reader replayed_reader(scratch.path);
    const episode_log::LoggedEpisode replayed =
        episode_log::read_episode_log(replayed_reader, read_options()).episodes.at(0);

    const uint64_t to_ns = at + 1 < contents_.episodes.size() ? contents_.episodes[at + 1].start_time_ns : UINT64_MAX;
    ReplayResult result;
    result.episode = episode;
    result.steps_compared = int(r.steps.size());
    const std::vector<Entry> a = entries(logged_all_, logged.start_time_ns, to_ns, &result.left_out);
    const logs::ReadResult replayed_all = replayed_reader.read(logs::ReadMode::indexed);
    const std::vector<Entry> b = entries(replayed_all, 0, UINT64_MAX, nullptr);
    compare(a, b, step_times(replayed), result);
    return result;
  }

 private:
  static episode_log::EpisodeReadOptions read_options() {
    episode_log::EpisodeReadOptions options;
    options.depth = false;
    options.agreement = false;  // a disagreement is found as the message that differs
    return options;
  }

  logs::Reader reader_;
  episode_log::EpisodeLogContents contents_;
  logs::ReadResult logged_all_;
  JobContext context_;
  Models models_;
};

}  // namespace

void add_left_out(std::vector<LeftOutTopic>& left_out, const LeftOutTopic& topic) {
  auto it = std::find_if(left_out.begin(), left_out.end(), [&](const LeftOutTopic& l) { return l.topic == topic.topic; });
  if (it == left_out.end()) it = left_out.insert(left_out.end(), {topic.topic, 0, topic.why});
  it->messages += topic.messages;
}

ReplayResult replay_episode(const fs::path& log, int episode, const fs::path& manifest_dir,
                            const fs::path& detail_log) {
  LogReplay replay(log, manifest_dir);
  const size_t at = episode < 0 ? replay.contents().episodes.size() - 1 : replay.position_of(episode);
  return replay.replay(at, detail_log);
}

std::vector<ReplayResult> replay_every_episode(const fs::path& log, const fs::path& manifest_dir) {
  LogReplay replay(log, manifest_dir);
  std::vector<ReplayResult> results;
  for (size_t at = 0; at < replay.contents().episodes.size(); ++at) results.push_back(replay.replay(at, {}));
  return results;
}

}  // namespace runner
