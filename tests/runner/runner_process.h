// What the runner tests that drive the real `runner` binary share: running
// it, and the content hashes of a run folder's artifacts.
#pragma once

#include <signal.h>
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

// Waits until process `pid` (not a child of this one) is dead: gone, or a
// zombie its new parent has not reaped yet. False if it still lives after a
// minute, which only a process that ignores its death signal does.
inline bool wait_until_gone(pid_t pid) {
  for (int i = 0; i < 12000; ++i) {
    if (::kill(pid, 0) != 0) return true;
    std::FILE* f = std::fopen(("/proc/" + std::to_string(pid) + "/stat").c_str(), "r");
    if (!f) return true;
    std::array<char, 512> buf{};
    const size_t n = std::fread(buf.data(), 1, buf.size() - 1, f);
    std::fclose(f);
    const std::string stat(buf.data(), n);
    const size_t paren = stat.rfind(')');
    if (paren != std::string::npos && paren + 2 < stat.size() && (stat[paren + 2] == 'Z' || stat[paren + 2] == 'X')) {
      return true;
    }
    ::usleep(5000);
  }
  return false;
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
