// Each runner sub-command lives in its own cmd_*.cpp and registers itself here.
#pragma once

#include <CLI/CLI.hpp>

namespace runner {

void register_sim(CLI::App& app);
void register_frechet(CLI::App& app);

}  // namespace runner
