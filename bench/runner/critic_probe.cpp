// Issue 14's critic probe: does a trained controller's critic see its
// collisions coming? Drives the train job's final policy (no exploration
// noise) on fresh seeded episodes of its own scenes and human modes 1-4 (the
// stream "critic-probe/...", neither the validation's nor the evaluation's),
// and records Q1(s, pi(s)) at every step. For episodes that end in a
// furniture or wall collision and for those that reach the goal it prints
// the mean Q at k steps before the end, and how well Q at that step tells the
// two apart (AUC: 0.5 blind, 1 always lower before a collision). A critic
// that foresees a collision k steps ahead has Q near -5 gamma^k there, as
// against +5 gamma^k before a goal (the training reward, paper Sec. III-D).
// Then whether the state holds what the critic would need: a ridge
// regression (linear and squared terms) from (state, action) to "a wall or
// furniture collision within kWithin steps", fit on even episodes, scored by
// AUC on odd ones against every step of the successful episodes, beside the
// AUC of -Q on the same steps. A probe far above the critic: the state holds
// the danger and the critic has not learned it; both low: the state lacks it.
// The same probe from the clean frame itself (the nearest depth of the
// horizon rows in 16 column sectors, with the goal and the action) says how
// much of the danger a perfect encoding of the one frame could give.
//   critic_probe MANIFEST_DIR TRAIN_ARTIFACT_DIR VAE_ARTIFACT_DIR [PREDICTOR_ARTIFACT_DIR] [--episodes N]
// N per scene and human mode (default 25). MANIFEST_DIR: the folder the run's
// manifest is in (the scene files are named relative to it).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "common/hash.h"
#include "common/rng.h"
#include "engine/graph.h"
#include "nav.h"
#include "validation.h"

namespace {

constexpr int kStepsBefore[] = {1, 3, 5, 10, 20};
constexpr int kWithin = 3;

constexpr int kSectors = 16;

struct Step {
  std::vector<double> state;  // state, action, and their squares
  std::vector<double> frame;  // the frame's sector depths, goal, action, and their squares
  double q = 0;
  bool danger = false;  // a wall or furniture collision within kWithin steps
  bool odd = false;     // the episode's half: fit on even, test on odd
};

// P(a random collision episode's Q < a random success episode's Q), ties half.
double auc(const std::vector<double>& lower, const std::vector<double>& higher) {
  double wins = 0;
  for (double a : lower)
    for (double b : higher) wins += a < b ? 1.0 : a == b ? 0.5 : 0.0;
  return wins / (double(lower.size()) * double(higher.size()));
}

// Ridge regression of danger on the features of the even episodes' steps;
// returns its scores on the odd ones.
std::vector<double> ridge_scores(const std::vector<Step>& steps, std::vector<double> Step::*features) {
  const size_t dim = (steps.front().*features).size() + 1;
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(long(dim), long(dim));
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(long(dim));
  size_t n = 0;
  for (const Step& s : steps) {
    if (s.odd) continue;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(long(dim));
    for (size_t i = 0; i + 1 < dim; ++i) x(long(i)) = (s.*features)[i];
    x(long(dim) - 1) = 1.0;
    gram += x * x.transpose();
    rhs += x * (s.danger ? 1.0 : 0.0);
    ++n;
  }
  gram += 1e-3 * double(n) * Eigen::MatrixXd::Identity(long(dim), long(dim));
  const Eigen::VectorXd w = gram.ldlt().solve(rhs);
  std::vector<double> scores;
  for (const Step& s : steps) {
    if (!s.odd) continue;
    double y = w(long(dim) - 1);
    for (size_t i = 0; i + 1 < dim; ++i) y += w(long(i)) * (s.*features)[i];
    scores.push_back(y);
  }
  return scores;
}

std::vector<double> with_squares(std::vector<double> f) {
  for (size_t i = 0, n = f.size(); i < n; ++i) f.push_back(f[i] * f[i]);
  return f;
}

// The nearest depth (clipped to 6 m) of the two horizon rows in each column sector.
std::vector<double> sector_depths(const std::vector<float>& depth_m, int width, int height) {
  std::vector<double> near(kSectors, 6.0);
  for (int r = height / 2 - 1; r <= height / 2; ++r)
    for (int c = 0; c < width; ++c) {
      const float d = depth_m[size_t(r * width + c)];
      if (std::isfinite(d)) near[size_t(c * kSectors / width)] = std::min(near[size_t(c * kSectors / width)], double(d));
    }
  return near;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / double(v.size());
}

// What the probe gathers over its episodes.
struct Findings {
  std::map<std::string, std::map<int, std::vector<double>>> q_before;  // per outcome and k
  std::map<std::string, std::vector<double>> q_start;
  std::map<std::string, int> outcomes;
  std::vector<Step> probe_steps;  // collision and success episodes' steps
};

// A train job's final policy with its critic, driven on the probe's episodes.
struct Probe {
  runner::TrainSpec spec;
  std::unique_ptr<learn::BetaVae> vae;
  std::unique_ptr<learn::Predictor> predictor;
  std::unique_ptr<runner::StateBuilder> states;
  std::unique_ptr<learn::Td3Agent> agent;
  std::vector<std::unique_ptr<raycast::DepthCamera>> cameras;
  std::vector<float> action;
  std::vector<Step> steps;  // of the current episode

