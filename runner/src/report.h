// The report of a run (DESIGN.md section 9): after every job finished, the
// analysis artifact plus the run's facts (run.json, with this run's wall
// times, which no artifact may hold) are rendered by experiments/report into
// RUN/report/index.html with the tables beside it.
#pragma once

#include <filesystem>
#include <string>

#include "backend.h"
#include "graph.h"
#include "manifest.h"

namespace runner {

// Returns the path of index.html; throws with the renderer's message if it fails.
std::filesystem::path write_report(const Manifest& manifest, const Graph& graph, const ArtifactStore& store,
                                   const RunSummary& summary);

}  // namespace runner
