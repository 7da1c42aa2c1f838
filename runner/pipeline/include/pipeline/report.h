// The report of a run (runner/README.md, "Stages": the analysis and the report): after every job finished, the
// analysis artifact plus the run's facts (run.json, with this run's wall
// times, which no artifact may hold) are rendered by experiments/report into
// RUN/report/index.html with the tables beside it.
#pragma once

#include <filesystem>
#include <string>

#include "engine/backend.h"
#include "engine/graph.h"
#include "engine/manifest.h"

namespace runner {

// Returns the path of index.html; throws with the renderer's message if it fails.
std::filesystem::path write_report(const Manifest& manifest, const Graph& graph, const ArtifactStore& store,
                                   const RunSummary& summary);

}  // namespace runner
