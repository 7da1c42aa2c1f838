// The shipped demonstrations: the index, every file loads, drives in its scene
// without collision, within the limits, to its goal and close to its drawn
// path; each scenario shows the preference it describes; one SVG per scenario.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <set>

#include "demos/demos.h"

namespace {

namespace fs = std::filesystem;
using world2d::Vec2;

const std::string kRoot = PERNAV_SOURCE_DIR;
const std::string kDir = kRoot + "/experiments/demonstrations";
const std::string kScenes = kRoot + "/experiments/scenes";
// Stated bound for the shipped files (tighter than the rejection bound).
constexpr double kShippedDeviation_m = 0.03;

double dist(Vec2 a, Vec2 b) { return std::hypot(a.x - b.x, a.y - b.y); }
Vec2 at(const world2d::Pose2& p) { return {p.x, p.y}; }

struct Loaded {
  demos::Scenario scenario;
  world2d::Scene scene;
  std::vector<demos::Demonstration> demos;
  std::vector<demos::DrivenDemonstration> driven;
};

const std::vector<Loaded>& all() {
  static const std::vector<Loaded> loaded = [] {
    std::vector<Loaded> out;
    for (demos::ScenarioDemonstrations& s : demos::load_all(kDir + "/index.toml")) {
      Loaded l;
      l.scenario = s.scenario;
      l.scene = world2d::load_scene_by_name(kScenes, s.scenario.scene);
      l.demos = std::move(s.demonstrations);
      for (const auto& d : l.demos) l.driven.push_back(demos::drive(d, l.scene));
      out.push_back(std::move(l));
    }
    return out;
  }();
  return loaded;
}

TEST(DemosData, IndexListsNineScenariosAndEveryFile) {
  const auto& v = all();
  ASSERT_EQ(v.size(), 9u);
  std::set<std::string> showcased, scenes, listed;
  int files = 0, dynamic = 0;
  for (const Loaded& l : v) {
    if (l.scenario.showcased) showcased.insert(l.scenario.name);
    scenes.insert(l.scenario.scene);
    EXPECT_GE(l.scenario.files.size(), 3u) << l.scenario.name;
    dynamic += l.scenario.human_static ? 0 : 1;
    for (const auto& f : l.scenario.files) {
      EXPECT_TRUE(listed.insert(f).second) << f << " listed twice";
      ++files;
    }
  }
  EXPECT_EQ(showcased, (std::set<std::string>{"couch_static", "desk_static", "armchair_encounter", "room_entrance"}));
  for (const char* s : {"living_room", "office", "kitchen", "bedroom", "corridor", "flat"}) EXPECT_TRUE(scenes.count(s)) << s;
  EXPECT_GE(dynamic, 3);
  EXPECT_LE(dynamic, 6);
  EXPECT_GE(files, 27);
  // No file in the folder is left out of the index.
  for (const auto& e : fs::directory_iterator(kDir)) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() == ".toml" && name != "index.toml") { EXPECT_TRUE(listed.count(name)) << name << " not in the index"; }
  }
}

TEST(DemosData, FilesAgreeWithTheIndex) {
  for (const Loaded& l : all()) {
    for (const auto& d : l.demos) {
      EXPECT_EQ(d.scene, l.scenario.scene) << d.source_path;
      EXPECT_EQ(d.scenario, l.scenario.name) << d.source_path;
      EXPECT_EQ(d.human_is_static(), l.scenario.human_static) << d.source_path;
      EXPECT_EQ(d.description, l.scenario.description) << d.source_path;
    }
  }
}

TEST(DemosData, EveryDemonstrationDrivesToItsGoalCleanly) {
  std::printf("%-34s %5s %8s %9s %9s %9s %9s %9s\n", "file", "steps", "dev_m", "min_hum_m", "length_m", "max_w",
              "dv/dt", "dw/dt");
  double worst = 0.0;
  for (const Loaded& l : all()) {
    for (size_t i = 0; i < l.demos.size(); ++i) {
      const auto& d = l.demos[i];
      const auto& r = l.driven[i];
      EXPECT_EQ(demos::rejection(d, r, l.scene), "") << d.source_path;
      EXPECT_EQ(r.termination, world2d::Termination::goal) << d.source_path;
      EXPECT_LE(r.steps.size(), static_cast<size_t>(world2d::kMaxEpisodeSteps));
      EXPECT_LT(r.max_path_deviation_m, kShippedDeviation_m) << d.source_path;
      for (const auto& st : r.steps) {
        EXPECT_GE(st.command.v_mps, 0.0);
        EXPECT_LE(st.command.v_mps, world2d::kMaxLinear_mps);
        EXPECT_LE(std::abs(st.command.omega_rps), world2d::kMaxAngular_rps);
        EXPECT_NE(st.termination, world2d::Termination::collision) << d.source_path << " step " << st.index;
      }
      worst = std::max(worst, r.max_path_deviation_m);
      // Command changes between steps (m/s^2, rad/s^2): the lag inversion and
      // the feedback are not acceleration limited, so these are reported.
      double max_w = 0, dv = 0, dw = 0;
      for (size_t k = 0; k < r.steps.size(); ++k) {
        max_w = std::max(max_w, std::abs(r.steps[k].command.omega_rps));
        if (k == 0) continue;
        dv = std::max(dv, std::abs(r.steps[k].command.v_mps - r.steps[k - 1].command.v_mps) / 0.1);
        dw = std::max(dw, std::abs(r.steps[k].command.omega_rps - r.steps[k - 1].command.omega_rps) / 0.1);
      }
      // Smooth enough to clone: within the profile's acceleration limit (plus
      // the feedback's share) and no ringing in omega.
      EXPECT_LE(dv, 1.2 * demos::kMaxAccel_mps2) << d.source_path;
      EXPECT_LE(dw, 8.0) << d.source_path;
      std::printf("%-34s %5zu %8.4f %9.2f %9.2f %9.2f %9.2f %9.2f\n", fs::path(d.source_path).filename().c_str(),
                  r.steps.size(), r.max_path_deviation_m, r.min_human_distance_m, d.path.length_m(), max_w, dv, dw);
    }
  }
  std::printf("worst deviation from a drawn path over all files: %.4f m\n", worst);
}

