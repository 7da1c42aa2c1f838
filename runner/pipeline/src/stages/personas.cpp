// The `personas` stage (issue 33): does a controller do what *its* person
// showed it, and not what another person showed? Every scenario episode of
// the matrix's row controllers is measured against every column persona's
// demonstration of the same situation (personas share start, goal and human
// and differ in the path only, which the planner checks): the passing side
// (experiments/metrics/README.md), the closest approach's error, f(t*) and F.
// Rows x columns form a claims table ("ROW vs COLUMN") whose aggregates with
// intervals across training seeds are the matrix, pooled and per scenario;
// personas.claims is decided on it. Outputs: persona_matrix.json,
// persona_claims.json (with a claims file).
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>

#include "claims/claims.h"
#include "demos/demos.h"
#include "job_names.h"
#include "metrics/passing.h"
#include "personas/personas.h"
#include "plan.h"
#include "scoring.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Situation = std::pair<std::string, std::string>;  // scenario, file name

// What one persona's demonstration of a situation did.
struct Reference {
  metrics::Curve drawn;
  metrics::Passing person;
  std::optional<metrics::Passing> obstacle;
};

std::optional<metrics::Passing> obstacle_passing(const metrics::EpisodeRecord& r, const json& obstacle) {
  if (obstacle.is_null()) return std::nullopt;
  const json& c = obstacle.at("centre");
  return metrics::passing_of_point(r, c[0].get<double>(), c[1].get<double>());
}

std::string situation_file(const json& ref_or_summary, const char* key) {
  return fs::path(ref_or_summary.at(key).get<std::string>()).filename().string();
}

// Every column persona's references, by situation.
std::map<std::string, std::map<Situation, Reference>> read_references(const StageContext& ctx, json& out) {
  std::map<std::string, std::map<Situation, Reference>> refs;
  const json& obstacles = ctx.job.params.at("obstacles");
  for (const json& column : ctx.job.params.at("columns")) {
    const std::string persona = column.at("persona").get<std::string>();
    for (const json& ref : column.at("files")) {
      const DrivenFile driven = drive_demonstration(ref, ctx.manifest_dir);
      const std::string scenario = ref.at("scenario").get<std::string>();
      const metrics::EpisodeRecord record = personas::record_of(driven.driven);
      Reference r;
      for (const auto& v : driven.demo.path.sampled(0.05)) r.drawn.push_back({v.x, v.y});
      r.person = metrics::passing_of_person(record);
      r.obstacle = obstacle_passing(record, obstacles.value(scenario, json()));
      json drawn = json::array();
      for (const auto& p : r.drawn) drawn.push_back({p.x, p.y});
      out.push_back({{"persona", persona},
                     {"scenario", scenario},
                     {"file", situation_file(ref, "file")},
                     {"side", metrics::to_string(r.person.side)},
                     {"obstacle_side", r.obstacle ? json(metrics::to_string(r.obstacle->side)) : json(nullptr)},
                     {"closest_m", r.person.closest_m},
                     {"drawn", drawn}});
      refs[persona][{scenario, situation_file(ref, "file")}] = std::move(r);
    }
  }
  return refs;
}

claims::Configuration& configuration(claims::Table& t, const std::string& name) {
  for (auto& c : t.configurations) {
    if (c.name == name) return c;
  }
  return t.configurations.emplace_back(claims::Configuration{name, false, {}});
}

claims::Run& run_of(claims::Configuration& c, const std::string& seed) {
  for (auto& r : c.runs) {
    if (r.seed == seed) return r;
  }
  return c.runs.emplace_back(claims::Run{seed, {}});
}

