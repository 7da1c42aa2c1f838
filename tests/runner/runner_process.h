// What the runner tests that drive the real `runner` binary share: running
// it, and the content hashes of a run folder's artifacts.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/graph.h"

namespace runner_test {

struct Result {
  int exit_code;
  std::string output;
};

// Runs `runner ARGS` (stderr into the output).
inline Result run(const std::string& args) {
  const std::string cmd = std::string(PERNAV_RUNNER_EXE) + " " + args + " 2>&1";
  std::FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

// Job name -> content hash of every complete artifact of a run folder.
inline std::map<std::string, std::string> content_hashes(const std::filesystem::path& run_dir) {
  std::map<std::string, std::string> out;
  if (!std::filesystem::exists(run_dir / "artifacts")) return out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(run_dir / "artifacts")) {
    if (e.path().filename() != "meta.json" || e.path().string().find("/.tmp-") != std::string::npos) continue;
    const nlohmann::json meta = nlohmann::json::parse(runner::read_file(e.path()));
    out[meta.at("name").get<std::string>()] = meta.at("content_hash").get<std::string>();
  }
  return out;
}

// An empty folder under /tmp, unique to this test process.
inline std::filesystem::path fresh_dir(const std::string& prefix, const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / (prefix + "_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(d);
  return d;
}

// `file` in the first complete artifact of a stage that holds it (empty if none).
inline std::filesystem::path artifact_of(const std::filesystem::path& run_dir, const std::string& stage,
                                         const std::string& file) {
  for (const auto& e : std::filesystem::directory_iterator(run_dir / "artifacts" / stage)) {
    if (e.path().filename().string().rfind(".tmp-", 0) == 0) continue;
    if (std::filesystem::exists(e.path() / file)) return e.path() / file;
  }
  return {};
}

}  // namespace runner_test
