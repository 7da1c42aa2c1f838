// The run folder's side of runner run, status and clean (status.cpp).
#pragma once

#include <filesystem>
#include <string>

#include "engine/graph.h"

namespace runner {

// Prints runner status's report; returns its exit code (1: something failed,
// is damaged or was interrupted).
int print_status(const Graph& graph, const ArtifactStore& store, bool jobs);

// Takes the run folder's lock for `command` until the process ends, also by
// std::exit (throws RunFolderBusy naming the holder); says so when it takes
// over the lock of a runner that died holding it.
void lock_run_folder(const std::filesystem::path& run_dir, const std::string& command);

}  // namespace runner