// One row episode against one column's reference: the matrix table's values.
std::map<std::string, double> cell_values(const json& e, const metrics::EpisodeRecord& record,
                                          const metrics::Passing& person, const std::optional<metrics::Passing>& obstacle,
                                          const Reference& ref) {
  const DemonstrationScore score = score_against(robot_curve(e), ref.drawn);
  const bool same_side = person.side == ref.person.side && (!obstacle || obstacle->side == ref.obstacle->side);
  return {{"success", double(record.outcome == metrics::Outcome::success)},
          {"side_agreement", double(same_side)},
          {"clearance_error_m", std::abs(person.closest_m - ref.person.closest_m)},
          {"min_human_distance_m", person.closest_m},
          {"t_star", score.deviation.t_star},
          {"f_t_star_m", score.f_t_star_m},
          {"frechet_m", score.frechet_m}};
}

// The matrix table: every row's scenario episode against every column, and
// each row episode's own passing (for the report's side counts).
claims::Table matrix_table(const StageContext& ctx, const std::map<std::string, std::map<Situation, Reference>>& refs,
                           json& sides) {
  claims::Table table;
  const json& obstacles = ctx.job.params.at("obstacles");
  for (const auto& [name, dir] : ctx.inputs) {
    const json meta = json::parse(read_file(dir / "meta.json"));
    const std::string row = meta.at("params").at("evaluated_as").get<std::string>();
    const std::string seed = std::to_string(job_names::eval_seed_index(name));
    for (const json& e : json::parse(read_file(dir / "episodes.json"))) {
      const std::string scenario = e.at("scenario").get<std::string>();
      const metrics::EpisodeRecord record = summary_record(e);
      const metrics::Passing person = metrics::passing_of_person(record);
      const auto obstacle = obstacle_passing(record, obstacles.value(scenario, json()));
      sides.push_back({{"row", row}, {"seed", seed}, {"scenario", scenario}, {"file", situation_file(e, "demonstration")},
                       {"outcome", e.at("outcome")}, {"side", metrics::to_string(person.side)},
                       {"obstacle_side", obstacle ? json(metrics::to_string(obstacle->side)) : json(nullptr)},
                       {"closest_m", person.closest_m}});
      for (const auto& [column, by_situation] : refs) {
        const Reference& ref = by_situation.at({scenario, situation_file(e, "demonstration")});
        claims::Episode ep;
        ep.stratum = ep.scenario = scenario;
        ep.human_mode = 5;
        ep.values = cell_values(e, record, person, obstacle, ref);
        run_of(configuration(table, row + " vs " + column), seed).episodes.push_back(std::move(ep));
      }
    }
  }
  return table;
}

json interval_json(const claims::Interval& i) {
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  return {{"point", num(i.point)}, {"ci", {num(i.lo), num(i.hi)}}};
}

// The matrix's cells: every (row vs column) x metric, pooled over the
// scenarios (scenario null) and per scenario.
json matrix_cells(const claims::Table& table, const claims::Settings& stats, const std::vector<std::string>& scenarios) {
  json cells = json::array();
  auto add = [&](const claims::Table& t, const json& scenario) {
    for (const claims::AggregateRow& r : claims::aggregate_table(t, stats)) {
      const size_t vs = r.configuration.find(" vs ");
      cells.push_back({{"row", r.configuration.substr(0, vs)},
                       {"column", r.configuration.substr(vs + 4)},
                       {"scenario", scenario},
                       {"metric", r.figure.metric},
                       {"unit", r.unit},
                       {"seeds", r.figure.seeds},
                       {"episodes", r.figure.episodes},
                       {"mean", interval_json(r.figure.mean)}});
    }
  };
  add(table, nullptr);
  for (const std::string& sc : scenarios) {
    claims::Table only = table;
    for (auto& c : only.configurations) {
      for (auto& run : c.runs) std::erase_if(run.episodes, [&](const claims::Episode& e) { return e.scenario != sc; });
    }
    add(only, sc);
  }
  return cells;
}

}  // namespace

