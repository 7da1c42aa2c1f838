// The demonstration studio (issue 16): a local web application to draw a
// demonstration onto a scene's floor plan, check it with the pipeline's own
// demonstration code, save it into experiments/demonstrations, train on it
// through the runner and play back the evaluation episodes.
#pragma once

#include <cstddef>
#include <string>

namespace studio {

struct StudioDef {
  // Holds scenes/, demonstrations/index.toml; the only folder the studio writes to.
  std::string experiments_dir = "experiments";
  // 127.0.0.1 keeps the studio off the network; anything else must be asked for.
  std::string host = "127.0.0.1";
  int port = 8765;  // 0: any free port (the chosen one is printed)
  // The runner that "train on it" starts; empty: this program (`runner studio`).
  std::string runner_path;
  // The page's files; empty: the repository's studio/web.
  std::string web_dir;
  std::size_t max_body_bytes = 256 * 1024;
};

// Serves until SIGINT or SIGTERM; returns the process exit code (0 after a
// clean stop, 1 when the address cannot be bound or a folder is missing).
// Prints "studio: http://HOST:PORT/" on stdout once it listens.
int serve_studio(const StudioDef& def);

}  // namespace studio
