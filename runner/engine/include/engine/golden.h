// Golden files: the content hash of every artifact of a run by job name,
// the proof that a manifest's results are the same on every machine and
// backend. `runner golden` (cli/golden.cpp) is the command over these.
#pragma once

#include <filesystem>
#include <string>

#include "engine/graph.h"

namespace runner {

// MANIFEST without .toml + ".golden.json", beside the manifest.
std::filesystem::path golden_path(const std::filesystem::path& manifest);

// Compares every job's artifact with the golden file, printing each that
// differs, is missing or is not planned; with `write`, rewrites the file
// instead. `manifest_arg` is how the user named the manifest (for the hint
// printed on a mismatch). Returns false on any difference or incomplete job.
bool check_golden(const Graph& graph, const ArtifactStore& store, const std::filesystem::path& golden,
                  const std::string& manifest_arg, bool write);

}  // namespace runner