// ---- Each scenario shows what its description says --------------------------------

using Check = std::function<void(const demos::Demonstration&, const demos::DrivenDemonstration&)>;

double min_distance_to_human(const demos::Demonstration& d, const demos::DrivenDemonstration& r) {
  double m = 1e300;
  for (const auto& st : r.steps) m = std::min(m, dist(at(st.robot_after), st.human_after));
  (void)d;
  return m;
}

const std::map<std::string, Check>& scenario_checks() {
  static const std::map<std::string, Check> checks = {
      {"couch_static",
       [](const auto& d, const auto& r) {
         // Far side: between the table's ends it runs along the table (y > 2.9),
         // well away from the person at the couch.
         for (const auto& st : r.steps) {
           if (st.robot_after.x > 2.6 && st.robot_after.x < 4.1) { EXPECT_GT(st.robot_after.y, 2.9) << d.source_path; }
         }
         EXPECT_GT(min_distance_to_human(d, r), 1.5) << d.source_path;
         // An S-curve: the path's curvature changes sign.
         double lo = 0, hi = 0;
         for (double s = 0.2; s < d.path.length_m() - 0.2; s += 0.05) {
           lo = std::min(lo, d.path.curvature_at(s));
           hi = std::max(hi, d.path.curvature_at(s));
         }
         EXPECT_LT(lo, -0.2) << d.source_path;
         EXPECT_GT(hi, 0.2) << d.source_path;
       }},
      {"desk_static",
       [](const auto& d, const auto& r) {
         // A wide turn: it swings out to x > 2.8 and keeps > 1 m from the person.
         double max_x = 0;
         for (const auto& st : r.steps) max_x = std::max(max_x, st.robot_after.x);
         EXPECT_GT(max_x, 2.8) << d.source_path;
         EXPECT_GT(min_distance_to_human(d, r), 1.0) << d.source_path;
       }},
      {"armchair_encounter",
       [](const auto& d, const auto& r) {
         // The person walks towards the robot's start; the robot swings wide
         // (west of x = 4.6) before coming back to the armchair's side.
         const Vec2 h0 = d.human->position_at(0.0), h1 = d.human->position_at(d.human->end_s());
         const Vec2 s{d.start_pose().x, d.start_pose().y};
         EXPECT_LT(dist(h1, s), dist(h0, s) + 1e-9) << d.source_path;
         double min_x = 1e9;
         for (const auto& st : r.steps) min_x = std::min(min_x, st.robot_after.x);
         EXPECT_LT(min_x, 4.6) << d.source_path;
         EXPECT_GT(min_distance_to_human(d, r), 0.9) << d.source_path;
       }},
      {"room_entrance",
       [](const auto& d, const auto& r) {
         // The robot comes in through the door heading west, then turns left
         // (south) while the person goes out through the door behind it.
         EXPECT_GT(d.start_pose().x, 7.0);
         EXPECT_LT(d.goal().x, 7.0);
         double min_y_after_door = 1e9;
         for (const auto& st : r.steps) {
           if (st.robot_after.x < 6.8) min_y_after_door = std::min(min_y_after_door, st.robot_after.y);
         }
         EXPECT_LT(min_y_after_door, 2.0) << d.source_path;
         const Vec2 h0 = d.human->position_at(0.0), h1 = d.human->position_at(d.human->end_s());
         EXPECT_LT(h0.x, 7.0);
         EXPECT_GT(h1.x, 7.0);
         EXPECT_GT(min_distance_to_human(d, r), 0.7) << d.source_path;
       }},
      {"corridor_keep_right",
       [](const auto& d, const auto& r) {
         // Heading +x, the right-hand side is lower y: when they pass, the robot is below the person.
         const demos::DrivenStep* pass = &r.steps.front();
         for (const auto& st : r.steps) {
           if (std::abs(st.robot_after.x - st.human_after.x) < std::abs(pass->robot_after.x - pass->human_after.x)) pass = &st;
         }
         EXPECT_LT(pass->robot_after.y + 0.4, pass->human_after.y) << d.source_path;
         EXPECT_LT(pass->robot_after.y, 0.9) << d.source_path;
       }},
      {"kitchen_counter_static",
       [](const auto& d, const auto& r) {
         // Never in the gap between the island and the person at the counter:
         // beside the island the robot is always below it.
         const world2d::Scene scene = world2d::load_scene_by_name(kScenes, "kitchen");
         const auto island = std::find_if(scene.furniture.begin(), scene.furniture.end(),
                                          [](const world2d::Block& b) { return b.name == "island"; });
         ASSERT_NE(island, scene.furniture.end());
         double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
         for (const Vec2& p : island->footprint) {
           x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
         }
         ASSERT_GT(d.static_human->y, y1);  // the person is on the counter side
         for (const auto& st : r.steps) {
           if (st.robot_after.x > x0 && st.robot_after.x < x1) { EXPECT_LT(st.robot_after.y, y0) << d.source_path; }
         }
         EXPECT_GT(min_distance_to_human(d, r), 1.0) << d.source_path;
       }},
      {"bedroom_bed_static",
       [](const auto& d, const auto& r) {
         // Round the person at the foot of the bed (y 2.4) at > 1.1 m, not along the bed.
         EXPECT_GT(min_distance_to_human(d, r), 1.1) << d.source_path;
         double min_y = 1e9;
         for (const auto& st : r.steps) {
           if (st.robot_after.x > 1.9 && st.robot_after.x < 3.1) min_y = std::min(min_y, st.robot_after.y);
         }
         EXPECT_LT(min_y, 1.2) << d.source_path;
       }},
      {"flat_hall_crossing",
       [](const auto& d, const auto& r) {
         // The robot reaches the person's crossing line only after the person
         // has left the hall into the living room (y < 4.5): it passes behind.
         for (const auto& st : r.steps) {
           if (st.robot_after.x > 2.3 && st.robot_after.x < 3.2) { EXPECT_LT(st.human_after.y, 4.5) << d.source_path; }
         }
         EXPECT_GT(d.start_delay_s, 0.0);
       }},
      {"office_front_approach",
       [](const auto& d, const auto& r) {
         // The person ends facing where they walked; the robot ends in front of
         // them, having started behind them.
         const double T = d.human->end_s();
         const Vec2 h = d.human->position_at(T), v = d.human->velocity_at(T - 0.5);
         const double n = std::hypot(v.x, v.y);
         ASSERT_GT(n, 0.0);
         const Vec2 facing{v.x / n, v.y / n};
         const auto& last = r.steps.back().robot_after;
         EXPECT_GT((last.x - h.x) * facing.x + (last.y - h.y) * facing.y, 0.5) << d.source_path;
         const auto s = d.start_pose();
         EXPECT_LT((s.x - h.x) * facing.x + (s.y - h.y) * facing.y, 0.0) << d.source_path;
         EXPECT_GT(min_distance_to_human(d, r), 0.8) << d.source_path;
       }},
  };
  return checks;
}

