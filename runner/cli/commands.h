// Each runner sub-command registers itself from its file in cli/ (run.cpp
// holds run, status, clean, job and keys, which share the manifest options).
// A command that lives in a library of its own (such as the planned
// `runner studio`) declares its register_* function in that library's public
// header and gets one line in main.cpp and one in cli/CMakeLists.txt.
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
