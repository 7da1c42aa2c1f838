// What the Slurm tests share: running the runner and the shell, the artifact
// files of a run folder by hash, the arrays a run folder submitted and what
// of them Slurm still holds. Each test binary defines PERNAV_RUNNER_EXE and
// PERNAV_WORK_DIR.
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/hash.h"
#include "engine/graph.h"
#include "engine/manifest.h"
#include "pipeline/pipeline.h"
#include "plan.h"

extern char** environ;

namespace slurm_test {

namespace fs = std::filesystem;
using nlohmann::json;

const fs::path kRunner = PERNAV_RUNNER_EXE;

struct Result {
  int exit_code;
  std::string output;
};

inline Result shell(const std::string& cmd) {
  std::FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  const int status = ::pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

inline Result run(const std::string& args) { return shell(kRunner.string() + " " + args); }

inline fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::path(PERNAV_WORK_DIR) / (std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  return d;
}

// "job name:file" -> SHA-256 of every file of every complete artifact;
// meta.json without its wall time, the one field that differs between runs.
// The run's artifacts as its index lists them: a folder reused across builds
// (a test's local reference) also holds artifacts of older keys.
inline std::map<std::string, std::string> artifact_files(const fs::path& run_dir) {
  std::map<std::string, std::string> out;
  const json index = json::parse(runner::read_file(run_dir / "index.json"));
  for (const auto& [name, job] : index.at("jobs").items()) {
    const fs::path artifact = run_dir / job.at("artifact").get<std::string>();
    json meta = json::parse(runner::read_file(artifact / "meta.json"));
    meta.erase("wall_s");
    out[name + ":meta.json"] = common::Sha256().update(meta.dump()).hex_digest();
    for (const auto& f : fs::recursive_directory_iterator(artifact)) {
      const std::string rel = fs::relative(f.path(), artifact).string();
      if (f.is_regular_file() && rel != "meta.json") out[name + ":" + rel] = runner::sha256_file(f.path());
    }
  }
  return out;
}

inline std::set<std::string> job_names(const fs::path& manifest, const std::vector<std::string>& overrides = {}) {
  const runner::Graph graph = runner::plan(runner::load_manifest(manifest, overrides));
  std::set<std::string> names;
  for (const runner::Job& job : graph.jobs()) names.insert(job.name);
  return names;
}

// The arrays the run folder submitted: the first word of each line of
// slurm/arrays.txt (the second names the array's list file).
inline std::vector<std::string> arrays_of(const fs::path& run_dir) {
  std::vector<std::string> ids;
  std::istringstream lines(fs::exists(run_dir / "slurm/arrays.txt") ? runner::read_file(run_dir / "slurm/arrays.txt") : "");
  for (std::string line; std::getline(lines, line);) {
    std::istringstream words(line);
    if (std::string id; words >> id) ids.push_back(id);
  }
  return ids;
}

// Tasks of these arrays that Slurm still holds.
inline int queued_tasks(const std::vector<std::string>& arrays) {
  const Result r = shell("squeue -h --me -r -o %F");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::istringstream lines(r.output);
  int n = 0;
  for (std::string id; lines >> id;) n += std::count(arrays.begin(), arrays.end(), id) > 0;
  return n;
}

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The runner in the background, its output in a file.
inline pid_t start_runner(const std::vector<std::string>& args, const fs::path& output) {
  std::vector<std::string> argv = {kRunner.string()};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (auto& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, output.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  EXPECT_EQ(posix_spawn(&pid, cargv[0], &actions, nullptr, cargv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

// Waits until a task of the run folder's arrays runs; false after 120 s.
inline bool wait_until_running(const fs::path& run_dir) {
  const auto t0 = std::chrono::steady_clock::now();
  while (seconds_since(t0) < 120) {
    const std::vector<std::string> arrays = arrays_of(run_dir);
    if (!arrays.empty()) {
      const Result r = shell("squeue -h --me -r -t RUNNING -o %F");
      for (const std::string& id : arrays) {
        if (r.output.find(id + "\n") != std::string::npos) return true;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  return false;
}

}  // namespace slurm_test
