// Each runner sub-command lives in its own cmd_*.cpp and registers itself here.
#pragma once

#include <CLI/CLI.hpp>

namespace runner {

void register_run(CLI::App& app);
void register_status(CLI::App& app);
void register_clean(CLI::App& app);
void register_job(CLI::App& app);
void register_keys(CLI::App& app);
void register_sim(CLI::App& app);
void register_replay(CLI::App& app);
void register_frechet(CLI::App& app);
void register_golden(CLI::App& app);
void register_tune(CLI::App& app);

}  // namespace runner