void run_personas_stage(StageContext& ctx) {
  const json& p = ctx.job.params;
  json references = json::array(), sides = json::array();
  const auto refs = read_references(ctx, references);
  const claims::Table table = matrix_table(ctx, refs, sides);
  std::optional<claims::ClaimsFile> file;
  if (!p.at("claims").is_null()) {
    file = claims::load_claims(planned_file(p.at("claims"), ctx.manifest_dir).string());
    file->path = p.at("claims").at("file").get<std::string>();
  }
  const claims::Settings stats = file ? file->statistics : claims::Settings{};
  std::vector<std::string> scenarios;
  for (const json& r : references) {
    const std::string sc = r.at("scenario").get<std::string>();
    if (std::find(scenarios.begin(), scenarios.end(), sc) == scenarios.end()) scenarios.push_back(sc);
  }
  json columns = json::array();
  for (const json& c : p.at("columns")) columns.push_back(c.at("persona"));
  const json matrix = {{"rows", p.at("rows")},
                       {"columns", columns},
                       {"scenarios", scenarios},
                       {"obstacles", p.at("obstacles")},
                       {"statistics", {{"resamples", stats.resamples}, {"confidence", stats.confidence}, {"seed", stats.seed}}},
                       {"cells", matrix_cells(table, stats, scenarios)},
                       {"references", references},
                       {"episodes", sides}};
  write_file_atomic(ctx.out_dir / "persona_matrix.json", matrix.dump(1) + "\n");
  if (file) write_file_atomic(ctx.out_dir / "persona_claims.json", claims::results_json(*file, claims::evaluate(*file, table)));
  std::printf("personas: %zu rows x %zu columns, %zu scenario episodes, %zu scenarios\n", p.at("rows").size(),
              columns.size(), sides.size(), scenarios.size());
}

const settings::Fields<PersonasSettings>& personas_fields() {
  using settings::field;
  using P = PersonasSettings;
  static const settings::Fields<P> f = {
      field("dir", &P::dir, "the personas' folder: persona NAME is DIR/NAME/index.toml (persona \"paper\" is demos.index)")
          .path(),
      field("compare", &P::compare,
            "the personas every row controller's scenario episodes are measured against (the matrix's columns; empty: "
            "no cross-evaluation)"),
      field("controllers", &P::controllers, "the controllers compared (the matrix's rows), each with eval.episodes_per_demo"),
      field("claims", &P::claims, "the claims file decided on the matrix (experiments/claims/README.md; empty: none)")
          .path(),
  };
  return f;
}

void personas_keys(Schema& schema) { settings::append_keys(schema, "personas", personas_fields()); }
void read_personas_settings(const Manifest& m, PersonasSettings& s) { settings::read(m, "personas", personas_fields(), s); }

// One job over the rows' scenario evaluations of every seed.
void plan_personas(Planner& p) {
  const PersonasSettings& s = p.s.personas;
  if (s.compare.empty() || p.focus) return;
  const std::string rows_key = settings::key_of("personas", personas_fields(), &PersonasSettings::controllers);
  if (s.controllers.empty()) throw p.error_at(settings::key_of("personas", personas_fields(), &PersonasSettings::compare),
                                              "set personas.controllers, the rows to compare");
  Job job;
  job.stage = "personas";
  job.name = "personas";
  for (const std::string& row : s.controllers) {
    if (!p.s.controllers.count(row)) throw p.error_at(rows_key, "no controller named '" + row + "'");
    for (int i = 0; i < p.s.train.seeds; ++i) {
      const std::string eval = job_names::scenario_eval(row, i);
      if (!p.g.find(eval)) throw p.error_at(rows_key, row + " has no scenario evaluation (eval.episodes_per_demo > 0)");
      job.inputs.push_back(eval);
    }
  }
  json columns = json::array();
  for (const std::string& c : s.compare) columns.push_back({{"persona", c}, {"files", p.persona_files.at(c)}});
  const std::string claims_key = settings::key_of("personas", personas_fields(), &PersonasSettings::claims);
  job.params = {{"columns", columns},
                {"rows", s.controllers},
                {"obstacles", p.scenario_obstacles},
                {"claims", s.claims.empty() ? json(nullptr) : claims_file_ref(p, claims_key)}};
  p.g.add(std::move(job));
}

}  // namespace runner
