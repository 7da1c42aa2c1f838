// runner compare RUN_A RUN_B: which artifacts differ by content hash (by job
// name), and the headline figures of the two analyses side by side. Exit
// codes as diff's: 0 the same, 1 something differs, 2 trouble.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "engine/graph.h"
#include "engine/run_folder.h"

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Artifact {
  fs::path dir;
  std::string content_hash;  // empty: damaged
  std::string problem;
};

// The content hash of an artifact folder once every output matches the hash
// meta.json records (a damaged artifact is not compared).
Artifact read_artifact(const fs::path& dir) {
  Artifact a{dir, "", ""};
  try {
    const json meta = json::parse(read_file(dir / "meta.json"));
    for (const auto& [file, hash] : meta.at("outputs").items()) {
      if (!fs::is_regular_file(dir / file)) throw std::runtime_error(file + " is missing");
      if (sha256_file(dir / file) != hash.get<std::string>()) throw std::runtime_error(file + " does not match its hash");
    }
    a.content_hash = meta.at("content_hash").get<std::string>();
  } catch (const std::exception& e) {
    a.problem = e.what();
  }
  return a;
}

// Job name -> artifact: the index's artifacts when the folder has one (a
// folder may also hold artifacts an older manifest left), else every
// artifact's meta.json.
std::map<std::string, Artifact> run_artifacts(const fs::path& run_dir) {
  if (!fs::is_directory(run_dir / "artifacts")) throw std::runtime_error(run_dir.string() + ": not a run folder (no artifacts/)");
  std::map<std::string, Artifact> out;
  const fs::path index = RunIndex::path(run_dir);
  if (fs::exists(index)) {
    const json jobs = json::parse(read_file(index)).at("jobs");  // kept: items() refers into it
    for (const auto& [name, j] : jobs.items()) {
      const fs::path dir = run_dir / j.at("artifact").get<std::string>();
      if (fs::exists(dir / "meta.json")) out[name] = read_artifact(dir);
    }
    return out;
  }
  for (const auto& stage : fs::directory_iterator(run_dir / "artifacts")) {
    if (!stage.is_directory()) continue;
    for (const auto& e : fs::directory_iterator(stage)) {
      if (e.path().filename().string().rfind(".tmp-", 0) == 0 || !fs::exists(e.path() / "meta.json")) continue;
      out[json::parse(read_file(e.path() / "meta.json")).at("name").get<std::string>()] = read_artifact(e.path());
    }
  }
  return out;
}

// Prints the artifacts that differ, are damaged or are in one run only; returns how many.
int compare_artifacts(const std::map<std::string, Artifact>& a, const std::map<std::string, Artifact>& b) {
  std::set<std::string> names;
  for (const auto& [n, x] : a) names.insert(n);
  for (const auto& [n, x] : b) names.insert(n);
  int same = 0, differ = 0, only = 0, damaged = 0;
  for (const std::string& n : names) {
    const auto ia = a.find(n), ib = b.find(n);
    if (ia == a.end() || ib == b.end()) {
      std::printf("only in %s  %s\n", ia == a.end() ? "B" : "A", n.c_str());
      ++only;
    } else if (!ia->second.problem.empty() || !ib->second.problem.empty()) {
      const Artifact& bad = ia->second.problem.empty() ? ib->second : ia->second;
      std::printf("damaged    %s: %s: %s\n", n.c_str(), bad.dir.c_str(), bad.problem.c_str());
      ++damaged;
    } else if (ia->second.content_hash != ib->second.content_hash) {
      std::printf("differs    %-48s A %.16s  B %.16s\n", n.c_str(), ia->second.content_hash.c_str(),
                  ib->second.content_hash.c_str());
      ++differ;
    } else {
      ++same;
    }
  }
  std::printf("artifacts: %d the same, %d differ, %d damaged, %d in one run only\n", same, differ, damaged, only);
  return differ + damaged + only;
}

struct Rates {
  double episodes = 0, success = 0, collision = 0, timeout = 0;  // sums of rate x episodes
};

