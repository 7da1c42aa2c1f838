// Speed of the deviation-aware metric and the distances. Prints figures;
// never fails on a slow machine. Run it 3 times and quote the median.
#include <algorithm>
#include <ctime>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "common/rng.h"
#include "metrics/frechet.h"

using metrics::Curve;

namespace {

// A demonstration-like path of n vertices over about 5 m.
Curve demonstration(std::size_t n) {
  Curve c;
  for (std::size_t i = 0; i < n; ++i) {
    const double x = 4.0 * static_cast<double>(i) / static_cast<double>(n - 1);
    c.push_back({x, 0.6 * std::sin(1.3 * x)});
  }
  return c;
}

// Follows the demonstration with 1 cm noise, leaves it at 60 % of its vertices.
Curve episode(const Curve& demo, uint64_t k) {
  common::Rng rng(11, "bench-episode", k);
  const std::size_t leave = demo.size() * 6 / 10;
  Curve c(demo.begin(), demo.begin() + static_cast<std::ptrdiff_t>(leave + 1));
  const double hx = demo[leave].x - demo[leave - 1].x, hy = demo[leave].y - demo[leave - 1].y;
  const double step = std::hypot(hx, hy), heading = std::atan2(hy, hx) + 0.9;
  while (c.size() < demo.size()) {
    c.push_back({c.back().x + step * std::cos(heading), c.back().y + step * std::sin(heading)});
  }
  for (auto& p : c) {
    p.x += rng.normal(0, 0.01);
    p.y += rng.normal(0, 0.01);
  }
  return c;
}

Curve random_walk(std::size_t n, uint64_t k) {
  common::Rng rng(11, "bench-walk", k);
  Curve c{{rng.uniform(-1, 1), rng.uniform(-1, 1)}};
  for (std::size_t i = 1; i < n; ++i) {
    c.push_back({c.back().x + rng.uniform(-1, 1), c.back().y + rng.uniform(-1, 1)});
  }
  return c;
}

double cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

// Median of the per-call times of 5 rounds, each round long enough to time.
// Thread CPU time, so that other processes on a loaded machine count less
// (caches and frequency are still shared).
double time_ms(const std::function<void()>& fn) {
  fn();  // warm-up
  std::vector<double> rounds;
  for (int r = 0; r < 5; ++r) {
    int calls = 0;
    const double start = cpu_ms();
    double elapsed = 0;
    do {
      fn();
      ++calls;
      elapsed = cpu_ms() - start;
    } while (elapsed < 50.0);
    rounds.push_back(elapsed / calls);
  }
  std::sort(rounds.begin(), rounds.end());
  return rounds[2];
}

void report(const char* name, const Curve& a, const Curve& b) {
  metrics::DeviationResult cont, disc;
  const double t_cont = time_ms([&] { cont = metrics::deviation_aware_frechet(a, b); });
  const double t_disc =
      time_ms([&] { disc = metrics::deviation_aware_frechet(a, b, {.discrete = true}); });
  double f = 0, fd = 0;
  const double t_f = time_ms([&] { f = metrics::frechet_distance(a, b); });
  const double t_fd = time_ms([&] { fd = metrics::discrete_frechet_distance(a, b); });
  std::printf("%-22s %4zu x %4zu  deviation continuous %9.3f ms (%3zu passes, t* %.4f f %.4f m)"
              "  discrete %8.3f ms (t* %.4f)  F %9.3f ms (%.6f m)  F_d %8.3f ms (%.6f m)\n",
              name, a.size(), b.size(), t_cont, cont.passes, cont.t_star, cont.f_star_m, t_disc,
              disc.t_star, t_f, f, t_fd, fd);
}

}  // namespace

int main() {
  std::printf("metrics benchmark (one thread; CPU ms per call, median of 5 rounds)\n");
  for (std::size_t n : {150u, 1000u}) {
    const Curve demo = demonstration(n);
    report("episode vs demo", episode(demo, n), demo);
    report("random walks", random_walk(n, 2 * n), random_walk(n, 2 * n + 1));
  }
  return 0;
}
