// The predictor stage and the S-LSTM state: the stage runs through the
// runner and predicts walking humans better than their last pose; an LSTM-HP
// controller trains, evaluates and replays bit-exactly; the StateBuilder's
// S-VAE part is the S-VAE state, and its window follows one episode.
#include <gtest/gtest.h>

#include "runner_process.h"
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numbers>

#include <nlohmann/json.hpp>

#include "engine/graph.h"
#include "engine/manifest.h"
#include "pipeline/pipeline.h"
#include "navstate.h"
#include "plan.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kManifest = PERNAV_PREDICTOR_MANIFEST;

using runner_test::Result;
using runner_test::run;

fs::path fresh_dir() {
  const fs::path d = fs::temp_directory_path() / ("pernav_predictor_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

fs::path only_artifact(const fs::path& run_dir, const std::string& stage) {
  std::vector<fs::path> found;
  for (const auto& e : fs::directory_iterator(run_dir / "artifacts" / stage)) {
    if (e.path().filename().string().rfind(".tmp-", 0) != 0) found.push_back(e.path());
  }
  EXPECT_EQ(found.size(), 1u) << stage;
  return found.empty() ? fs::path() : found.front();
}

// The first problem planning the test manifest with these overrides reports, or "no error".
std::string problem(const std::vector<std::string>& overrides) {
  try {
    runner::plan(runner::load_manifest(kManifest, overrides));
  } catch (const runner::ManifestError& e) {
    return e.problems().front();
  }
  return "no error";
}

// A VAE and an S-VAE state with an 8-dimensional latent, for the state tests.
learn::VaeConfig small_vae_config() {
  learn::VaeConfig c;
  c.latent = 8;
  return c;
}
runner::StateSpec small_svae() {
  runner::StateSpec s;
  s.latent = 8;
  return s;
}

}  // namespace

// One run (half a minute on two loaded cores) serves both checks.
TEST(Predictor, BeatsTheLastValueBaselineAndLstmHpReplaysBitExact) {
  const fs::path dir = fresh_dir();
  const Result r = run("run " + kManifest.string() + " --out " + dir.string() + " --quiet -j 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const fs::path predictor = only_artifact(dir, "predictor");
  const json m = json::parse(runner::read_file(predictor / "metrics.json"));
  std::printf("%s\n", m.dump(2).c_str());
  const json& tracked = m.at("validation_tracked");
  ASSERT_GE(tracked.at("windows").get<int>(), 20);
  // The human walks and the robot drives: the pose carried forward is off by
  // the motion of one step, which the predictor mostly anticipates.
  EXPECT_LT(tracked.at("d_H_rmse_m").get<double>(), 0.8 * tracked.at("d_H_rmse_m_last_value").get<double>());
  EXPECT_LT(tracked.at("delta_alpha_H_rmse_rad").get<double>(),
            0.8 * tracked.at("delta_alpha_H_rmse_rad_last_value").get<double>());
  EXPECT_TRUE(std::isfinite(m.at("validation_latent_nll").get<double>()));
  EXPECT_TRUE(fs::exists(predictor / "training.csv"));

  // LSTM-HP: its jobs read the predictor, its demonstration buffer has the
  // S-LSTM states, and train, eval and demonstration episodes replay.
  const runner::Graph g = runner::plan(runner::load_manifest(kManifest));
  for (const char* job : {"train/LSTM-HP/seed0", "eval/LSTM-HP/seed0"}) {
    const auto& in = g.at(job).inputs;
    EXPECT_NE(std::find(in.begin(), in.end(), "predictor/fov87.0"), in.end()) << job;
    EXPECT_TRUE(g.at(job).params.at("predictor").get<bool>()) << job;
  }
  EXPECT_EQ(g.at("train/LSTM-HP/seed0").inputs.back(), "demos/with_goal_distance/predicted_pose");
  const std::string buffer = runner::read_file(only_artifact(dir, "demos") / "demos.bin");
  uint32_t state_dim = 0;
  std::memcpy(&state_dim, buffer.data() + 8, 4);
  EXPECT_EQ(state_dim, 32u + 7u);  // latent, d_G, delta-alpha_G, k_H, d_H, delta-alpha_H, and the predicted pose
  for (const char* stage : {"train", "eval", "demos"}) {
    const fs::path log = only_artifact(dir, stage) / "episodes.mcap";
    for (int k : {0, 1}) {
      const Result rr = run("replay " + log.string() + " --episode " + std::to_string(k));
      EXPECT_EQ(rr.exit_code, 0) << log << ": " << rr.output;
      EXPECT_NE(rr.output.find("bit-exact"), std::string::npos) << rr.output;
    }
  }
  fs::remove_all(dir);
}

TEST(Predictor, PlanNamesWhatTheLstmStateNeeds) {
  EXPECT_NE(problem({"sim.dataset_every=2"}).find("sim.dataset_every = 1"), std::string::npos);
  const std::string no_steps = problem({"predictor.steps=0"});
  EXPECT_NE(no_steps.find("predictor.toml:"), std::string::npos) << no_steps;
  EXPECT_NE(no_steps.find("controllers.LSTM-HP.predictor"), std::string::npos) << no_steps;
}

TEST(VaePlan, AnInverseDepthNearBoundNotBelowTheRangeIsRefused) {
  const std::string refused = problem({"vae.inverse_depth=true", "vae.near_m=6.0"});
  EXPECT_NE(refused.find("predictor.toml: vae.near_m: the inverse depth input needs near_m below range_m"),
            std::string::npos)
      << refused;
  EXPECT_EQ(problem({"vae.inverse_depth=true", "vae.near_m=0.2"}), "no error");
  EXPECT_EQ(problem({"vae.near_m=6.0"}), "no error");  // the linear input does not read it
}

TEST(StateBuilder, SlstmIsSvaePlusThePredictedPoseAndFollowsTheEpisode) {
  learn::BetaVae vae(small_vae_config());
  learn::PredictorConfig pc;
  pc.latent = 8;
  const learn::Predictor predictor(pc);
  const runner::StateSpec svae = small_svae();
  runner::StateSpec slstm = svae;
  slstm.predicted_pose = true;
  runner::StateBuilder a(vae, svae), b(vae, slstm, &predictor);
  EXPECT_EQ(slstm.dim(), svae.dim() + 2);

  // Five observations of a human walking closer, in a changing room.
  std::vector<runner::Observation> obs(5);
  for (size_t t = 0; t < obs.size(); ++t) {
    obs[t].depth_m.assign(size_t(vae.frame_size()), 1.0f + 0.3f * float(t));
    obs[t].human = {1, 4.0 - 0.1 * double(t), 0.2};
    obs[t].goal = {3.0, 0.5};
  }
  const world2d::Action forward{0.3, 0.1};
  std::vector<std::vector<float>> first;
  for (size_t t = 0; t < obs.size(); ++t) {
    const std::vector<float> s = a.next(obs[t], forward), l = b.next(obs[t], forward);
    ASSERT_EQ(int(l.size()), slstm.dim());
    EXPECT_EQ(std::vector<float>(l.begin(), l.begin() + svae.dim()), s) << "step " << t;
    first.push_back(l);
  }
  // Without a reset the window still holds the last episode: the state differs.
  EXPECT_NE(b.next(obs[0], forward), first[0]);
  // After a reset the same episode gives the same states.
  b.reset();
  for (size_t t = 0; t < obs.size(); ++t) EXPECT_EQ(b.next(obs[t], forward), first[t]) << "step " << t;
  EXPECT_THROW(runner::StateBuilder(vae, slstm, nullptr), std::invalid_argument);
}

// The memory state (not the paper's): S-VAE, then the latent of K steps
// before (an episode's first latent until there is one) and the last command
// (the zero command before the first).
TEST(StateBuilder, MemoryAppendsTheLaggedLatentAndTheLastCommand) {
  learn::BetaVae vae(small_vae_config());
  const runner::StateSpec svae = small_svae();
  runner::StateSpec memory = svae;
  memory.memory_lag_steps = 2;
  EXPECT_EQ(memory.dim(), svae.dim() + 8 + 2);
  runner::StateBuilder a(vae, svae), b(vae, memory);

  std::vector<runner::Observation> obs(5);
  for (size_t t = 0; t < obs.size(); ++t) {
    obs[t].depth_m.assign(size_t(vae.frame_size()), 1.0f + 0.4f * float(t));
    obs[t].goal = {3.0, 0.5};
  }
  const world2d::Action turning{0.3, -0.5};
  const auto [a0, a1] = runner::to_normalized(turning);
  const auto [stand0, stand1] = runner::to_normalized(world2d::Action{});  // the zero command, normalized
  std::vector<std::vector<float>> svae_states, memory_states;
  for (size_t t = 0; t < obs.size(); ++t) {
    svae_states.push_back(a.next(obs[t], turning));
    memory_states.push_back(b.next(obs[t], turning));
  }
  auto latent_of = [&](const std::vector<float>& s) { return std::vector<float>(s.begin(), s.begin() + 8); };
  for (size_t t = 0; t < obs.size(); ++t) {
    const std::vector<float>& m = memory_states[t];
    ASSERT_EQ(int(m.size()), memory.dim());
    EXPECT_EQ(std::vector<float>(m.begin(), m.begin() + svae.dim()), svae_states[t]) << "step " << t;
    const std::vector<float> lagged(m.begin() + svae.dim(), m.begin() + svae.dim() + 8);
    EXPECT_EQ(lagged, latent_of(svae_states[t < 2 ? 0 : t - 2])) << "step " << t;
    EXPECT_EQ(m[size_t(svae.dim() + 8)], float(t == 0 ? stand0 : a0)) << "step " << t;
    EXPECT_EQ(m[size_t(svae.dim() + 9)], float(t == 0 ? stand1 : a1)) << "step " << t;
  }
  EXPECT_NE(latent_of(svae_states[0]), latent_of(svae_states[2]));  // the frames differ, so the lag is seen
  b.reset();
  for (size_t t = 0; t < obs.size(); ++t) EXPECT_EQ(b.next(obs[t], turning), memory_states[t]) << "step " << t;
}

// The time-left state (not the paper's): S-VAE, then the share of the step
// budget left at each observation, 1 at the first, 0 from the budget on; a
// reset starts it again.
TEST(StateBuilder, TimeLeftCountsDownTheStepBudgetFromEachReset) {
  learn::BetaVae vae(small_vae_config());
  const runner::StateSpec svae = small_svae();
  runner::StateSpec timed = svae;
  timed.time_budget_steps = 4;
  EXPECT_EQ(timed.dim(), svae.dim() + 1);
  runner::StateBuilder a(vae, svae), b(vae, timed);
  runner::Observation obs;
  obs.depth_m.assign(size_t(vae.frame_size()), 2.0f);
  obs.goal = {3.0, 0.5};
  const std::vector<float> expected_left = {1.0f, 0.75f, 0.5f, 0.25f, 0.0f, 0.0f};
  for (int round = 0; round < 2; ++round) {
    b.reset();
    for (size_t t = 0; t < expected_left.size(); ++t) {
      const std::vector<float> s = b.next(obs, world2d::Action{});
      ASSERT_EQ(int(s.size()), timed.dim());
      EXPECT_EQ(std::vector<float>(s.begin(), s.end() - 1), a.next(obs, world2d::Action{})) << "step " << t;
      EXPECT_EQ(s.back(), expected_left[t]) << "round " << round << ", step " << t;
    }
  }
}

// The obstacle memory (not the paper's): S-VAE, then the nearest obstacle per
// 45-degree sector around the robot over the last M + 1 frames' scans, placed
// by odometry, so a hit stays where it was while the robot turns away from it
// and is forgotten M + 1 frames after it was seen.
TEST(StateBuilder, ObstacleMemoryKeepsWhatLeftTheViewForItsSteps) {
  learn::BetaVae vae(small_vae_config());
  const runner::StateSpec svae = small_svae();
  runner::StateSpec remembering = svae;
  remembering.obstacle_memory_steps = 1;
  EXPECT_EQ(remembering.dim(), svae.dim() + runner::kObstacleSectors);
  runner::StateBuilder a(vae, svae), b(vae, remembering);
  const raycast::CameraSpec& camera = remembering.camera;
  runner::Observation empty;
  empty.depth_m.assign(size_t(camera.width * camera.height), float(camera.max_range_m));
  empty.goal = {3.0, 0.5};
  // A post 1 m deep in the leftmost column, at the camera's height, and the
  // floor in the bottom row of every column, nearer (left out of the scan).
  const double tan_half_h = std::tan(camera.hfov_deg * std::numbers::pi / 360.0);
  const double floor_m = camera.mount_height_m / ((1.0 - 1.0 / camera.height) * tan_half_h * camera.height / camera.width);
  ASSERT_LT(floor_m, 1.0);
  runner::Observation post = empty;
  for (int row = 30; row < 50; ++row) post.depth_m[size_t(row * camera.width)] = 1.0f;
  for (int col = 0; col < camera.width; ++col) {
    post.depth_m[size_t((camera.height - 1) * camera.width + col)] = float(floor_m);
  }
  const double bearing = std::atan((1.0 - 1.0 / camera.width) * tan_half_h);  // 43.2 degrees to the left
  const float range = float(1.0 / std::cos(bearing) / runner::kObstacleMemoryRange_m);
  auto memory = [&](const runner::Observation& obs) {
    const std::vector<float> s = b.next(obs, world2d::Action{});
    EXPECT_EQ(std::vector<float>(s.begin(), s.end() - runner::kObstacleSectors), a.next(obs, world2d::Action{}));
    return std::vector<float>(s.end() - runner::kObstacleSectors, s.end());
  };
  const std::vector<float> nothing(runner::kObstacleSectors, 1.0f);
  auto only = [&](int sector, float value) {
    std::vector<float> v = nothing;
    v[size_t(sector)] = value;
    return v;
  };
  b.reset();
  post.odometry = {1.0, 2.0, 0.0};
  EXPECT_EQ(memory(post), only(4, range));  // sector 4: 0 to 45 degrees to the left
  runner::Observation turned = empty;
  turned.odometry = {1.0, 2.0, std::numbers::pi / 2};  // a quarter turn left: the post is now 46.8 degrees to the right
  const std::vector<float> seen_before = memory(turned);
  EXPECT_EQ(seen_before, only(2, seen_before[2]));
  EXPECT_NEAR(seen_before[2], range, 1e-6);
  EXPECT_EQ(memory(turned), nothing);  // M + 1 = 2 frames on, forgotten
  // Driving 0.5 m straight on moves the post back beside the robot.
  b.reset();
  memory(post);
  runner::Observation ahead = empty;
  ahead.odometry = {1.5, 2.0, 0.0};
  const double left_m = std::tan(bearing), driven_m = 0.5;  // the post: 1 m ahead of the start, 0.94 m left
  const std::vector<float> passed = memory(ahead);
  EXPECT_EQ(passed, only(5, passed[5]));  // sector 5: 45 to 90 degrees to the left
  EXPECT_NEAR(passed[5], std::hypot(1.0 - driven_m, left_m) / runner::kObstacleMemoryRange_m, 1e-6);
  // A reset forgets it at once.
  b.reset();
  memory(post);
  b.reset();
  EXPECT_EQ(memory(turned), nothing);
}

// The state's latent is the VAE's encoding of the frame as that VAE takes depth
// (its range and encoding), whatever the state's own distance scale.
TEST(StateBuilder, EncodesTheFrameAsItsVaeWasTrained) {
  for (const bool inverse : {false, true}) {
    learn::VaeConfig vc;
    vc.latent = 8;
    vc.range_m = 3.0;
    vc.inverse_depth = inverse;
    learn::BetaVae vae(vc);
    runner::StateSpec spec;
    spec.latent = 8;
    runner::StateBuilder builder(vae, spec);
    runner::Observation obs;
    obs.depth_m.resize(size_t(vae.frame_size()));
    for (size_t i = 0; i < obs.depth_m.size(); ++i) obs.depth_m[i] = 0.2f + 5.0f * float(i % 97) / 97.0f;
    obs.goal = {2.0, 0.1};
    learn::MatF frame(vae.frame_size(), 1);
    learn::depth_input(vc, obs.depth_m, std::span<float>(frame.data(), size_t(frame.size())));
    const learn::MatF latent = vae.encode(frame);
    const std::vector<float> s = builder.next(obs, world2d::Action{});
    EXPECT_EQ(std::vector<float>(s.begin(), s.begin() + 8), std::vector<float>(latent.data(), latent.data() + 8))
        << "inverse_depth " << inverse;
  }
}