// Per configuration, the rates over all its episodes (rates.json rows weighted by their episodes).
std::map<std::string, Rates> config_rates(const fs::path& analysis) {
  std::map<std::string, Rates> out;
  const json rows = json::parse(read_file(analysis / "rates.json"));
  for (const json& row : rows) {
    Rates& r = out[row.at("config").get<std::string>()];
    const double n = row.at("episodes").get<double>();
    r.episodes += n;
    r.success += n * row.at("success").get<double>();
    r.collision += n * row.at("collision").get<double>();
    r.timeout += n * row.at("timeout").get<double>();
  }
  return out;
}

void print_rates(const fs::path& a, const fs::path& b) {
  const auto ra = config_rates(a), rb = config_rates(b);
  std::set<std::string> configs;
  for (const auto& [c, r] : ra) configs.insert(c);
  for (const auto& [c, r] : rb) configs.insert(c);
  std::printf("\nrates per configuration (all its episodes; A | B):\n");
  std::printf("%-34s %11s %15s %15s %15s\n", "configuration", "episodes", "success", "collision", "timeout");
  auto cell = [](const std::map<std::string, Rates>& m, const std::string& c, double Rates::*f) {
    char buf[16];
    const auto it = m.find(c);
    if (it == m.end() || it->second.episodes == 0) return std::string("  -  ");
    std::snprintf(buf, sizeof buf, "%5.3f", it->second.*f / it->second.episodes);
    return std::string(buf);
  };
  for (const std::string& c : configs) {
    const double na = ra.count(c) ? ra.at(c).episodes : 0, nb = rb.count(c) ? rb.at(c).episodes : 0;
    std::printf("%-34s %5.0f|%-5.0f %s | %s   %s | %s   %s | %s\n", c.c_str(), na, nb,
                cell(ra, c, &Rates::success).c_str(), cell(rb, c, &Rates::success).c_str(),
                cell(ra, c, &Rates::collision).c_str(), cell(rb, c, &Rates::collision).c_str(),
                cell(ra, c, &Rates::timeout).c_str(), cell(rb, c, &Rates::timeout).c_str());
  }
}

void print_claims(const fs::path& a, const fs::path& b) {
  auto verdicts = [](const fs::path& dir) {
    std::map<std::string, std::string> v;
    const json claims = json::parse(read_file(dir / "claims.json"));
    for (const json& c : claims.at("claims")) {
      v[c.at("id").get<std::string>()] = c.value("verdict", std::string("?"));
    }
    return v;
  };
  const auto va = verdicts(a), vb = verdicts(b);
  std::set<std::string> ids;
  for (const auto& [id, v] : va) ids.insert(id);
  for (const auto& [id, v] : vb) ids.insert(id);
  std::printf("\nclaims (A | B; * where they differ):\n");
  for (const std::string& id : ids) {
    const std::string x = va.count(id) ? va.at(id) : "-", y = vb.count(id) ? vb.at(id) : "-";
    std::printf("%s %-26s %-14s | %s\n", x == y ? " " : "*", id.c_str(), x.c_str(), y.c_str());
  }
}

void compare_runs(const fs::path& run_a, const fs::path& run_b) {
  const auto a = run_artifacts(run_a), b = run_artifacts(run_b);
  std::printf("A: %s (%zu artifacts)\nB: %s (%zu artifacts)\n", run_a.c_str(), a.size(), run_b.c_str(), b.size());
  const int differences = compare_artifacts(a, b);
  const auto ia = a.find("analysis"), ib = b.find("analysis");
  if (ia == a.end() || ib == b.end() || !ia->second.problem.empty() || !ib->second.problem.empty()) {
    std::printf("\nno headline figures: the analysis artifact is missing or damaged in %s\n",
                ia == a.end() || !ia->second.problem.empty() ? "A" : "B");
  } else {
    print_rates(ia->second.dir, ib->second.dir);
    print_claims(ia->second.dir, ib->second.dir);
  }
  if (differences) std::exit(1);
}

}  // namespace

void register_compare(CLI::App& app) {
  static std::string run_a, run_b;
  CLI::App* cmd = app.add_subcommand(
      "compare", "which artifacts of two run folders differ by content hash, and their headline figures side by side; "
                 "exit 1 if any differ");
  cmd->add_option("run_a", run_a, "a run folder")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("run_b", run_b, "another run folder")->required()->check(CLI::ExistingDirectory);
  cmd->callback([] {
    try {
      compare_runs(run_a, run_b);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      std::exit(2);
    }
  });
}

}  // namespace runner
