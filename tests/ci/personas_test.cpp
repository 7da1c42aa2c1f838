// The persona cross-evaluation on the ci manifest's run (fixture ci_run):
// the matrix's cells are what its own episode and reference lists give when
// counted here, its paper column agrees with the analysis (a separate code
// path over the same episodes), the references show the sides the specs ask
// for, and every claim of claims/personas.toml has a verdict.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "engine/graph.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kRun = PERNAV_CI_RUN_DIR;

json artifact(const std::string& stage, const std::string& file) {
  for (const auto& e : fs::directory_iterator(kRun / "artifacts" / stage)) {
    if (fs::exists(e.path() / file)) return json::parse(runner::read_file(e.path() / file));
  }
  ADD_FAILURE() << "no " << stage << " artifact with " << file;
  return json();
}

const json& matrix() {
  static const json m = artifact("personas", "persona_matrix.json");
  return m;
}

const json& pooled(const std::string& row, const std::string& column, const std::string& metric) {
  for (const json& c : matrix().at("cells")) {
    if (c.at("scenario").is_null() && c.at("row") == row && c.at("column") == column && c.at("metric") == metric) return c;
  }
  static const json none;
  ADD_FAILURE() << "no pooled cell " << row << " vs " << column << " " << metric;
  return none;
}

TEST(CiPersonas, EachCellCountsItsRowsEpisodesOnItsColumnsSides) {
  std::map<std::tuple<std::string, std::string, std::string>, json> refs;  // persona, scenario, file
  for (const json& r : matrix().at("references")) refs[{r.at("persona"), r.at("scenario"), r.at("file")}] = r;
  size_t cells = 0;
  for (const std::string row : matrix().at("rows")) {
    for (const std::string column : matrix().at("columns")) {
      int agree = 0, n = 0;
      for (const json& e : matrix().at("episodes")) {
        if (e.at("row") != row) continue;
        const json& ref = refs.at({column, e.at("scenario"), e.at("file")});
        agree += e.at("side") == ref.at("side") && e.at("obstacle_side") == ref.at("obstacle_side");
        ++n;
      }
      ASSERT_GT(n, 0) << row;
      const json& cell = pooled(row, column, "side_agreement");
      EXPECT_EQ(cell.at("episodes"), n) << row << " vs " << column;
      EXPECT_NEAR(cell.at("mean").at("point").get<double>(), double(agree) / n, 1e-12) << row << " vs " << column;
      ++cells;
    }
  }
  EXPECT_EQ(cells, 4u * 3u);
}

TEST(CiPersonas, ThePaperColumnIsTheAnalysisFrechet) {
  const json frechet = artifact("analysis", "frechet.json");
  for (const std::string row : matrix().at("rows")) {
    double sum = 0;
    int n = 0;
    for (const json& f : frechet) {
      if (f.at("config") != row) continue;
      sum += f.at("f_t_star_m").get<double>();
      ++n;
    }
    ASSERT_GT(n, 0) << row;
    EXPECT_NEAR(pooled(row, "paper", "f_t_star_m").at("mean").at("point").get<double>(), sum / n, 1e-12) << row;
  }
}

TEST(CiPersonas, TheReferencesPassOnTheSidesTheSpecsAskFor) {
  // room_entrance: the paper gives way to the left, the person on the robot's
  // right; opposite_side gives way to the right (experiments/persona-specs).
  std::map<std::string, std::set<std::string>> sides;
  for (const json& r : matrix().at("references")) {
    if (r.at("scenario") == "room_entrance") sides[r.at("persona")].insert(r.at("side").get<std::string>());
  }
  EXPECT_EQ(sides["paper"], std::set<std::string>{"right"});
  EXPECT_EQ(sides["opposite_side"], std::set<std::string>{"left"});
  EXPECT_EQ(sides["wide_berth"], std::set<std::string>{"right"});
}

TEST(CiPersonas, EveryClaimHasAVerdict) {
  const json claims = artifact("personas", "persona_claims.json");
  const std::string text = runner::read_file(fs::path(PERNAV_SOURCE_DIR) / "experiments/claims/personas.toml");
  size_t in_file = 0;
  for (size_t at = text.find("[[claim]]"); at != std::string::npos; at = text.find("[[claim]]", at + 1)) ++in_file;
  ASSERT_EQ(claims.at("claims").size(), in_file);
  size_t evaluated = 0;
  for (const json& c : claims.at("claims")) evaluated += c.at("verdict") != "not evaluated";
  EXPECT_GT(evaluated, 0u);  // ci's scenarios include room_entrance and armchair_encounter
}

}  // namespace
