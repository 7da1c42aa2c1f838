// Each runner sub-command registers itself from its file in cli/ (run.cpp
// holds run, status, clean, job and keys, which share the manifest options).
// A command whose work lives in a library of its own (`runner studio`, the
// studio/ module) still gets its file here: the options, then one call.
#pragma once

#include <vector>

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
void register_studio(CLI::App& app);
void register_compare(CLI::App& app);
void register_recover(CLI::App& app);
void register_scenes(CLI::App& app);
void register_personas(CLI::App& app);
// --version and help (version.cpp).
void register_version_and_help(CLI::App& app);
// argv with `help [CMD]` as `[CMD] --help`.
std::vector<char*> help_as_flag(CLI::App& app, int argc, char** argv);

}  // namespace runner
