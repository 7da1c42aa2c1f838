// runner studio: the demonstration studio (studio/README.md), a local web
// application backed by the pipeline's own scene, demonstration and camera
// code. Its "train on it" starts this same program as `runner run`.
#include "commands.h"
#include "studio/studio.h"

namespace runner {

void register_studio(CLI::App& app) {
  auto def = std::make_shared<studio::StudioDef>();
  CLI::App* cmd = app.add_subcommand("studio", "the demonstration studio: draw, check and save a demonstration, train on it");
  cmd->add_option("--experiments", def->experiments_dir, "the experiments folder (scenes/, demonstrations/)")
      ->capture_default_str();
  cmd->add_option("--port", def->port, "port to listen on (0: any free one)")->capture_default_str();
  cmd->add_option("--host", def->host, "address to bind; anything but 127.0.0.1 exposes the studio")
      ->capture_default_str();
  cmd->add_option("--runner", def->runner_path, "the runner that trains (default: this program)");
  cmd->add_option("--web", def->web_dir, "the page's folder (default: the repository's studio/web)");
  cmd->callback([def] {
    const int code = studio::serve_studio(*def);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace runner
