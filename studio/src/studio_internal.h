// The studio's parts behind serve_studio: the demonstration as JSON and as
// file text, the index edits, the HTTP handlers and the training child.
#pragma once

#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "demos/demos.h"
#include "studio/studio.h"

namespace httplib {
class Server;
}

namespace studio {

namespace fs = std::filesystem;
using nlohmann::json;

// A request the studio refuses: the status code (4xx) and why.
struct RequestError : std::runtime_error {
  RequestError(int status_code, const std::string& message) : std::runtime_error(message), status(status_code) {}
  int status;
};

// Names that become file or folder names: [a-z0-9_-], 1 to 64 characters,
// starting with a letter or digit. Throws RequestError 400 naming `what`.
std::string sanitized_name(const json& value, const std::string& what);

// ---- The demonstration as the page sends it, and as a file -------------------------
// The page's JSON mirrors the file: {scene, scenario, description,
// robot: {path, cruise_speed_mps, start_delay_s?}, human: {position} | {trajectory}}.
// Throws RequestError 400 naming the key when a value has the wrong type.
std::string demonstration_toml(const json& demo);
json demonstration_json(const demos::Demonstration& demo);
// Same scene, scenario, description, points, speeds and human, value for value.
bool same_demonstration(const demos::Demonstration& a, const demos::Demonstration& b);

// The index text with `file` added to scenario `name`'s files (an existing
// scenario) or a new [[scenario]] block appended; comments and layout kept.
std::string index_with_file(const std::string& index_text, const std::string& scenario, const std::string& file);
std::string index_with_scenario(const std::string& index_text, const demos::Scenario& scenario);

// ---- Paths of the experiments folder -------------------------------------------
struct Folders {
  fs::path experiments, scenes, demonstrations, index, web, studio_runs;
};
Folders folders_of(const StudioDef& def);

// ---- The handlers ---------------------------------------------------------------
class Training;
void add_api_routes(httplib::Server& server, const Folders& folders, Training& training);

// One training run at a time: the runner as a child process, its JSON
// progress lines kept for the page.
class Training {
 public:
  Training(fs::path runner, Folders folders);
  ~Training();  // stops a running child
  // Writes the manifest under studio-runs/NAME and starts the runner; RequestError 409 when one runs.
  json start(const std::string& name, const std::vector<std::string>& scenarios);
  json status(size_t since_line);
  void stop();

 private:
  void read_output(int fd);
  fs::path runner_;
  Folders folders_;
  std::mutex mutex_;
  int pid_ = -1;
  int exit_code_ = -1;
  bool running_ = false;
  std::string name_;
  std::vector<std::string> lines_;
  std::thread* reader_ = nullptr;
};

// The run folders the studio can play back from: studio-runs/*/run under the
// experiments folder and runs/* beside it; the eval jobs of one, with episodes.
json list_runs(const Folders& folders);
json run_episodes(const Folders& folders, const std::string& run, const std::string& stage, const std::string& job_key);
// The episodes of an MCAP episode log, in episodes.json's shape (robot, robot_yaw, human, goal, outcome).
json mcap_episodes(const fs::path& file);

}  // namespace studio
