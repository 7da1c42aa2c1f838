// pernav-studio: the demonstration studio on its own until `runner studio` calls serve_studio.
#include <CLI/CLI.hpp>

#include "studio/studio.h"

int main(int argc, char** argv) {
  studio::StudioDef def;
  CLI::App app{"The demonstration studio: draw, check and save demonstrations, train on them (studio/README.md)"};
  app.add_option("--experiments", def.experiments_dir, "the experiments folder (scenes/, demonstrations/)")->capture_default_str();
  app.add_option("--port", def.port, "port to listen on (0: any free one)")->capture_default_str();
  app.add_option("--host", def.host, "address to bind; anything but 127.0.0.1 exposes the studio")->capture_default_str();
  app.add_option("--runner", def.runner_path, "the runner that trains (default: beside this program, else ../runner/runner)");
  app.add_option("--web", def.web_dir, "the page's folder (default: the repository's studio/web)");
  CLI11_PARSE(app, argc, argv);
  return studio::serve_studio(def);
}
