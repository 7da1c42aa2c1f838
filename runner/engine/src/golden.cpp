// Golden files (golden.h): job name -> artifact content hash.
#include "engine/golden.h"

#include <cstdio>

#include <nlohmann/json.hpp>

namespace runner {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The files an artifact holds that its meta.json does not list.
std::string unlisted(const ArtifactFiles& files, const fs::path& dir) {
  const json listed = json::parse(read_file(dir / "meta.json")).value("outputs", json::object());
  std::string out;
  for (const auto& [file, hash] : files.outputs.items()) {
    if (!listed.contains(file)) out += (out.empty() ? "not listed: " : ", ") + file;
    else if (listed.at(file) != hash) out += (out.empty() ? "changed: " : ", ") + file;
  }
  return out.empty() ? "its content_hash was edited" : out;
}

// The content hash of every job's artifact, recomputed from its files; null
// when some are not complete.
json content_hashes(const Graph& g, const ArtifactStore& store) {
  json actual = json::object();
  int incomplete = 0, inconsistent = 0;
  for (const Job& job : g.jobs()) {
    std::string problem;
    if (store.check(job, &problem) != ArtifactStore::State::kComplete) {
      std::fprintf(stderr, "%s: not complete in %s%s%s\n", job.name.c_str(), store.run_dir().c_str(),
                   problem.empty() ? "" : ": ", problem.c_str());
      ++incomplete;
      continue;
    }
    // Recomputed from the files: a file meta.json does not list, or a
    // content hash edited in meta.json, must not pass for the golden result.
    const ArtifactFiles files = hash_artifact_files(store.dir(job));
    if (files.content_hash != store.content_hash(job)) {
      std::fprintf(stderr, "%s: the files of %s do not give meta.json's content hash (%s)\n", job.name.c_str(),
                   store.dir(job).c_str(), unlisted(files, store.dir(job)).c_str());
      ++inconsistent;
    }
    actual[job.name] = files.content_hash;
  }
  if (incomplete) std::fprintf(stderr, "%d jobs not complete: run the manifest first\n", incomplete);
  if (inconsistent) std::fprintf(stderr, "%d artifacts changed after their job wrote them\n", inconsistent);
  if (incomplete || inconsistent) return nullptr;
  return actual;
}

// Prints every difference between the two; returns how many.
int count_differences(const json& actual, const json& expected, const fs::path& golden) {
  int differ = 0;
  for (const auto& [name, hash] : actual.items()) {
    if (!expected.contains(name)) {
      std::printf("%s: not in %s\n", name.c_str(), golden.c_str());
      ++differ;
    } else if (expected.at(name) != hash) {
      std::printf("%s: content %s, golden %s\n", name.c_str(), hash.get<std::string>().c_str(),
                  expected.at(name).get<std::string>().c_str());
      ++differ;
    }
  }
  for (const auto& [name, hash] : expected.items()) {
    if (!actual.contains(name)) {
      std::printf("%s: in %s but not planned by the manifest\n", name.c_str(), golden.c_str());
      ++differ;
    }
  }
  return differ;
}

}  // namespace

fs::path golden_path(const fs::path& manifest) {
  return manifest.parent_path() / (manifest.stem().string() + ".golden.json");
}

bool check_golden(const Graph& g, const ArtifactStore& store, const fs::path& golden, const std::string& manifest_arg,
                  bool write) {
  const json actual = content_hashes(g, store);
  if (actual.is_null()) return false;
  if (write) {
    write_file_atomic(golden, json{{"manifest", fs::path(manifest_arg).filename().string()}, {"artifacts", actual}}
                                      .dump(1) + "\n");
    std::printf("wrote %zu artifact hashes to %s\n", actual.size(), golden.c_str());
    return true;
  }
  if (!fs::exists(golden)) {
    std::fprintf(stderr, "%s: no golden file (write one with --write)\n", golden.c_str());
    return false;
  }
  json expected;
  try {
    expected = json::parse(read_file(golden)).at("artifacts");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: not a golden file: %s\n", golden.c_str(), e.what());
    return false;
  }
  if (const int differ = count_differences(actual, expected, golden)) {
    std::printf("%d of %zu artifacts differ from %s; if the change is deliberate: runner golden %s --out %s --write\n",
                differ, actual.size(), golden.c_str(), manifest_arg.c_str(), store.run_dir().c_str());
    return false;
  }
  std::printf("all %zu artifacts match %s\n", actual.size(), golden.c_str());
  return true;
}

}  // namespace runner
