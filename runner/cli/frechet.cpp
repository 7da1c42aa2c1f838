// runner frechet A.csv B.csv: the Fréchet distances and the deviation-aware
// metric of a robot trajectory A against a demonstration B, with a plot of
// f(t). The computations and the SVG live in pernav::metrics.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "commands.h"
#include "metrics/csv.h"
#include "metrics/frechet.h"
#include "metrics/plot.h"

namespace runner {

namespace {

struct FrechetArgs {
  std::string a_path, b_path, plot_path;
  bool discrete = false;
  double phi_rad = metrics::kPhiKnee;
};

void write_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(tmp + ": cannot open for writing");
    out << text;
    out.close();
    if (!out) throw std::runtime_error(tmp + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw std::runtime_error(path + ": cannot rename the temporary file: " + ec.message());
  }
}

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

void run_frechet(const FrechetArgs& args) {
  const metrics::Curve a = metrics::read_curve_csv(args.a_path);
  const metrics::Curve b = metrics::read_curve_csv(args.b_path);
  const double continuous = metrics::frechet_distance(a, b);
  const double discrete = metrics::discrete_frechet_distance(a, b);
  metrics::DeviationOptions opt;
  opt.phi_rad = args.phi_rad;
  opt.discrete = args.discrete;
  const metrics::DeviationResult r = metrics::deviation_aware_frechet(a, b, opt);

  std::cout << "A = " << args.a_path << " (" << a.size() << " points)\n"
            << "B = " << args.b_path << " (" << b.size() << " points)\n"
            << "frechet_continuous_m = " << num(continuous) << "\n"
            << "frechet_discrete_m = " << num(discrete) << "\n"
            << "metric = " << (args.discrete ? "discrete" : "continuous") << "\n"
            << "phi_rad = " << num(args.phi_rad)
            << (args.phi_rad == metrics::kPhiKnee ? " (knee, default)" : "") << "\n"
            << "direction = " << metrics::to_string(r.direction) << "\n"
            << "t_star = " << num(r.t_star) << "\n"
            << "f_t_star_m = " << num(r.f_star_m) << "\n";

  if (!args.plot_path.empty()) {
    const bool rev = r.direction == metrics::Direction::reversed;
    const metrics::Curve ua = rev ? metrics::Curve(a.rbegin(), a.rend()) : a;
    const metrics::Curve ub = rev ? metrics::Curve(b.rbegin(), b.rend()) : b;
    metrics::PrefixPlot plot;
    plot.title = "f(A, B, t): " + std::filesystem::path(args.a_path).filename().string() +
                 " against " + std::filesystem::path(args.b_path).filename().string() +
                 (rev ? " (reversed)" : "");
    plot.continuous = metrics::PrefixFrechet(ua, ub).sample();
    plot.discrete = metrics::DiscretePrefixFrechet(ua, ub).sample();
    plot.t_star = r.t_star;
    plot.f_star_m = r.f_star_m;
    plot.t_star_label = std::string(args.discrete ? "discrete" : "continuous") + ", " +
                        metrics::to_string(r.direction);
    write_atomically(args.plot_path, metrics::prefix_plot_svg(plot));
    std::cout << "plot = " << args.plot_path << "\n";
  }
}

}  // namespace

void register_frechet(CLI::App& app) {
  auto args = std::make_shared<FrechetArgs>();
  CLI::App* cmd = app.add_subcommand(
      "frechet",
      "Fréchet distances and the deviation-aware metric f(A, B, t*) of trajectory A "
      "(robot) against B (demonstration); CSV files of x,y");
  cmd->add_option("A", args->a_path, "robot trajectory (CSV: x,y; header optional)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("B", args->b_path, "demonstration (CSV: x,y; header optional)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_flag("--discrete", args->discrete,
                "t* and f(t*) from the discrete (Eiter-Mannila) prefix function");
  cmd->add_option("--phi", args->phi_rad,
                  "phi of C(t) = cos(phi) f + sin(phi) t in rad; default -pi/4 (the knee); "
                  "the paper prints 3 pi/4");
  cmd->add_option("--plot", args->plot_path, "write an SVG of f(t) with t* marked");
  cmd->callback([args] { run_frechet(*args); });
}

}  // namespace runner
