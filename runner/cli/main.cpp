// runner: the command-line program. Each sub-command registers itself from
// its file in cli/ (commands.h).
#include <cstdio>
#include <exception>

#include "commands.h"
#include "engine/manifest.h"  // ManifestError
#include "engine/run_folder.h"  // RunFolderBusy
#include "logs/mcap.h"  // McapError

int main(int argc, char** argv) {
  CLI::App app{"pernav runner: reproducible experiments for personalized robot navigation"};
  app.require_subcommand(1);
  runner::register_run(app);
  runner::register_status(app);
  runner::register_clean(app);
  runner::register_job(app);
  runner::register_keys(app);
  runner::register_sim(app);
  runner::register_replay(app);
  runner::register_frechet(app);
  runner::register_golden(app);
  runner::register_tune(app);
  runner::register_studio(app);
  runner::register_compare(app);
  runner::register_recover(app);
  runner::register_scenes(app);
  runner::register_personas(app);
  runner::register_version_and_help(app);
  try {
    std::vector<char*> args = runner::help_as_flag(app, argc, argv);
    app.parse(int(args.size()), args.data());
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const runner::RunFolderBusy& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 4;
  } catch (const logs::McapError& e) {
    // The reader's message names its recover mode; this is where the CLI offers it.
    std::fprintf(stderr, "error: %s\n(an unfinished log, e.g. a killed job's .mcap.tmp: runner recover %s --out FIXED.mcap "
                 "writes what can be recovered)\n", e.what(), e.file().c_str());
    return 1;
  } catch (const runner::ManifestError& e) {
    std::fprintf(stderr, "manifest errors:\n%s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
