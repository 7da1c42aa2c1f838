// The results as JSON (README: "Output"), and the table from the analysis
// stage's episodes.
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "claims/claims.h"

namespace claims {

namespace {
using nlohmann::json;

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json interval(const Interval& i) { return {{"point", number(i.point)}, {"ci", {number(i.lo), number(i.hi)}}}; }

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

const char* compare_name(Compare c) {
  static const char* names[] = {"best_of_set", "less", "greater", "not_worse", "at_least", "at_most", "smaller_gap"};
  return names[int(c)];
}

json figure_json(const Figure& f) {
  json j = {{"operand", f.operand},
            {"metric", f.metric},
            {"seeds", f.seeds},
            {"episodes", f.episodes},
            {"episodes_before_where", f.episodes_before_where},
            {"mean", interval(f.mean)},
            {"iqm", interval(f.iqm)}};
  j["t_star"] = f.t_star ? interval(*f.t_star) : json(nullptr);
  return j;
}

// One line for the claims table: the statistic, its interval and what stands behind it.
std::string summary(const TestResult& t) {
  if (t.verdict == Verdict::not_evaluated) return "not evaluated: " + t.reason;
  std::string s = t.statement + " = " + fmt(t.value.point) + " [" + fmt(t.value.lo) + ", " + fmt(t.value.hi) +
                  "], claimed " + (t.claimed_above ? "> " : "< ") + fmt(t.boundary);
  if (t.probability_of_improvement) s += "; P(improvement) " + fmt(t.probability_of_improvement->point);
  // t.seeds counts training runs over every configuration of the test; the
  // interval's unit is a configuration's seed, so name its fewest too.
  s += "; " + std::to_string(t.seeds) + " training runs (fewest seeds of a configuration: " +
       std::to_string(t.fewest_seeds) + "), " + std::to_string(t.episodes) + " episodes";
  if (t.unit == "episode") s += " (one seed: interval over episodes)";
  // Measured by claims_coverage (README): the percentile bootstrap over so few seeds undercovers.
  if (t.unit == "seed" && t.fewest_seeds < 10) {
    s += " (" + std::to_string(t.fewest_seeds) + " seeds: the interval is narrower than its confidence says)";
  }
  return s;
}

json test_json(const Test& test, const TestResult& t) {
  json j = {{"compare", compare_name(test.compare)},
            {"aggregate", test.aggregate == Aggregate::iqm      ? "iqm"
                          : test.aggregate == Aggregate::median ? "median"
                                                                : "mean"},
            {"verdict", to_string(t.verdict)},
            {"summary", summary(t)}};
  if (t.verdict == Verdict::not_evaluated) {
    j["reason"] = t.reason;
    return j;
  }
  j["statement"] = t.statement;
  j["value"] = interval(t.value);
  j["boundary"] = t.boundary;
  j["claimed_side"] = t.claimed_above ? "above" : "below";
  j["unit"] = t.unit;
  j["seeds"] = t.seeds;
  j["episodes"] = t.episodes;
  j["fewest_seeds"] = t.fewest_seeds;
  j["probability_of_improvement"] =
      t.probability_of_improvement ? interval(*t.probability_of_improvement) : json(nullptr);
  j["figures"] = json::array();
  for (const auto& f : t.figures) j["figures"].push_back(figure_json(f));
  return j;
}

}  // namespace

std::string results_json(const ClaimsFile& file, const std::vector<ClaimResult>& results) {
  json claims = json::array();
  for (const ClaimResult& r : results) {
    json tests = json::array();
    std::string ours;
    for (size_t i = 0; i < r.tests.size(); ++i) {
      tests.push_back(test_json(r.claim->tests[i], r.tests[i]));
      ours += (ours.empty() ? "" : " | ") + tests.back()["summary"].get<std::string>();
    }
    const json holds = r.verdict == Verdict::supported      ? json(true)
                       : r.verdict == Verdict::contradicted ? json(false)
                                                            : json(nullptr);
    claims.push_back({{"id", r.claim->id},
                      {"claim", r.claim->text},
                      {"paper", r.claim->paper},
                      {"verdict", to_string(r.verdict)},
                      {"ours", ours},
                      {"holds", holds},
                      {"tests", tests}});
  }
  const Settings& s = file.statistics;
  const json statistics = {
      {"claims_file", file.path},
      {"resamples", s.resamples},
      {"confidence", s.confidence},
      {"seed", s.seed},
      {"method", "stratified bootstrap over training seeds (episodes with one seed), percentile interval"}};
  return json{{"statistics", statistics}, {"claims", claims}}.dump(1) + "\n";
}

Table make_table(const std::vector<EvaluatedRun>& runs) {
  Table t;
  for (const EvaluatedRun& r : runs) {
    auto c = std::find_if(t.configurations.begin(), t.configurations.end(),
                          [&](const Configuration& x) { return x.name == r.configuration; });
    if (c == t.configurations.end())
      c = t.configurations.insert(t.configurations.end(), {r.configuration, r.ablation, {}});
    auto run = std::find_if(c->runs.begin(), c->runs.end(), [&](const Run& x) { return x.seed == r.seed; });
    if (run == c->runs.end()) run = c->runs.insert(c->runs.end(), {r.seed, {}});
    for (const EvaluatedEpisode& e : r.episodes) {
      Episode out;
      out.human_mode = e.human_mode;
      out.scenario = e.scenario;
      out.stratum = e.scenario.empty() ? "human mode " + std::to_string(e.human_mode) : e.scenario;
      const bool collision = e.outcome == "collision";
      out.values = {{"success", double(e.outcome == "success")},
                    {"collision", double(collision)},
                    {"timeout", double(e.outcome == "timeout")},
                    {"collision_human", double(collision && e.collided_with == "human")},
                    {"collision_wall", double(collision && e.collided_with == "wall")},
                    {"collision_furniture", double(collision && e.collided_with == "furniture")}};
      for (auto [name, v] : {std::pair{"t_star", &e.t_star},
                             {"f_t_star_m", &e.f_t_star_m},
                             {"frechet_m", &e.frechet_m},
                             {"discrete_frechet_m", &e.discrete_frechet_m}}) {
        if (*v) out.values[name] = **v;
      }
      for (const auto& [k, v] : e.social) out.values[k] = v;
      run->episodes.push_back(std::move(out));
    }
  }
  return t;
}

std::string evaluate_claims_file(const std::string& claims_path, const std::vector<EvaluatedRun>& runs) {
  const ClaimsFile file = load_claims(claims_path);
  return results_json(file, evaluate(file, make_table(runs)));
}

}  // namespace claims
