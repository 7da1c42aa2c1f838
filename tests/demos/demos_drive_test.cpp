// Speed profile and flat-output commands; driving in the simulator; rejection
// of a demonstration that collides with furniture or whose human walks into
// the robot.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "demos/demos.h"

namespace {

using world2d::Vec2;

const std::string kScenes = std::string(PERNAV_SOURCE_DIR) + "/experiments/scenes";

double dist(Vec2 a, Vec2 b) { return std::hypot(a.x - b.x, a.y - b.y); }

demos::Demonstration demo(const std::string& scene, const std::string& path, const std::string& human,
                          const std::string& name = "test_demo.toml", double cruise = 0.45) {
  const std::string text = "scene = \"" + scene + "\"\nscenario = \"test\"\ndescription = \"a test\"\n[robot]\npath = " +
                           path + "\ncruise_speed_mps = " + std::to_string(cruise) + "\n[human]\n" + human + "\n";
  return demos::parse_demonstration(text, name);
}

// An S-curve with a tight bend, so that the curvature limit is active.
demos::PathSpline curvy() {
  return demos::PathSpline::through({{0.0, 0.0}, {1.0, 0.2}, {1.5, 0.9}, {1.2, 1.4}, {2.0, 1.8}, {3.2, 1.6}});
}

TEST(DemosDrive, SpeedProfileKeepsTheLimits) {
  const demos::PathSpline p = curvy();
  const auto prof = demos::SpeedProfile::plan(p, 0.5, 0.7);
  EXPECT_DOUBLE_EQ(prof.s_at(0.5), 0.0);  // standing during the start delay
  EXPECT_DOUBLE_EQ(prof.s_at(prof.duration_s()), p.length_m());
  double prev_v = 0.0;
  for (double t = 0.0; t <= prof.duration_s(); t += 0.002) {
    const double v = prof.v_at(t), s = prof.s_at(t);
    EXPECT_GE(v, 0.0);
    EXPECT_LE(v, 0.5 + 1e-12);
    EXPECT_LE(std::abs(p.curvature_at(s)) * v, demos::kOmegaBudget_rps * 1.02) << "t=" << t;
    EXPECT_LE(std::abs(v - prev_v), demos::kMaxAccel_mps2 * 0.002 + 1e-9) << "t=" << t;
    prev_v = v;
  }
  // Where the curvature does not bind, it cruises.
  const auto straight = demos::SpeedProfile::plan(demos::PathSpline::through({{0, 0}, {4, 0}}), 0.4);
  EXPECT_NEAR(straight.v_at(straight.duration_s() / 2), 0.4, 1e-12);
  // 4 m at 0.4 m/s plus the time lost accelerating and braking at 0.5 m/s^2.
  EXPECT_NEAR(straight.duration_s(), 4.0 / 0.4 + 0.4 / 0.5, 1e-6);
}

TEST(DemosDrive, AnalyticCommandsRespectLimitsAndReproduceThePath) {
  const demos::PathSpline p = curvy();
  const auto prof = demos::SpeedProfile::plan(p, 0.5);
  const auto cmd = demos::analytic_commands(p, prof);
  ASSERT_EQ(cmd.size(), static_cast<size_t>(std::ceil(prof.duration_s() / 0.1 - 1e-9)));
  for (size_t k = 0; k < cmd.size(); ++k) {
    EXPECT_GE(cmd[k].v_mps, 0.0);
    EXPECT_LE(cmd[k].v_mps, 0.5 + 1e-12);
    EXPECT_LE(std::abs(cmd[k].omega_rps), demos::kOmegaBudget_rps * 1.02);
    if (k > 0) { EXPECT_LE(std::abs(cmd[k].v_mps - cmd[k - 1].v_mps), demos::kMaxAccel_mps2 * 0.1 + 1e-9); }
  }
  const world2d::Pose2 start{p.position_at(0).x, p.position_at(0).y, p.heading_at(0)};
  const auto poses = demos::integrate_commands(start, cmd);
  double worst = 0.0, worst_heading = 0.0;
  for (size_t k = 0; k < poses.size(); ++k) {
    const double s = prof.s_at((k + 1) * 0.1);
    worst = std::max(worst, dist({poses[k].x, poses[k].y}, p.position_at(s)));
    worst_heading = std::max(worst_heading, std::abs(world2d::wrap_angle(poses[k].yaw - p.heading_at(s))));
  }
  // Stated tolerance: 5 mm in position; the heading is exact at step ends by construction.
  EXPECT_LT(worst, 0.005);
  EXPECT_LT(worst_heading, 1e-9);
  std::printf("analytic (v, omega) integrated: max position error %.2e m over %.2f m\n", worst, p.length_m());
  const auto end = poses.back();
  EXPECT_LT(dist({end.x, end.y}, p.position_at(p.length_m())), 0.005);
}

TEST(DemosDrive, DrivesTheDrawnPathWithinLimitsAndReplaysExactly) {
  const world2d::Scene scene = world2d::load_scene_by_name(kScenes, "living_room");
  const auto d = demo("living_room", "[[1.2, 2.0], [2.2, 2.85], [3.2, 3.15], [4.3, 3.2], [5.2, 3.7], [6.0, 3.85]]",
                      "position = [3.0, 1.3]");
  const demos::DrivenDemonstration r = demos::drive(d, scene);
  EXPECT_EQ(r.termination, world2d::Termination::goal);
  EXPECT_EQ(demos::rejection(d, r, scene), "");
  EXPECT_LT(r.max_path_deviation_m, 0.02);
  for (const auto& st : r.steps) {
    EXPECT_GE(st.command.v_mps, 0.0);
    EXPECT_LE(st.command.v_mps, world2d::kMaxLinear_mps);
    EXPECT_LE(std::abs(st.command.omega_rps), world2d::kMaxAngular_rps);
    EXPECT_GE(st.normalized[0], -1.0);
    EXPECT_LE(st.normalized[0], 1.0);
    EXPECT_LE(std::abs(st.normalized[1]), 1.0);
    const world2d::Action back = world2d::from_normalized(st.normalized[0], st.normalized[1]);
    EXPECT_EQ(back.v_mps, st.command.v_mps);
    EXPECT_EQ(back.omega_rps, st.command.omega_rps);
    EXPECT_DOUBLE_EQ(st.reward, st.done ? 10.0 + 0.1 : 0.1);  // demonstration rewards
  }
  // The runner's loop: reset with the spec and rng, feed commands() one by one.
  world2d::Episode ep;
  ep.reset(scene, demos::episode_rng(d), r.spec);
  const auto cmds = r.commands();
  ASSERT_EQ(cmds.size(), r.steps.size());
  for (size_t k = 0; k < cmds.size(); ++k) {
    const auto res = ep.step(cmds[k]);
    const auto p = ep.robot_pose();
    ASSERT_EQ(p.x, r.steps[k].robot_after.x) << "step " << k;
    ASSERT_EQ(p.y, r.steps[k].robot_after.y) << "step " << k;
    ASSERT_EQ(p.yaw, r.steps[k].robot_after.yaw) << "step " << k;
    ASSERT_EQ(res.termination, r.steps[k].termination);
  }
  EXPECT_TRUE(ep.done());
}

TEST(DemosDrive, FeedbackKeepsTheLagFromDrifting) {
  const world2d::Scene scene = world2d::load_scene_by_name(kScenes, "living_room");
  const auto d = demo("living_room", "[[1.2, 2.0], [2.2, 2.85], [3.2, 3.15], [4.3, 3.2], [5.2, 3.7], [6.0, 3.85]]",
                      "position = [3.0, 1.3]");
  demos::DriveOptions open_loop;
  open_loop.feedback = false;
  open_loop.max_path_deviation_m = 1.0;
  const auto with = demos::drive(d, scene);
  const auto without = demos::drive(d, scene, open_loop);
  std::printf("max deviation from the drawn path: %.4f m with feedback, %.4f m without\n", with.max_path_deviation_m,
              without.max_path_deviation_m);
  // Feedback that did nothing would send the open loop's commands and drift as far:
  // it must change commands and take a tenth or more off the drift.
  size_t changed = 0;
  for (size_t k = 0; k < std::min(with.steps.size(), without.steps.size()); ++k) {
    changed += with.steps[k].command.v_mps != without.steps[k].command.v_mps ||
               with.steps[k].command.omega_rps != without.steps[k].command.omega_rps;
  }
  EXPECT_GT(changed, with.steps.size() / 2);
  EXPECT_LT(with.max_path_deviation_m, 0.9 * without.max_path_deviation_m);
}

TEST(DemosDrive, APathThroughFurnitureIsRejectedWithFileAndTime) {
  const world2d::Scene scene = world2d::load_scene_by_name(kScenes, "living_room");
  // Straight across the dining table (x 2.3-4.1, y 3.65-4.55).
  const auto d = demo("living_room", "[[1.2, 3.2], [2.5, 4.1], [4.6, 4.0]]", "position = [3.0, 1.3]", "through_table.toml");
  const auto r = demos::drive(d, scene);
  EXPECT_EQ(r.termination, world2d::Termination::collision);
  const std::string why = demos::rejection(d, r, scene);
  EXPECT_EQ(why.rfind("through_table.toml: t=", 0), 0u) << why;
  EXPECT_NE(why.find("collision with furniture 'dining_table'"), std::string::npos) << why;
  try {
    demos::check(d, r, scene);
    FAIL() << "not rejected";
  } catch (const demos::DemonstrationError& e) {
    EXPECT_EQ(why, e.what());
  }
}

TEST(DemosDrive, AHumanWalkingIntoTheRobotIsRejected) {
  const world2d::Scene scene = world2d::load_scene_by_name(kScenes, "corridor");
  // The human walks down the corridor's middle, straight at the robot.
  const auto d = demo("corridor", "[[1.5, 0.9], [4.0, 0.9], [6.5, 0.9]]",
                      "trajectory = [[0.0, 8.5, 0.9], [8.0, 1.0, 0.9]]", "head_on.toml");
  const auto r = demos::drive(d, scene);
  const std::string why = demos::rejection(d, r, scene);
  EXPECT_EQ(why.rfind("head_on.toml: t=", 0), 0u) << why;
  EXPECT_NE(why.find("collision with human"), std::string::npos) << why;
}

TEST(DemosDrive, OtherRejections) {
  const world2d::Scene scene = world2d::load_scene_by_name(kScenes, "living_room");
  // A human placed inside the couch.
  auto d = demo("living_room", "[[1.2, 2.0], [3.2, 3.15], [6.0, 3.85]]", "position = [3.0, 0.5]", "in_couch.toml");
  auto why = demos::rejection(d, demos::drive(d, scene), scene);
  EXPECT_NE(why.find("in_couch.toml: the static human at (3.00, 0.50) overlaps"), std::string::npos) << why;
  // Too long for 150 steps at 0.1 m/s.
  d = demo("living_room", "[[1.2, 2.0], [3.2, 3.15], [6.0, 3.85]]", "position = [3.0, 1.3]", "slow.toml", 0.1);
  why = demos::rejection(d, demos::drive(d, scene), scene);
  EXPECT_NE(why.find("slow.toml: t=15.00 s (step 149): the goal (6.00, 3.85) is not reached (timeout"), std::string::npos)
      << why;
  // A human running.
  d = demo("living_room", "[[1.2, 2.0], [3.2, 3.15], [6.0, 3.85]]", "trajectory = [[0.0, 1.0, 2.6], [1.0, 6.0, 2.6]]",
           "run.toml");
  why = demos::rejection(d, demos::drive(d, scene), scene);
  EXPECT_NE(why.find("run.toml: t="), std::string::npos) << why;
  EXPECT_NE(why.find("m/s (limit 2.00 m/s)"), std::string::npos) << why;
  // Start and goal too close.
  d = demo("living_room", "[[1.2, 2.0], [2.0, 2.5]]", "position = [3.0, 1.3]", "short.toml");
  why = demos::rejection(d, demos::drive(d, scene), scene);
  EXPECT_NE(why.find("short.toml: start and goal are 0.94 m apart"), std::string::npos) << why;
  // A start inside furniture cannot even begin.
  d = demo("living_room", "[[3.0, 4.1], [5.0, 3.0]]", "position = [3.0, 1.3]", "inside.toml");
  try {
    demos::drive(d, scene);
    FAIL() << "no error";
  } catch (const demos::DemonstrationError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("inside.toml: t=0.00 s (step 0): cannot start", 0), 0u) << e.what();
  }
}

}  // namespace
