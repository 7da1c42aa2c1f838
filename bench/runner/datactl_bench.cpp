// The TD3 data controller's cost and quality at a manifest's budget: trains
// the manifest's datactl job once (wall time per 1000 steps), then drives a
// fixed evaluation (its own seed; every scene and human mode of the job) with
// the trained policy, the untrained network and the scripted controller.
//   datactl_bench [MANIFEST] [--episodes N] [--set KEY=VALUE]...
//   (default experiments/datactl_quick.toml, 10 episodes per scene and mode)
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>
#include <unistd.h>

#include "datactl.h"
#include "engine/manifest.h"
#include "pipeline/pipeline.h"
#include "plan.h"

namespace fs = std::filesystem;

namespace {

constexpr uint64_t kEvaluationSeed = 424242;  // no training episode's stream

void print(const char* who, const runner::DatactlRates& r) {
  std::printf("%-22s %4d episodes  success %5.1f %%  collision %5.1f %%\n", who, r.episodes,
              100.0 * r.success / r.episodes, 100.0 * r.collision / r.episodes);
}

}  // namespace

int main(int argc, char** argv) {
  fs::path manifest_file = fs::path(PERNAV_SOURCE_DIR) / "experiments/datactl_quick.toml";
  int episodes = 10;
  std::vector<std::string> overrides = {"sim.controller=\"td3\""};
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--episodes") && i + 1 < argc) episodes = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--set") && i + 1 < argc) overrides.push_back(argv[++i]);
    else manifest_file = argv[i];
  }
  const runner::Manifest m = runner::load_manifest(manifest_file, overrides);
  const runner::Graph g = runner::plan(m);
  const runner::Job& job = g.at("datactl");
  const fs::path out = fs::temp_directory_path() / ("pernav_datactl_bench_" + std::to_string(::getpid()));
  fs::create_directories(out);
  runner::Progress progress;
  runner::StageContext ctx{job, out, m.dir(), {}, progress};

  const auto t0 = std::chrono::steady_clock::now();
  runner::run_datactl_stage(ctx);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  runner::TrainedDatactl trained{runner::datactl_spec_from_params(job.params, m.dir()), nullptr};
  trained.agent = std::make_unique<learn::Td3Agent>(trained.spec.train.td3);
  trained.agent->load(out / "agent.ckpt");
  const int steps = trained.spec.train.steps;
  std::printf("datactl_bench: %s, %d steps (%d warm-up), hidden", manifest_file.filename().c_str(), steps,
              trained.spec.train.warmup_steps);
  for (int h : trained.spec.train.td3.hidden) std::printf(" %d", h);
  std::printf(", %d bins\n", trained.spec.state.bins);
  std::printf("training: %.1f s, %.2f s per 1000 steps (episodes, depth frames, one TD3 update a step)\n", wall_s,
              1000.0 * wall_s / steps);

  learn::Td3Agent untrained(trained.spec.train.td3);
  auto evaluate = [&](const runner::Controller& c) {
    return runner::evaluate_datactl(trained.spec, kEvaluationSeed, episodes, c);
  };
  print("trained TD3 policy", evaluate(runner::datactl_controller(*trained.agent, trained.spec)));
  print("untrained network", evaluate(runner::datactl_controller(untrained, trained.spec)));
  print("scripted (A*, pursuit)", evaluate({}));
  fs::remove_all(out);
  return 0;
}
