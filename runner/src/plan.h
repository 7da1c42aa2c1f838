// From a manifest to its job graph: which stage instances exist and what
// each reads. The parameters given to a job are everything that can change its
// result (file contents enter by their hash), and nothing else.
#pragma once

#include "graph.h"
#include "manifest.h"
#include "world2d/world2d.h"

namespace runner {

Graph plan(const Manifest& manifest);

// The demonstration files of the named scenarios of demos.index (none named:
// every scenario), each as {file, sha256, scenario, scene}, what demos and
// eval jobs take; `key` is the manifest key that named them, for errors.
// Empty when demos.index is.
nlohmann::json demonstration_refs(const Manifest& manifest, const std::vector<std::string>& scenarios,
                                  const std::string& key);

// The file a job parameter names as {file, sha256} (relative to
// manifest_dir), after checking that it did not change since planning.
std::filesystem::path planned_file(const nlohmann::json& ref, const std::filesystem::path& manifest_dir);

// Loads a scene named in job parameters as {name, file, sha256}, the file
// relative to manifest_dir; throws if the file changed since planning.
world2d::Scene load_scene_ref(const nlohmann::json& ref, const std::filesystem::path& manifest_dir);

}  // namespace runner
