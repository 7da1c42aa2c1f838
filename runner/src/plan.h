// From a manifest to its job graph: which stage instances exist and what
// each reads. The parameters given to a job are everything that can change its
// result (file contents enter by their hash), and nothing else.
#pragma once

#include "graph.h"
#include "manifest.h"

namespace runner {

Graph plan(const Manifest& manifest);

}  // namespace runner
