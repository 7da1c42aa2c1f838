// The personas (issue 33): the shipped persona folders keep the paper's
// situations and show their specs' preferences; the generator meets seeded
// requests, is deterministic, and refuses impossible requests and bad specs.
// Expected sides and clearances come from the spec files (read here with
// toml++, not the code under test) and from the paper's driven files.
#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "common/rng.h"
#include "personas/personas.h"

namespace {

namespace fs = std::filesystem;
const std::string kRoot = PERNAV_SOURCE_DIR;
const std::string kPaper = kRoot + "/experiments/demonstrations/index.toml";
const std::string kScenes = kRoot + "/experiments/scenes";
const std::string kSpecs = kRoot + "/experiments/persona-specs";
const std::string kPersonas = kRoot + "/experiments/demonstrations/personas";

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

metrics::PassingSide side_word(const std::string& w) {
  return w == "left" ? metrics::PassingSide::left : w == "right" ? metrics::PassingSide::right : metrics::PassingSide::not_passed;
}

const std::map<std::string, demos::Demonstration>& paper_files() {
  static const auto m = [] {
    std::map<std::string, demos::Demonstration> out;
    for (auto& sd : demos::load_all(kPaper)) {
      for (auto& d : sd.demonstrations) out[fs::path(d.source_path).filename().string()] = d;
    }
    return out;
  }();
  return m;
}

metrics::Passing measured(const demos::Demonstration& d) {
  const world2d::Scene scene = world2d::load_scene_by_name(kScenes, d.scene);
  return metrics::passing_of_person(personas::record_of(demos::drive(d, scene)));
}

void expect_same_situation(const demos::Demonstration& a, const demos::Demonstration& p, const std::string& what) {
  EXPECT_EQ(a.scene, p.scene) << what;
  EXPECT_EQ(a.scenario, p.scenario) << what;
  EXPECT_EQ(a.path.points().front().x, p.path.points().front().x) << what;
  EXPECT_EQ(a.path.points().front().y, p.path.points().front().y) << what;
  EXPECT_EQ(a.path.points().back().x, p.path.points().back().x) << what;
  EXPECT_EQ(a.path.points().back().y, p.path.points().back().y) << what;
  // The start delay is what the robot does, not the situation: it may differ.
  ASSERT_EQ(a.human_is_static(), p.human_is_static()) << what;
  if (p.static_human) {
    EXPECT_EQ(a.static_human->x, p.static_human->x) << what;
    EXPECT_EQ(a.static_human->y, p.static_human->y) << what;
  } else {
    ASSERT_EQ(a.human->points().size(), p.human->points().size()) << what;
    for (size_t i = 0; i < p.human->points().size(); ++i) {
      EXPECT_EQ(a.human->points()[i].t_s, p.human->points()[i].t_s) << what;
      EXPECT_EQ(a.human->points()[i].x, p.human->points()[i].x) << what;
      EXPECT_EQ(a.human->points()[i].y, p.human->points()[i].y) << what;
    }
  }
}

class ShippedPersona : public ::testing::TestWithParam<std::string> {};

// (a) every file loads, drives cleanly and keeps the paper's situation (start,
// goal, human, scene; the robot's start delay may differ).
TEST_P(ShippedPersona, EveryFileDrivesAndKeepsThePaperSituation) {
  const std::string index = kPersonas + "/" + GetParam() + "/index.toml";
  const auto all = demos::load_all(index);
  ASSERT_EQ(all.size(), 9u);
  const toml::table top = toml::parse_file(index);
  EXPECT_EQ(top["persona"].value_or(std::string()), GetParam());
  EXPECT_FALSE(top["persona_description"].value_or(std::string()).empty());
  for (const auto& sd : all) {
    const world2d::Scene scene = world2d::load_scene_by_name(kScenes, sd.scenario.scene);
    ASSERT_EQ(sd.demonstrations.size(), 3u) << sd.scenario.name;
    for (const auto& d : sd.demonstrations) {
      const std::string name = fs::path(d.source_path).filename().string();
      const auto driven = demos::drive(d, scene);
      EXPECT_EQ(demos::rejection(d, driven, scene), "") << d.source_path;
      ASSERT_TRUE(paper_files().count(name)) << name;
      expect_same_situation(d, paper_files().at(name), d.source_path);
    }
  }
}

// (b) per scenario of the spec: the requested side, clearance and obstacle side.
TEST_P(ShippedPersona, ShowsItsSpecsPreference) {
  const toml::table spec = toml::parse_file(kSpecs + "/" + GetParam() + ".toml");
  const auto all = demos::load_all(kPersonas + "/" + GetParam() + "/index.toml");
  const toml::array* list = spec["scenario"].as_array();
  ASSERT_NE(list, nullptr);
  std::printf("%-28s %-6s %-6s %9s %9s\n", "file", "paper", "here", "paper_m", "here_m");
  for (const auto& node : *list) {
    const toml::table& q = *node.as_table();
    const std::string scenario = q["name"].value_or(std::string());
    const auto sd = std::find_if(all.begin(), all.end(), [&](const auto& s) { return s.scenario.name == scenario; });
    ASSERT_NE(sd, all.end()) << scenario;
    const world2d::Scene scene = world2d::load_scene_by_name(kScenes, sd->scenario.scene);
    for (const auto& d : sd->demonstrations) {
      const std::string name = fs::path(d.source_path).filename().string();
      const auto rec = personas::record_of(demos::drive(d, scene));
      const auto p = metrics::passing_of_person(rec);
      const auto paper = measured(paper_files().at(name));
      const std::string side = q["person_side"].value_or(std::string("any"));
      if (side != "any") EXPECT_EQ(metrics::to_string(p.side), side) << name;
      if (auto c = q["clearance_m"].value<double>()) EXPECT_GE(p.closest_m, *c) << name;
      if (auto o = q["obstacle"].value<std::string>()) {
        const auto centre = personas::furniture_centre(scene, *o);
        const auto po = metrics::passing_of_point(rec, centre.x, centre.y);
        EXPECT_EQ(po.side, side_word(q["obstacle_side"].value_or(std::string()))) << name << " " << *o;
      }
      // wide_berth keeps more room than the paper (2x is out of reach: the spec's comments).
      if (GetParam() == "wide_berth") EXPECT_GT(p.closest_m, paper.closest_m + 0.05) << name;
      std::printf("%-28s %-6s %-6s %9.2f %9.2f\n", name.c_str(), metrics::to_string(paper.side), metrics::to_string(p.side),
                  paper.closest_m, p.closest_m);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Shipped, ShippedPersona, ::testing::Values("opposite_side", "wide_berth"));

// (c) a seeded batch: the paper's situations with the start jittered by up to
// 0.2 m and a side/clearance drawn among the ones known feasible (the paper's
// own side at 0.5 m; the shipped personas' requests).
TEST(PersonaGenerator, SeededBatchMeetsItsRequests) {
  struct Choice {
    std::string side;
    double clearance_m;
    std::string obstacle, obstacle_side;
    double cruise_mps;
  };
  const std::map<std::string, std::vector<Choice>> feasible = {
      {"kitchen_counter_static", {{"left", 0.5, "", "", 0}, {"left", 0.5, "island", "right", 0}}},
      {"room_entrance", {{"right", 0.5, "", "", 0}, {"left", 0, "", "", 0.5}, {"right", 0.95, "", "", 0.5}}},
      {"armchair_encounter", {{"left", 0.5, "", "", 0}, {"left", 1.5, "", "", 0.5}}},
      {"corridor_keep_right", {{"left", 0.5, "", "", 0}, {"left", 0.7, "", "", 0}}},
      {"couch_static", {{"right", 0.5, "", "", 0}, {"right", 1.4, "", "", 0}}},
      {"desk_static", {{"right", 0.5, "", "", 0}}},
      {"bedroom_bed_static", {{"right", 0.5, "", "", 0}}},
      {"flat_hall_crossing", {{"right", 0.5, "", "", 0}}},
      {"office_front_approach", {{"any", 0.5, "", "", 0}}},
  };
  common::Rng rng(20230601, "personas_test/batch");
  int total = 0, met = 0;
  for (int round = 0; round < 2; ++round) {
    for (const auto& sd : demos::load_all(kPaper)) {
      const world2d::Scene scene = world2d::load_scene_by_name(kScenes, sd.scenario.scene);
      for (size_t k = 0; k < sd.demonstrations.size(); ++k) {
        if (round == 1 && k == 2) continue;  // 27 + 18 = 45 requests
        const auto& choices = feasible.at(sd.scenario.name);
        const Choice& ch = choices[rng.below(choices.size())];
        demos::Demonstration d = sd.demonstrations[k];
        std::vector<world2d::Vec2> pts = d.path.points();
        // A start the scene allows (world2d's sampling margin), else drawn again.
        const world2d::Vec2 s0 = pts.front();
        do {
          const double r = rng.uniform(0.0, 0.2), a = rng.uniform(0.0, 6.283185307179586);
          pts.front() = {std::round((s0.x + r * std::cos(a)) * 100) / 100, std::round((s0.y + r * std::sin(a)) * 100) / 100};
        } while (world2d::distance_to_obstacles(scene, pts.front()) <= world2d::kRobotRadius_m + world2d::kSampleMargin_m);
        d.path = demos::PathSpline::through(pts);
        personas::ScenarioRequest q;
        q.scenario = sd.scenario.name;
        q.person_side = ch.side == "left" ? personas::Side::left : ch.side == "right" ? personas::Side::right : personas::Side::any;
        if (ch.clearance_m > 0) q.clearance_m = ch.clearance_m;
        if (ch.cruise_mps > 0) q.cruise_speed_mps = ch.cruise_mps;
        if (!ch.obstacle.empty()) {
          q.obstacle = ch.obstacle;
          q.obstacle_side = ch.obstacle_side == "left" ? personas::Side::left : personas::Side::right;
        }
        personas::PlanSettings s;
        s.seed = 7 + total;
        ++total;
        try {
          const auto p = personas::plan_demonstration(d, scene, q, "batch", {}, s, k);
          // Judged again here, from the file's bytes.
          const auto back = demos::parse_demonstration(p.toml, "batch.toml");
          const auto driven = demos::drive(back, scene);
          const auto pass = metrics::passing_of_person(personas::record_of(driven));
          bool ok = demos::rejection(back, driven, scene).empty();
          if (ch.side != "any") ok = ok && pass.side == side_word(ch.side);
          if (ch.clearance_m > 0) ok = ok && pass.closest_m >= ch.clearance_m;
          met += ok ? 1 : 0;
          if (!ok) std::printf("missed: %s %zu side %s closest %.2f\n", q.scenario.c_str(), k + 1, metrics::to_string(pass.side), pass.closest_m);
        } catch (const personas::PersonaError& e) {
          std::printf("refused: %s\n", e.what());
        }
      }
    }
  }
  std::printf("seeded batch: %d of %d requests met (%.1f %%)\n", met, total, 100.0 * met / total);
  EXPECT_GE(total, 40);
  EXPECT_GE(met, 0.95 * total);
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("pernav_personas_test_" + name);
  fs::remove_all(d);
  return d;
}

// (d) the same seed gives the same bytes.
TEST(PersonaGenerator, SameSeedSameBytes) {
  const auto spec = personas::load_persona_spec(kSpecs + "/wide_berth.toml", kPaper, kScenes);
  personas::PlanSettings s;
  s.seed = 3;
  const fs::path a = fresh_dir("seed_a"), b = fresh_dir("seed_b");
  personas::generate_persona(spec, kPaper, kScenes, a.string(), s);
  personas::generate_persona(spec, kPaper, kScenes, b.string(), s);
  int files = 0;
  for (const auto& e : fs::directory_iterator(a)) {
    EXPECT_EQ(read(e.path()), read(b / e.path().filename())) << e.path();
    ++files;
  }
  EXPECT_EQ(files, 3 * 3 + 1);
  // And the folder loads like the paper's, inherited files by relative path.
  EXPECT_EQ(demos::load_all((a / "index.toml").string()).size(), 9u);
}

// (e) an impossible request is refused naming the spec's line and the scenario.
TEST(PersonaGenerator, RefusesAWallSideRequest) {
  const fs::path dir = fresh_dir("impossible");
  fs::create_directories(dir);
  const std::string spec_path = (dir / "spec.toml").string();
  std::ofstream(spec_path) << "name = \"x\"\ndescription = \"d\"\n\n[[scenario]]\nname = \"corridor_keep_right\"\n"
                              "person_side = \"right\"\nclearance_m = 1.5\n";
  const auto spec = personas::load_persona_spec(spec_path, kPaper, kScenes);
  try {
    personas::generate_persona(spec, kPaper, kScenes, (dir / "out").string(), {});
    FAIL() << "not refused";
  } catch (const personas::PersonaError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(spec_path + ":5:"), std::string::npos) << m;
    EXPECT_NE(m.find("corridor_keep_right"), std::string::npos) << m;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(PersonaSpec, BadSpecsNameFileAndLine) {
  const std::string head = "name = \"x\"\ndescription = \"d\"\n\n[[scenario]]\n";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"name = \"no_such_scenario\"\nperson_side = \"left\"\n", ":5:"},
      {"name = \"couch_static\"\nperson_side = \"sideways\"\n", ":6:"},
      {"name = \"couch_static\"\nperson_side = \"left\"\nobstacle = \"piano\"\nobstacle_side = \"left\"\n", ":7:"},
      {"name = \"couch_static\"\nperson_side = \"left\"\nclearance_m = 9.0\n", ":7:"},
      {"name = \"couch_static\"\nperson_side = \"left\"\ncolour = \"red\"\n", ":7:"},
      {"name = \"couch_static\"\nperson_side = \"left\"\nstart_delay_s = \"soon\"\n", ":7:"},
      {"name = \"couch_static\"\nperson_side = \"left\"\nstart_delay_s = 11.0\n", ":7:"},
  };
  for (const auto& [body, line] : bad) {
    try {
      personas::parse_persona_spec(head + body, "bad.toml", kPaper, kScenes);
      ADD_FAILURE() << "accepted: " << body;
    } catch (const personas::PersonaError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("bad.toml" + line, 0), 0u) << e.what();
    }
  }
}

// start_delay_s: a number is the only delay; "any" tries the paper's first,
// then the grid nearest to it (ties: the shorter).
TEST(PersonaSpec, StartDelay) {
  const std::string head = "name = \"x\"\ndescription = \"d\"\n\n[[scenario]]\nname = \"flat_hall_crossing\"\nperson_side = \"right\"\n";
  const auto fixed = personas::parse_persona_spec(head + "start_delay_s = 0.5\n", "s.toml", kPaper, kScenes);
  EXPECT_EQ(personas::start_delays_to_try(fixed.scenarios.at(0), 1.5), std::vector<double>{0.5});
  const auto kept = personas::parse_persona_spec(head, "s.toml", kPaper, kScenes);
  EXPECT_EQ(personas::start_delays_to_try(kept.scenarios.at(0), 1.5), std::vector<double>{1.5});
  const auto any = personas::parse_persona_spec(head + "start_delay_s = \"any\"\n", "s.toml", kPaper, kScenes);
  const auto d = personas::start_delays_to_try(any.scenarios.at(0), 1.5);
  ASSERT_EQ(d.size(), 25u);  // 1.5, then 0..6 s every 0.25 s without 1.5
  EXPECT_EQ(std::vector<double>(d.begin(), d.begin() + 5), (std::vector<double>{1.5, 1.25, 1.75, 1.0, 2.0}));
  EXPECT_EQ(d.back(), 6.0);
}

TEST(PersonaIndex, AcceptsPersonaKeysAndObstacle) {
  const fs::path dir = fresh_dir("index");
  fs::create_directories(dir);
  std::ofstream(dir / "index.toml") << "persona = \"p\"\npersona_description = \"d\"\n\n[[scenario]]\nname = \"couch_static\"\n"
                                       "scene = \"living_room\"\ntitle = \"t\"\ndescription = \"d\"\nhuman = \"static\"\n"
                                       "showcased = true\nobstacle = \"dining_table\"\nfiles = [\"" +
                                           fs::relative(kRoot + "/experiments/demonstrations/couch_static_1.toml", dir).string() + "\"]\n";
  const auto all = demos::load_all((dir / "index.toml").string());
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].scenario.obstacle, "dining_table");
  EXPECT_EQ(all[0].demonstrations.size(), 1u);
}

}  // namespace