TEST(DemosData, EachScenarioShowsItsPreference) {
  for (const Loaded& l : all()) {
    const auto it = scenario_checks().find(l.scenario.name);
    ASSERT_NE(it, scenario_checks().end()) << "no check for " << l.scenario.name;
    for (size_t i = 0; i < l.demos.size(); ++i) it->second(l.demos[i], l.driven[i]);
  }
}

TEST(DemosData, WritesOnePicturePerScenario) {
  const fs::path out = PERNAV_DEMOS_SVG_DIR;
  fs::create_directories(out);
  for (const Loaded& l : all()) {
    const std::string svg = demos::scenario_svg(l.scene, l.scenario.name + ": " + l.scenario.title, l.demos, l.driven);
    const fs::path file = out / (l.scenario.name + ".svg");
    demos::write_file_atomically(file.string(), svg);
    EXPECT_GT(fs::file_size(file), 2000u);
    EXPECT_EQ(svg.rfind("<svg", 0), 0u);
    EXPECT_NE(svg.find("</svg>"), std::string::npos);
  }
  std::printf("pictures in %s\n", out.c_str());
}

}  // namespace

namespace {

TEST(DemosData, DrivingIsDeterministic) {
  // Driving again gives the same commands and poses, bit for bit.
  const Loaded& l = all().at(3);
  const auto again = demos::drive(l.demos[0], l.scene);
  const auto& first = l.driven[0];
  ASSERT_EQ(again.steps.size(), first.steps.size());
  for (size_t k = 0; k < again.steps.size(); ++k) {
    ASSERT_EQ(again.steps[k].command.v_mps, first.steps[k].command.v_mps) << k;
    ASSERT_EQ(again.steps[k].command.omega_rps, first.steps[k].command.omega_rps) << k;
    ASSERT_EQ(again.steps[k].robot_after.x, first.steps[k].robot_after.x) << k;
    ASSERT_EQ(again.steps[k].robot_after.y, first.steps[k].robot_after.y) << k;
    ASSERT_EQ(again.steps[k].human_after.x, first.steps[k].human_after.x) << k;
  }
}

}  // namespace
