// runner --version (which code, built how: the golden hashes hold only for the
// default ISA flags) and runner help [CMD] (the same text as --help).
#include <cstdio>
#include <vector>
#include <string>

#include "commands.h"
#include "learn/kernels.h"

#ifndef PERNAV_VERSION
#error "PERNAV_VERSION must be the project version (runner/cli/CMakeLists.txt)"
#endif

namespace runner {

namespace {

// What the compiler was allowed to use: the -march of the build and the
// instruction-set extensions it enabled, from its own predefined macros.
std::string isa_flags() {
  std::string s = PERNAV_BUILD_MARCH;
  const char* enabled[] = {
#ifdef __SSE4_2__
      "sse4.2",
#endif
#ifdef __AVX__
      "avx",
#endif
#ifdef __AVX2__
      "avx2",
#endif
#ifdef __FMA__
      "fma",
#endif
#ifdef __BMI2__
      "bmi2",
#endif
#ifdef __F16C__
      "f16c",
#endif
#ifdef __AVX512F__
      "avx512f",
#endif
      nullptr};
  std::string ext;
  for (const char* const* e = enabled; *e; ++e) ext += std::string(ext.empty() ? "" : " ") + *e;
  return s + " (" + (ext.empty() ? "baseline" : ext) + ")";
}

}  // namespace

std::string version_text() {
  return std::string("pernav runner ") + PERNAV_VERSION + "\n" +
         "code:     " + PERNAV_GIT_DESCRIBE + " (git describe when the build was configured)\n" +
         "compiler: " + PERNAV_COMPILER + " (" + __VERSION__ + "), " + PERNAV_BUILD_TYPE + "\n" +
         "ISA:      " + isa_flags() + "\n" +
         "kernels:  TD3's dense products on the fixed-order " + learn::kernels::isa_name(learn::kernels::active_isa()) +
         " path (PERNAV_ISA=avx2 forces the narrow one; both give the same bits)\n" +
         "flags:    " + PERNAV_BUILD_FLAGS + "\n" +
         (std::string(PERNAV_BUILD_MARCH) == "-march=x86-64-v3"
              ? "golden:   the default ISA; results match the committed golden hashes"
              : "golden:   NOT the default ISA; results do not match the committed golden hashes");
}

void register_version_and_help(CLI::App& app) {
  app.set_version_flag("--version", [] { return version_text(); }, "print the code version, compiler and ISA flags");
  // Listed with the commands; main() turns it into --help before parsing, so
  // its text is exactly --help's.
  // It runs only when main() left it alone: CMD is not a command.
  static std::string command;
  CLI::App* cmd = app.add_subcommand("help", "this help; runner help CMD: CMD --help");
  cmd->add_option("command", command, "a command");
  cmd->callback([] { throw std::runtime_error("no command '" + command + "'; runner help lists them"); });
}

std::vector<char*> help_as_flag(CLI::App& app, int argc, char** argv) {
  static std::string help_flag = "--help";
  std::vector<char*> args(argv, argv + argc);
  if (argc < 2 || argc > 3 || std::string(argv[1]) != "help") return args;
  if (argc == 3) {
    const CLI::App& commands = app;
    const auto subs = commands.get_subcommands([&](const CLI::App* s) { return s->get_name() == argv[2]; });
    if (subs.empty()) return args;
  }
  args.erase(args.begin() + 1);
  args.push_back(help_flag.data());
  return args;
}

}  // namespace runner
