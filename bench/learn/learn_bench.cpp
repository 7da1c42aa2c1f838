// Throughput of the learn module on one core. Prints figures; never fails on
// a slow machine. Usage: learn_bench [td3|vae|predictor|all]
#include <time.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "learn/predictor.h"
#include "learn/td3.h"
#include "learn/vae.h"

namespace {

using Clock = std::chrono::steady_clock;

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Items per second of wall time and of this thread's CPU time. On a shared
// machine the CPU-time figure is the closer estimate of a free core.
struct Rate {
  double wall, cpu;
};

template <class F>
Rate rate(int repeats, double items_per_repeat, F&& f) {
  f();  // warm caches and allocations
  const auto t0 = Clock::now();
  const double c0 = thread_cpu_s();
  for (int i = 0; i < repeats; ++i) f();
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  const double c = thread_cpu_s() - c0;
  return {repeats * items_per_repeat / s, repeats * items_per_repeat / c};
}

void print(const char* what, Rate r) { std::printf("%-72s wall %9.1f   cpu %9.1f\n", what, r.wall, r.cpu); }

learn::MatF random_frames(int n, int size, common::Rng& rng) {
  learn::MatF m(size, n);
  for (Eigen::Index k = 0; k < m.size(); ++k) m.data()[k] = float(rng.uniform());
  return m;
}

void bench_td3() {
  learn::Td3Config c;
  c.state_dim = 37;
  learn::Td3Agent agent(c);
  common::Rng rng(1, "bench.td3");
  std::vector<float> s(37), s2(37);
  for (int k = 0; k < 5000; ++k) {
    for (float& x : s) x = float(rng.normal());
    for (float& x : s2) x = float(rng.normal());
    const std::vector<float> a = agent.random_action(rng);
    learn::Transition t{s, a, float(rng.normal()), s2, rng.bernoulli(0.05)};
    agent.add_experience(t);
    if (k < 2000) agent.add_demonstration(t);
  }
  for (int k = 0; k < 20; ++k) agent.update();
  print("td3_bc updates/s (256-256, state 37, batches 64+64, policy delay 2)",
        rate(400, 1.0, [&] { agent.update(); }));
  print("td3 act/s (batch 1, with exploration noise)", rate(5000, 1.0, [&] { agent.act(s, &rng); }));
}

void bench_vae() {
  learn::BetaVae vae(learn::VaeConfig{});
  common::Rng rng(1, "bench.vae");
  const learn::MatF clean = random_frames(32, vae.frame_size(), rng);
  const learn::MatF noisy = learn::add_dropout(clean, 0.05, rng);
  print("vae train images/s (batch 32, fwd+bwd+Adam, channels 16-32-32-64-64-128)",
        rate(15, 32.0, [&] { vae.train_step(noisy, clean); }));
  print("vae encode images/s (batch 32)", rate(40, 32.0, [&] { vae.encode(clean); }));
  const learn::MatF one = clean.col(0);
  print("vae encode images/s (batch 1)", rate(600, 1.0, [&] { vae.encode(one); }));
}

void bench_predictor() {
  learn::Predictor p(learn::PredictorConfig{});
  common::Rng rng(1, "bench.predictor");
  learn::PredictorBatch b;
  const int n = 64;
  b.inputs = random_frames(n, p.config().input_size(), rng);
  b.next_latent = random_frames(n, p.config().latent, rng);
  b.next_pose = random_frames(n, 2, rng);
  print("predictor train sequences/s (batch 64, 5 steps, 2x64 LSTM)", rate(300, n, [&] { p.train_step(b); }));
  const learn::MatF one = b.inputs.col(0);
  print("predictor predict/s (batch 1)", rate(3000, 1.0, [&] { p.predict(one); }));
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  if (what == "td3" || what == "all") bench_td3();
  if (what == "vae" || what == "all") bench_vae();
  if (what == "predictor" || what == "all") bench_predictor();
  return 0;
}