  // The policy's command for an observation, recording Q1(s, pi(s)) and the probes' features.
  world2d::Action act(const world2d::Episode& e, const runner::Observation& obs) {
    const bool start = e.step_index() == 0;
    if (start) states->reset();
    const world2d::Action previous = start ? world2d::Action{} : world2d::from_normalized(action[0], action[1]);
    const std::vector<float> s = states->next(obs, previous);
    action = agent->act(s, nullptr);
    const learn::MatF sm = Eigen::Map<const learn::MatF>(s.data(), long(s.size()), 1);
    const learn::MatF am = Eigen::Map<const learn::MatF>(action.data(), long(action.size()), 1);
    Step& step = steps.emplace_back();
    step.q = double(agent->q_values(sm, am).first(0, 0));
    step.state.assign(s.begin(), s.end());
    step.state.insert(step.state.end(), action.begin(), action.end());
    step.state = with_squares(std::move(step.state));
    step.frame = sector_depths(obs.depth_m, vae->config().width, vae->config().height);
    step.frame.insert(step.frame.end(), {obs.goal.distance_m, obs.goal.bearing_rad, action[0], action[1]});
    step.frame = with_squares(std::move(step.frame));
    return world2d::from_normalized(action[0], action[1]);
  }
};

std::string outcome_kind(const runner::EpisodeRecord& r) {
  if (r.outcome == world2d::Termination::goal) return "success";
  if (r.outcome == world2d::Termination::timeout) return "timeout";
  return r.collided_with.kind == world2d::CollisionKind::human ? "human collision" : "collision";
}

// Episode i of a scene and mode, added to what the probe found.
void probe_episode(Probe& probe, size_t scene, int mode, int i, Findings& found) {
  runner::PlannedEpisode pe;
  pe.scene = int(scene);
  pe.human_mode = mode;
  const std::string purpose = "critic-probe/" + probe.spec.nav.scenes[scene].name + "/mode" + std::to_string(mode);
  pe.key = common::stream_key(probe.spec.validation.seed, purpose, uint64_t(i));
  probe.steps.clear();
  world2d::Episode world;
  const runner::EpisodeRecord r =
      runner::rollout(world, *probe.cameras[scene], probe.spec.nav.scenes[scene], i, pe.key,
                      runner::episode_spec(probe.spec.nav, pe),
                      [&](const world2d::Episode& e, const runner::Observation& obs) { return probe.act(e, obs); });
  const std::string kind = outcome_kind(r);
  std::vector<Step>& steps = probe.steps;
  ++found.outcomes[kind];
  found.q_start[kind].push_back(steps.front().q);
  for (int k : kStepsBefore) {
    if (int(steps.size()) >= k) found.q_before[kind][k].push_back(steps[steps.size() - size_t(k)].q);
  }
  if (kind != "collision" && kind != "success") return;
  for (size_t t = 0; t < steps.size(); ++t) {
    const bool danger = kind == "collision" && t + kWithin >= steps.size();
    if (kind == "collision" && !danger) continue;  // neither safe nor imminent: left out
    steps[t].danger = danger;
    steps[t].odd = i % 2 == 1;
    found.probe_steps.push_back(std::move(steps[t]));
  }
}

void print_findings(const Findings& f) {
  const auto at = [&](const std::string& kind, int k) {
    const auto o = f.q_before.find(kind);
    if (o == f.q_before.end()) return std::vector<double>{};
    const auto v = o->second.find(k);
    return v == o->second.end() ? std::vector<double>{} : v->second;
  };
  for (const auto& [kind, n] : f.outcomes) {
    std::printf("  %-16s %5d episodes, mean Q at the start %+.2f\n", kind.c_str(), n, mean(f.q_start.at(kind)));
  }
  std::printf("  mean Q1(s, pi(s)) k steps before the end (collision: walls and furniture)\n");
  std::printf("  %-6s %-12s %-12s %-12s %s\n", "k", "collision", "success", "timeout", "AUC collision < success");
  for (int k : kStepsBefore) {
    std::printf("  %-6d %+-12.2f %+-12.2f %+-12.2f %.2f\n", k, mean(at("collision", k)), mean(at("success", k)),
                mean(at("timeout", k)), auc(at("collision", k), at("success", k)));
  }
  // Each score, negated, so that lower means "a collision is near" as with Q.
  std::vector<double> state_danger, state_safe, frame_danger, frame_safe, q_danger, q_safe;
  const std::vector<double> state_scores = ridge_scores(f.probe_steps, &Step::state);
  const std::vector<double> frame_scores = ridge_scores(f.probe_steps, &Step::frame);
  size_t j = 0;
  for (const Step& s : f.probe_steps) {
    if (!s.odd) continue;
    (s.danger ? state_danger : state_safe).push_back(-state_scores[j]);
    (s.danger ? frame_danger : frame_safe).push_back(-frame_scores[j++]);
    (s.danger ? q_danger : q_safe).push_back(s.q);
  }
  std::printf("  the last %d steps before a wall or furniture collision against every step of a successful episode\n"
              "  (odd episodes: %zu and %zu steps), AUC of: the critic's Q %.2f, a ridge probe on (state, action) %.2f,\n"
              "  on (the frame's nearest depth in %d sectors, goal, action) %.2f\n",
              kWithin, q_danger.size(), q_safe.size(), auc(q_danger, q_safe), auc(state_danger, state_safe), kSectors,
              auc(frame_danger, frame_safe));
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args;
  int per_scene_mode = 25;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--episodes") == 0 && i + 1 < argc) per_scene_mode = std::atoi(argv[++i]);
    else args.emplace_back(argv[i]);
  }
  if (args.size() < 3 || args.size() > 4 || per_scene_mode < 1) {
    std::fprintf(stderr,
                 "usage: critic_probe MANIFEST_DIR TRAIN_ARTIFACT_DIR VAE_ARTIFACT_DIR [PREDICTOR_ARTIFACT_DIR] "
                 "[--episodes N]\n");
    return 2;
  }
  const std::filesystem::path train_dir = args[1];
  Probe probe;
  const nlohmann::json params = nlohmann::json::parse(runner::read_file(train_dir / "meta.json")).at("params");
  probe.spec = runner::train_spec_from_params(params, args[0]);
  probe.vae = runner::load_vae(args[2]);
  if (args.size() == 4) probe.predictor = runner::load_predictor(args[3]);
  if (probe.spec.nav.state.predicted_pose && !probe.predictor) {
    std::fprintf(stderr, "critic_probe: %s is an S-LSTM controller: give its predictor artifact\n", args[1].c_str());
    return 2;
  }
  probe.states = std::make_unique<runner::StateBuilder>(*probe.vae, probe.spec.nav.state, probe.predictor.get());
  probe.agent = std::make_unique<learn::Td3Agent>(probe.spec.td3);
  probe.agent->load(train_dir / "agent.ckpt");
  probe.cameras = runner::make_cameras(probe.spec.nav);

  Findings found;
  for (size_t scene = 0; scene < probe.spec.nav.scenes.size(); ++scene)
    for (int mode : {1, 2, 3, 4})
      for (int i = 0; i < per_scene_mode; ++i) probe_episode(probe, scene, mode, i, found);
  std::printf("critic_probe %s (%s): %d episodes per scene and mode 1-4\n", train_dir.string().c_str(),
              probe.spec.nav.controller.c_str(), per_scene_mode);
  print_findings(found);
  return 0;
}
