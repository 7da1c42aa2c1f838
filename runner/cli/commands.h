// Each runner sub-command registers itself from its file in cli/ (run.cpp
// holds run, status, clean, job and keys, which share the manifest options).
// A command whose work lives in a library of its own (`runner studio`, the
// studio/ module) still gets its file here: the options, then one call.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "engine/graph.h"
#include "engine/run_folder.h"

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
// --version and help (version.cpp).
void register_version_and_help(CLI::App& app);
// argv with `help [CMD]` as `[CMD] --help`.
std::vector<char*> help_as_flag(CLI::App& app, int argc, char** argv);

// The run folder's side of run, status and clean (status.cpp).
// Prints runner status's report; returns its exit code (1: something failed,
// is damaged or was interrupted).
int print_status(const Graph& graph, const ArtifactStore& store, bool jobs);
// Takes the run folder's lock for `command` until the process ends, also by
// std::exit (throws RunFolderBusy naming the holder); says so when it takes
// over the lock of a runner that died holding it.
void lock_run_folder(const std::filesystem::path& run_dir, const std::string& command);

}  // namespace runner
