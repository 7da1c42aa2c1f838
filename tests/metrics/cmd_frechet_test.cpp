// The runner's `frechet` command, driven through CLI11 in-process.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "commands.h"

namespace fs = std::filesystem;

namespace {

struct Dir {
  fs::path path;
  Dir() : path(fs::temp_directory_path() / ("metrics_cmd_" + std::to_string(::getpid()))) {
    fs::create_directories(path);
  }
  ~Dir() { fs::remove_all(path); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name) << text;
    return (path / name).string();
  }
};

std::string run(std::vector<std::string> argv) {
  CLI::App app;
  app.require_subcommand(1);
  runner::register_frechet(app);
  std::ostringstream captured;
  std::streambuf* old = std::cout.rdbuf(captured.rdbuf());
  try {
    std::reverse(argv.begin(), argv.end());
    app.parse(argv);
  } catch (...) {
    std::cout.rdbuf(old);
    throw;
  }
  std::cout.rdbuf(old);
  return captured.str();
}

}  // namespace

TEST(CmdFrechet, PrintsDistancesAndWritesPlot) {
  Dir d;
  const std::string a = d.write("a.csv", "x,y\n0,0\n2,0\n");
  const std::string b = d.write("b.csv", "# demonstration\n0,0\n\n1,0\n");
  const std::string svg = (d.path / "f.svg").string();
  const std::string out = run({"frechet", a, b, "--plot", svg});
  EXPECT_NE(out.find("frechet_continuous_m = 1\n"), std::string::npos) << out;
  EXPECT_NE(out.find("frechet_discrete_m = 1\n"), std::string::npos) << out;
  EXPECT_NE(out.find("direction = forward"), std::string::npos) << out;
  EXPECT_NE(out.find("t_star = 0.5"), std::string::npos) << out;
  ASSERT_TRUE(fs::exists(svg));
  std::ifstream in(svg);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(text.find("<svg"), std::string::npos);
  EXPECT_NE(text.find("t* = 50.0 %"), std::string::npos);
  for (const auto& e : fs::directory_iterator(d.path)) {
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
  }
}

TEST(CmdFrechet, DiscreteAndPhiAndReversed) {
  Dir d;
  const std::string a = d.write("a.csv", "t,x,y,yaw\n0,-1,0,0\n1,1,0,0\n");
  const std::string b = d.write("b.csv", "0,0\n1,0\n");
  const std::string out = run({"frechet", a, b, "--discrete", "--phi", "2.356194490192345"});
  EXPECT_NE(out.find("metric = discrete"), std::string::npos) << out;
  EXPECT_NE(out.find("direction = reversed"), std::string::npos) << out;
}

TEST(CmdFrechet, BadLineNamesFileAndLine) {
  Dir d;
  const std::string a = d.write("a.csv", "x,y\n0,0\n1,zero\n");
  const std::string b = d.write("b.csv", "0,0\n1,0\n");
  try {
    run({"frechet", a, b});
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("a.csv:3: y is not a finite number: 'zero'"),
              std::string::npos)
        << e.what();
  }
}
