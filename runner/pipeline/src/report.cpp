#include "pipeline/report.h"

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <stdexcept>

#include "common/hash.h"
#include "job_names.h"
#include "validation.h"
#include "settings.h"
#include "stage_settings.h"

#ifndef PERNAV_SOURCE_DIR
#error "PERNAV_SOURCE_DIR must name the source tree (it holds experiments/report)"
#endif

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The learning curves: every validation.csv of the run's train jobs, one row
// per (configuration, training seed, step, split); empty when none validated.
json learning_curves(const Graph& graph, const ArtifactStore& store) {
  json rows = json::array();
  for (const Job& job : graph.jobs()) {
    const fs::path csv = store.dir(job) / "validation.csv";
    if (job.stage != "train" || !fs::exists(csv)) continue;
    const std::string config = job.params.at("controller").get<std::string>();
    const int seed = job_names::eval_seed_index(job.name);
    for (const logs::episode::ValidationPoint& p : read_validation_csv(csv)) {
      rows.push_back({{"config", config}, {"seed", seed}, {"step", p.step}, {"split", p.split},
                      {"episodes", p.episodes}, {"success", p.success}, {"collision", p.collision},
                      {"timeout", p.timeout}, {"mean_speed_mps", p.mean_speed_mps}, {"mean_return", p.mean_return}});
    }
  }
  return rows;
}

// What the run's manifest changes from the paper's training (the keys whose
// default is the paper's value): the report lists them under the run's facts.
json departures_from_the_paper(const PipelineSettings& s) {
  std::vector<settings::Departure> all = settings::departures("reward", reward_fields(), s.reward);
  for (settings::Departure& d : settings::departures("train", train_fields(), s.train)) all.push_back(std::move(d));
  for (const auto& [name, controller] : s.controllers) {
    for (settings::Departure& d : settings::departures("controllers." + name, controller_fields(), controller))
      all.push_back(std::move(d));
  }
  json rows = json::array();
  for (const settings::Departure& d : all)
    rows.push_back({{"key", d.key}, {"value", d.value.dump()}, {"paper", d.paper.dump()}, {"doc", d.doc}});
  return rows;
}

const settings::Fields<ReportSettings>& report_fields() {
  static const settings::Fields<ReportSettings> f = {
      settings::field("search_page", &ReportSettings::search_page,
                      "a runner tune page (RUN/tune/index.html of a search) that the report links, relative to the "
                      "manifest, e.g. the search whose best point the run evaluates (empty: the run folder's own "
                      "tune/index.html, if a search ran there); a page not there yet is named as missing"),
  };
  return f;
}

// The search page the report links, as {href (from the report folder), exists}; null: none.
json search_page(const Manifest& manifest, const ReportSettings& s, const fs::path& run_dir, const fs::path& out) {
  const fs::path page = s.search_page.empty() ? run_dir / "tune" / "index.html" : manifest.dir() / s.search_page;
  const bool exists = fs::is_regular_file(page);
  if (!exists && s.search_page.empty()) return nullptr;
  return {{"href", fs::relative(fs::absolute(page), fs::absolute(out)).lexically_normal().string()}, {"exists", exists}};
}

}  // namespace

void report_keys(Schema& schema) { settings::append_keys(schema, "report", report_fields()); }
void read_report_settings(const Manifest& m, ReportSettings& s) { settings::read(m, "report", report_fields(), s); }

fs::path write_report(const Manifest& manifest, const Graph& graph, const ArtifactStore& store,
                      const RunSummary& summary) {
  const Job* analysis = graph.find("analysis");
  if (!analysis) throw std::logic_error("write_report: the graph has no analysis job");
  const fs::path input = store.run_dir() / "report-input";
  fs::remove_all(input);
  fs::create_directories(input);
  for (const char* f : {"rates.json", "frechet.json", "social.json", "trajectories.json", "claims.json", "aggregates.json"}) {
    fs::copy_file(store.dir(*analysis) / f, input / f);
  }
  // The persona cross-evaluation, where the manifest has one.
  if (const Job* personas = graph.find("personas")) {
    for (const char* f : {"persona_matrix.json", "persona_claims.json"}) {
      if (fs::exists(store.dir(*personas) / f)) fs::copy_file(store.dir(*personas) / f, input / f);
    }
  }
  // Compute time per stage from the artifacts (reused ones keep the time they took when made).
  std::map<std::string, std::pair<int, double>> stages;
  std::vector<std::string> order;
  for (const Job& job : graph.jobs()) {
    if (!stages.count(job.stage)) order.push_back(job.stage);
    const json meta = json::parse(read_file(store.dir(job) / "meta.json"));
    stages[job.stage].first += 1;
    stages[job.stage].second += meta.value("wall_s", 0.0);
  }
  json stage_rows = json::array();
  for (const std::string& s : order) stage_rows.push_back({{"stage", s}, {"jobs", stages[s].first}, {"wall_s", stages[s].second}});
  const PipelineSettings pipeline = PipelineSettings::read(manifest);
  json run = {{"manifest", manifest.file().filename().string()},
              {"manifest_hash", common::sha256_hex(manifest.canonical())},
              {"seed", pipeline.run.seed},
              {"code_version", "pernav " PERNAV_VERSION},
              {"frechet", "continuous"},
              {"wall_time_s", summary.wall_s},
              {"jobs_ran", summary.count(JobOutcome::Status::kRan)},
              {"jobs_reused", summary.count(JobOutcome::Status::kReused)},
              {"stages", stage_rows},
              {"departures", departures_from_the_paper(pipeline)}};
  const fs::path out = store.run_dir() / "report";
  if (json page = search_page(manifest, pipeline.report, store.run_dir(), out); !page.is_null()) run["search_page"] = page;
  write_file_atomic(input / "run.json", run.dump(2) + "\n");
  write_file_atomic(input / "learning_curves.json", learning_curves(graph, store).dump(1) + "\n");

  const fs::path renderer = fs::path(PERNAV_SOURCE_DIR) / "experiments" / "report" / "render.mjs";
  const fs::path log = store.run_dir() / "logs" / "report.log";
  fs::create_directories(log.parent_path());
  const std::string cmd = "node '" + renderer.string() + "' '" + input.string() + "' '" + out.string() + "' > '" +
                          log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  if (status != 0) {
    std::string why;
    try {
      why = read_file(log);
    } catch (const std::exception&) {
    }
    throw std::runtime_error("the report renderer failed (exit " +
                             std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + "): " + why +
                             " (log: " + log.string() + ")");
  }
  return out / "index.html";
}

}  // namespace runner
