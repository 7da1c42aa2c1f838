// The studio tests drive the real `runner studio`: a copy of the
// experiments folder's scenes and demonstrations, the server on a free port,
// and a fingerprint of every file and folder to prove that a refused request
// wrote nothing.
#pragma once

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

extern char** environ;

namespace studio_test {

namespace fs = std::filesystem;

inline std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A fresh experiments folder holding copies of scenes/ and demonstrations/,
// inside a folder of its own (root_of): a path that escaped the experiments
// folder ("../../evil") would land there, where a test can see it.
inline fs::path copy_experiments(const std::string& name) {
  const fs::path root = fs::temp_directory_path() / ("pernav_studio_" + std::to_string(::getpid()) + "_" + name);
  const fs::path dir = root / "experiments";
  fs::remove_all(root);
  fs::create_directories(dir);
  const fs::path src = fs::path(PERNAV_SOURCE_DIR) / "experiments";
  fs::copy(src / "scenes", dir / "scenes", fs::copy_options::recursive);
  fs::copy(src / "demonstrations", dir / "demonstrations", fs::copy_options::recursive);
  return dir;
}
inline fs::path root_of(const fs::path& experiments) { return experiments.parent_path(); }

// Relative path -> content of every file under `dir`; folders (even empty
// ones) as "NAME/" -> "(folder)", symbolic links as their target.
using Snapshot = std::map<std::string, std::string>;
inline Snapshot snapshot(const fs::path& dir) {
  Snapshot out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string rel = fs::relative(e.path(), dir).string();
    if (e.is_symlink()) {
      out[rel] = "(link to " + fs::read_symlink(e.path()).string() + ")";
    } else if (e.is_directory()) {
      out[rel + "/"] = "(folder)";
    } else if (e.is_regular_file()) {
      out[rel] = read_file(e.path());
    } else {
      out[rel] = "(special file)";
    }
  }
  return out;
}

// What differs between two snapshots, one path a line; empty when equal.
inline std::string changes(const Snapshot& before, const Snapshot& after) {
  std::string out;
  for (const auto& [p, content] : after) {
    auto it = before.find(p);
    if (it == before.end()) out += "  added " + p + "\n";
    else if (it->second != content) out += "  changed " + p + "\n";
  }
  for (const auto& [p, content] : before) {
    if (after.find(p) == after.end()) out += "  removed " + p + "\n";
  }
  return out;
}

// An executable shell script standing in for the runner.
inline fs::path fake_runner(const fs::path& file, const std::string& body) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << body;
  fs::permissions(file, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec);
  return file;
}

class StudioProcess {
 public:
  explicit StudioProcess(const fs::path& experiments, const std::string& runner = "/nonexistent/runner") {
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("pipe");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    const std::string exe = PERNAV_STUDIO_EXE, exp = experiments.string();
    const char* argv[] = {exe.c_str(), "studio", "--experiments", exp.c_str(), "--port", "0", "--runner", runner.c_str(), nullptr};
    if (posix_spawn(&pid_, exe.c_str(), &actions, nullptr, const_cast<char**>(argv), environ) != 0) {
      throw std::runtime_error("cannot start " + exe);
    }
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[1]);
    out_ = ::fdopen(fds[0], "r");
    const std::string first = line();
    const auto colon = first.find(":", first.find("127.0.0.1"));
    if (first.rfind("studio: http://127.0.0.1:", 0) != 0 || colon == std::string::npos) {
      throw std::runtime_error("unexpected first line: " + first);
    }
    port_ = std::stoi(first.substr(colon + 1));
  }
  ~StudioProcess() {
    if (pid_ > 0) stop();
    if (out_ != nullptr) std::fclose(out_);
  }
  int port() const { return port_; }
  std::string line() {
    char buf[4096];
    if (std::fgets(buf, sizeof buf, out_) == nullptr) return "";
    std::string s(buf);
    if (!s.empty() && s.back() == '\n') s.pop_back();
    return s;
  }
  // Sends `sig`, waits up to 20 s; the exit code (or 128 + signal), or -1
  // when the server did not stop (then it is killed).
  int stop(int sig = SIGTERM) {
    ::kill(pid_, sig);
    int status = 0;
    pid_t done = 0;
    for (int i = 0; i < 2000 && (done = ::waitpid(pid_, &status, WNOHANG)) == 0; ++i) ::usleep(10000);
    if (done == 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, &status, 0);
      pid_ = -1;
      return -1;
    }
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }

 private:
  pid_t pid_ = -1;
  FILE* out_ = nullptr;
  int port_ = 0;
};

}  // namespace studio_test
