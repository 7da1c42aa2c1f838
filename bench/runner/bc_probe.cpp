// Issue 14's BC probe: does a trained actor do what the demonstrations do on
// the demonstrations' own states? Reads a demos artifact's demonstration
// buffer (the states the train job's BC term saw, row by row, demonstration
// after demonstration in demos.csv's order) and drives the train job's final
// actor on them, without noise. Per scenario it prints the mean squared
// action difference per row (the BC term's, summed over the two action
// dimensions), and the mean normalized linear command of the demonstrations
// and of the actor over each demonstration's first K rows: flat_hall_crossing's
// demonstrations stand still for their first 1.5 s, so an actor that has
// learned to wait there commands as little as they do.
//   bc_probe MANIFEST_DIR TRAIN_ARTIFACT_DIR DEMOS_ARTIFACT_DIR [--opening-steps K]
// K defaults to 15 (1.5 s). MANIFEST_DIR: the folder the run's manifest is in.
#include <cstdio>
#include <cstring>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "nav.h"

namespace {

struct DemoRows {
  std::string scenario;
  size_t rows = 0;
};

// demos.csv: demonstration,scenario,scene,steps,outcome,return; one buffer row per step.
std::vector<DemoRows> read_demo_rows(const std::filesystem::path& csv_file) {
  std::istringstream in(runner::read_file(csv_file));
  std::string line;
  std::getline(in, line);  // header
  std::vector<DemoRows> demos;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
    if (cells.size() != 6) throw std::runtime_error(csv_file.string() + ": a row without 6 cells: " + line);
    demos.push_back({cells[1], size_t(std::stoul(cells[3]))});
  }
  return demos;
}

struct ScenarioFit {
  size_t rows = 0, opening_rows = 0;
  double squared_error = 0;
  double demo_linear = 0, actor_linear = 0;  // summed over the opening rows
};

// The actor's actions against the demonstrations', scenario by scenario.
std::map<std::string, ScenarioFit> fit_by_scenario(const runner::DemoBuffer& buffer, const std::vector<DemoRows>& demos,
                                                   const learn::MatF& actions, size_t opening_steps) {
  std::map<std::string, ScenarioFit> fits;
  size_t row = 0;
  for (const DemoRows& d : demos) {
    ScenarioFit& f = fits[d.scenario];
    for (size_t k = 0; k < d.rows; ++k, ++row) {
      const double dv = actions(0, Eigen::Index(row)) - buffer.actions[2 * row];
      const double dw = actions(1, Eigen::Index(row)) - buffer.actions[2 * row + 1];
      f.squared_error += dv * dv + dw * dw;
      if (k < opening_steps) {
        f.demo_linear += buffer.actions[2 * row];
        f.actor_linear += actions(0, Eigen::Index(row));
        ++f.opening_rows;
      }
    }
    f.rows += d.rows;
  }
  return fits;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args;
  int opening_steps = 15;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--opening-steps") == 0 && i + 1 < argc) opening_steps = std::atoi(argv[++i]);
    else args.emplace_back(argv[i]);
  }
  if (args.size() != 3 || opening_steps < 1) {
    std::fprintf(stderr, "usage: bc_probe MANIFEST_DIR TRAIN_ARTIFACT_DIR DEMOS_ARTIFACT_DIR [--opening-steps K]\n");
    return 2;
  }
  const std::filesystem::path train_dir = args[1], demos_dir = args[2];
  const nlohmann::json params = nlohmann::json::parse(runner::read_file(train_dir / "meta.json")).at("params");
  const runner::TrainSpec spec = runner::train_spec_from_params(params, args[0]);
  learn::Td3Agent agent(spec.td3);
  agent.load(train_dir / "agent.ckpt");
  const runner::DemoBuffer buffer = runner::read_demo_buffer(demos_dir / "demos.bin");
  const std::vector<DemoRows> demos = read_demo_rows(demos_dir / "demos.csv");
  const size_t dim = size_t(buffer.state_dim), rows = buffer.rewards.size();
  size_t listed = 0;
  for (const DemoRows& d : demos) listed += d.rows;
  if (buffer.state_dim != spec.td3.state_dim || listed != rows) {
    std::fprintf(stderr, "bc_probe: %s (state %zu, %zu rows; demos.csv lists %zu) does not fit %s (state %d)\n",
                 demos_dir.c_str(), dim, rows, listed, train_dir.c_str(), spec.td3.state_dim);
    return 2;
  }
  const learn::MatF states = Eigen::Map<const learn::MatF>(buffer.states.data(), Eigen::Index(dim), Eigen::Index(rows));
  const learn::MatF actions = agent.act_batch(states);

  const std::map<std::string, ScenarioFit> fits = fit_by_scenario(buffer, demos, actions, size_t(opening_steps));
  std::printf("bc_probe %s (%s) on %s: %zu rows of %zu demonstrations\n", train_dir.c_str(),
              spec.nav.controller.c_str(), demos_dir.c_str(), rows, demos.size());
  std::printf("  %-24s %6s %14s %28s\n", "scenario", "rows", "squared error", "first K rows: linear demo/actor");
  for (const auto& [scenario, f] : fits) {
    std::printf("  %-24s %6zu %14.4f %13.2f / %.2f\n", scenario.c_str(), f.rows, f.squared_error / double(f.rows),
                f.demo_linear / double(f.opening_rows), f.actor_linear / double(f.opening_rows));
  }
  return 0;
}
