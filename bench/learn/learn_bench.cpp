// Throughput of the learn module on one core. Prints figures; never fails on
// a slow machine. Usage: learn_bench [td3|vae|predictor|peak|dense|td3isa|all]
//   peak:   the FMA peak of one core per ISA (AVX2, AVX-512), float32
//   dense:  the dense products 256 x 256, batch 128: Eigen, fixed-order AVX2, AVX-512
//   td3isa: the TD3+BC update on Eigen, fixed-order AVX2 and AVX-512, side by side
//   vaeisa: the VAE training step (batch 32) the same way
//   vaeprof [im2col]: where the VAE training step's CPU time goes, per layer
//            and piece, on each variant (learn/profile.h); im2col: the
//            fixed-order convolutions through an im2col matrix (as before)
//   predisa: the predictor's training step (batch 64) side by side
// The side-by-side figures interleave the variants in rounds and print the
// median over rounds: on a loaded machine compare the ratios.
#include <immintrin.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "learn/kernels.h"
#include "learn/predictor.h"
#include "learn/profile.h"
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


// ---------------------------------------------------------------- side by side
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Seconds of wall and of thread CPU time of f().
template <class F>
std::pair<double, double> timed(F&& f) {
  const auto t0 = Clock::now();
  const double c0 = thread_cpu_s();
  f();
  return {std::chrono::duration<double>(Clock::now() - t0).count(), thread_cpu_s() - c0};
}

// FMA peak: independent accumulator chains, enough to cover the latency on
// both FMA pipes, each its own variable (an array lets GCC interchange the
// loops and go through memory). Returns a value so nothing is dropped.
#define PERNAV_FMA12(T, F)                                                                       \
  a0 = F(a0, m, c), a1 = F(a1, m, c), a2 = F(a2, m, c), a3 = F(a3, m, c), a4 = F(a4, m, c), \
  a5 = F(a5, m, c), a6 = F(a6, m, c), a7 = F(a7, m, c), a8 = F(a8, m, c), a9 = F(a9, m, c), \
  a10 = F(a10, m, c), a11 = F(a11, m, c)
__attribute__((target("avx2,fma"), noinline)) float fma_loop_avx2(long iters) {
  __m256 a0 = _mm256_set1_ps(0.f), a1 = _mm256_set1_ps(1.f), a2 = _mm256_set1_ps(2.f), a3 = _mm256_set1_ps(3.f),
         a4 = _mm256_set1_ps(4.f), a5 = _mm256_set1_ps(5.f), a6 = _mm256_set1_ps(6.f), a7 = _mm256_set1_ps(7.f),
         a8 = _mm256_set1_ps(8.f), a9 = _mm256_set1_ps(9.f), a10 = _mm256_set1_ps(10.f), a11 = _mm256_set1_ps(11.f);
  const __m256 m = _mm256_set1_ps(0.999999f), c = _mm256_set1_ps(1e-7f);
  for (long t = 0; t < iters; ++t) PERNAV_FMA12(__m256, _mm256_fmadd_ps);
  const __m256 s = _mm256_add_ps(
      _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(a0, a1), _mm256_add_ps(a2, a3)),
                    _mm256_add_ps(_mm256_add_ps(a4, a5), _mm256_add_ps(a6, a7))),
      _mm256_add_ps(_mm256_add_ps(a8, a9), _mm256_add_ps(a10, a11)));
  return _mm256_cvtss_f32(s);
}
// AVX-512: 12 zmm chains are 192 lanes in flight, as many as 24 ymm ones.
__attribute__((target("avx512f"), noinline)) float fma_loop_avx512(long iters) {
  __m512 a0 = _mm512_set1_ps(0.f), a1 = _mm512_set1_ps(1.f), a2 = _mm512_set1_ps(2.f), a3 = _mm512_set1_ps(3.f),
         a4 = _mm512_set1_ps(4.f), a5 = _mm512_set1_ps(5.f), a6 = _mm512_set1_ps(6.f), a7 = _mm512_set1_ps(7.f),
         a8 = _mm512_set1_ps(8.f), a9 = _mm512_set1_ps(9.f), a10 = _mm512_set1_ps(10.f), a11 = _mm512_set1_ps(11.f);
  const __m512 m = _mm512_set1_ps(0.999999f), c = _mm512_set1_ps(1e-7f);
  for (long t = 0; t < iters; ++t) PERNAV_FMA12(__m512, _mm512_fmadd_ps);
  const __m512 s = _mm512_add_ps(
      _mm512_add_ps(_mm512_add_ps(_mm512_add_ps(a0, a1), _mm512_add_ps(a2, a3)),
                    _mm512_add_ps(_mm512_add_ps(a4, a5), _mm512_add_ps(a6, a7))),
      _mm512_add_ps(_mm512_add_ps(a8, a9), _mm512_add_ps(a10, a11)));
  return _mm512_cvtss_f32(s);
}
#undef PERNAV_FMA12

struct Peaks {
  double avx2 = 0, avx512 = 0;  // GFLOP/s, thread CPU time
};

Peaks measure_peaks(bool print_them) {
  Peaks p;
  const long iters = 20'000'000;
  std::vector<double> r2, r5;
  volatile float sink = 0;
  for (int round = 0; round < 5; ++round) {
    auto [w2, c2] = timed([&] { sink = sink + fma_loop_avx2(iters); });
    r2.push_back(double(iters) * 12 * 8 * 2 / c2 * 1e-9);  // 12 chains of 8 lanes
    if (learn::kernels::cpu_has_avx512()) {
      auto [w5, c5] = timed([&] { sink = sink + fma_loop_avx512(iters); });
      r5.push_back(double(iters) * 12 * 16 * 2 / c5 * 1e-9);  // 12 chains of 16 lanes
    }
  }
  // The best round: the peak is what the core can do, not what the load left.
  p.avx2 = *std::max_element(r2.begin(), r2.end());
  if (!r5.empty()) p.avx512 = *std::max_element(r5.begin(), r5.end());
  if (print_them) {
    std::printf("FMA peak per core (float32, thread CPU time, best of 5): avx2 %.1f GFLOP/s (median %.1f)", p.avx2,
                median(r2));
    if (!r5.empty())
      std::printf(", avx512 %.1f GFLOP/s (median %.1f)\n", p.avx512, median(r5));
    else
      std::printf(", avx512: not on this CPU\n");
  }
  return p;
}

double peak_of(const Peaks& p, const std::string& variant) { return variant == "avx512" ? p.avx512 : p.avx2; }

// The variants of a side-by-side run: Eigen's GEMM (today's path) and the
// fixed-order kernels on each ISA the CPU has.
std::vector<std::string> variants() {
  std::vector<std::string> v{"eigen", "avx2"};
  if (learn::kernels::cpu_has_avx512()) v.push_back("avx512");
  return v;
}

void select(const std::string& variant) {
  if (variant != "eigen")
    learn::kernels::set_active_isa(variant == "avx512" ? learn::kernels::Isa::Avx512 : learn::kernels::Isa::Avx2);
}

// Runs each variant's body `per_round` times per round, `rounds` rounds,
// interleaved; prints the medians of items/s (wall, CPU), GFLOP/s (CPU) and
// the share of the variant's ISA peak (Eigen's against the AVX2 peak: it is
// built for x86-64-v3).
template <class Body>
void side_by_side(const char* what, int rounds, int per_round, double items, double flops_per_item,
                  const Peaks& peaks, Body&& body) {
  const std::vector<std::string> vs = variants();
  std::vector<std::vector<double>> wall(vs.size()), cpu(vs.size());
  for (size_t v = 0; v < vs.size(); ++v) {  // warm-up
    select(vs[v]);
    body(v);
  }
  for (int r = 0; r < rounds; ++r)
    for (size_t v = 0; v < vs.size(); ++v) {
      select(vs[v]);
      auto [w, c] = timed([&] {
        for (int i = 0; i < per_round; ++i) body(v);
      });
      wall[v].push_back(per_round * items / w);
      cpu[v].push_back(per_round * items / c);
    }
  std::printf("%s (median of %d interleaved rounds)\n", what, rounds);
  const double base_cpu = median(cpu[0]), base_wall = median(wall[0]);
  for (size_t v = 0; v < vs.size(); ++v) {
    const double mc = median(cpu[v]), mw = median(wall[v]);
    const double gflops = mc * flops_per_item * 1e-9;
    std::printf("  %-7s wall %10.1f/s  cpu %10.1f/s  x%.2f (cpu; wall x%.2f)  %6.1f GFLOP/s  %5.1f %% of the %s peak\n",
                vs[v].c_str(), mw, mc, mc / base_cpu, mw / base_wall, gflops,
                100.0 * gflops / peak_of(peaks, vs[v]), vs[v] == "avx512" ? "avx512" : "avx2");
  }
}

// Multiply-adds of the dense products of one TD3(+BC) update, averaged over
// the policy delay (learn/src/td3.cpp's calls).
double td3_update_flops(const learn::Td3Config& c, int n) {
  std::vector<int> actor{c.state_dim}, critic{c.state_dim + c.action_dim};
  for (int h : c.hidden) actor.push_back(h), critic.push_back(h);
  actor.push_back(c.action_dim), critic.push_back(1);
  auto sum = [&](const std::vector<int>& w, size_t from) {
    double s = 0;
    for (size_t i = from; i + 1 < w.size(); ++i) s += double(w[i]) * w[i + 1] * n;
    return s;
  };
  const double fa = sum(actor, 0), fc = sum(critic, 0);
  const double dx_a = sum(actor, 1), dx_c = sum(critic, 1), dx_c_all = fc;
  const double every = fa + 2 * fc + 2 * (fc + fc + dx_c);  // targets; both critics fwd + dW + dX
  const double actor_phase = fa + fc + dx_c_all + fa + dx_a;  // actor fwd, Q1 fwd, Q1 dX, actor dW + dX
  return 2.0 * (every + actor_phase / c.policy_delay);
}

void fill_td3(learn::Td3Agent& agent, int state_dim) {
  common::Rng rng(1, "bench.td3");
  std::vector<float> s(static_cast<size_t>(state_dim)), s2(static_cast<size_t>(state_dim));
  for (int k = 0; k < 5000; ++k) {
    for (float& x : s) x = float(rng.normal());
    for (float& x : s2) x = float(rng.normal());
    const std::vector<float> a = agent.random_action(rng);
    learn::Transition t{s, a, float(rng.normal()), s2, rng.bernoulli(0.05)};
    agent.add_experience(t);
    if (k < 2000) agent.add_demonstration(t);
  }
}

void bench_td3_isa(const Peaks& peaks) {
  learn::Td3Config c;
  c.state_dim = 37;
  std::vector<std::unique_ptr<learn::Td3Agent>> agents;
  for (const std::string& v : variants()) {
    c.dense_kernel = v == "eigen" ? learn::DenseKernel::Eigen : learn::DenseKernel::FixedOrder;
    agents.push_back(std::make_unique<learn::Td3Agent>(c));
    fill_td3(*agents.back(), c.state_dim);
    for (int k = 0; k < 20; ++k) agents.back()->update();
  }
  const double flops = td3_update_flops(c, c.batch_experience + c.batch_demo);
  std::printf("td3_bc update: %.1f MFLOP of dense products per update (256-256, state 37, batches 64+64, delay 2)\n",
              flops * 1e-6);
  side_by_side("td3_bc updates/s", 15, 40, 1.0, flops, peaks, [&](size_t v) { agents[v]->update(); });
}

void bench_dense(const Peaks& peaks) {
  const int out = 256, in = 256, n = 128;
  common::Rng rng(1, "bench.dense");
  learn::MatF w = random_frames(in, out, rng), x = random_frames(n, in, rng), dy = random_frames(n, out, rng);
  learn::MatF b = random_frames(1, out, rng), y(out, n), dw = learn::MatF::Zero(out, in), db = learn::MatF::Zero(out, 1);
  learn::MatF dx(in, n), wt(in, out);
  const double flops = 2.0 * out * in * n;
  const std::vector<std::string> vs = variants();
  side_by_side("dense forward y = W x + b, 256 x 256, batch 128 (products/s)", 15, 200, 1.0, flops, peaks,
               [&](size_t v) {
                 if (vs[v] == "eigen") {
                   y.noalias() = w * x;
                   y.colwise() += b.col(0);
                 } else {
                   learn::kernels::dense_forward(out, in, n, w.data(), b.data(), x.data(), y.data());
                 }
               });
  side_by_side("dense dW += dY X^T, db += rowsum dY (products/s)", 15, 200, 1.0, flops, peaks, [&](size_t v) {
    if (vs[v] == "eigen") {
      dw.noalias() += dy * x.transpose();
      db += dy.rowwise().sum();
    } else {
      learn::kernels::dense_backward_weight(out, in, n, dy.data(), x.data(), dw.data(), db.data());
    }
  });
  side_by_side("dense dX = W^T dY (products/s)", 15, 200, 1.0, flops, peaks, [&](size_t v) {
    if (vs[v] == "eigen")
      dx.noalias() = w.transpose() * dy;
    else
      learn::kernels::dense_backward_input(out, in, n, w.data(), dy.data(), dx.data(), wt.data());
  });
}

// Multiply-adds of the products of one VAE training step (learn/src/vae.cpp):
// the encoder's convolutions (no input gradient for the first), the head, the
// decoder's input layer and transposed convolutions, each forward, weight
// gradient and input gradient; the geometry is vae.cpp's.
double vae_step_flops(const learn::VaeConfig& c, int batch) {
  const int kernels[6] = {4, 3, 3, 3, 3, 3}, strides[6] = {2, 2, 2, 2, 1, 2};
  double macs = 0;
  int ch = 1, h = c.height, w = c.width;
  for (int k = 0; k < 6; ++k) {
    learn::ConvGeometry g;
    g.in_channels = ch, g.in_height = h, g.in_width = w, g.out_channels = c.channels[size_t(k)];
    g.kernel = kernels[k], g.stride = strides[k], g.padding = 1;
    const double one = double(g.out_channels) * g.patch_size() * g.out_height() * g.out_width() * batch;
    macs += (k == 0 ? 2 : 3) * one;  // encoder: forward, dW, dX (none for the first layer)
    macs += 3 * one;                  // decoder: the transposed one's forward, dW, dX
    ch = g.out_channels, h = g.out_height(), w = g.out_width();
  }
  const double flat = double(ch) * h * w;
  macs += 3 * flat * 2 * c.latent * batch + 3 * flat * c.latent * batch;  // head and decoder input
  return 2 * macs;
}

void bench_vae_isa(const Peaks& peaks) {
  const int batch = 32;
  std::vector<std::unique_ptr<learn::BetaVae>> vaes;
  learn::VaeConfig c;
  common::Rng rng(1, "bench.vae");
  for (const std::string& v : variants()) {
    c.dense_kernel = v == "eigen" ? learn::DenseKernel::Eigen : learn::DenseKernel::FixedOrder;
    vaes.push_back(std::make_unique<learn::BetaVae>(c));
  }
  const learn::MatF clean = random_frames(batch, vaes[0]->frame_size(), rng);
  const learn::MatF noisy = learn::add_dropout(clean, 0.05, rng);
  const double flops = vae_step_flops(c, batch);
  std::printf("vae train step: %.2f GFLOP of products per step (batch 32, channels 16-32-32-64-64-128)\n",
              flops * 1e-9);
  side_by_side("vae train images/s", 7, 2, batch, flops / batch, peaks,
               [&](size_t v) { vaes[v]->train_step(noisy, clean); });
}

// The split of one VAE training step (batch 32): each layer's pieces, then
// the totals per kind of piece, in ms of thread CPU time per step.
void bench_vae_profile(bool im2col) {
  learn::set_fixed_order_im2col(im2col);
  const int batch = 32, steps = 6;
  learn::VaeConfig c;
  common::Rng rng(1, "bench.vae");
  for (const std::string& v : variants()) {
    select(v);
    c.dense_kernel = v == "eigen" ? learn::DenseKernel::Eigen : learn::DenseKernel::FixedOrder;
    learn::BetaVae vae(c);
    const learn::MatF clean = random_frames(batch, vae.frame_size(), rng);
    const learn::MatF noisy = learn::add_dropout(clean, 0.05, rng);
    vae.train_step(noisy, clean);
    learn::profile::reset();
    learn::profile::enable(true);
    std::vector<double> totals;
    for (int i = 0; i < steps; ++i) totals.push_back(timed([&] { vae.train_step(noisy, clean); }).second);
    learn::profile::enable(false);
    double total = 0;
    for (double t : totals) total += t;
    const double ms = 1e3 / steps;
    std::printf("vae train step, %s: %.2f ms CPU per step (median %.2f), %d steps\n", v.c_str(), total * ms,
                1e3 * median(totals), steps);
    std::vector<std::pair<std::string, double>> kinds;
    double charged = 0;
    for (const learn::profile::Entry& e : learn::profile::entries()) {
      std::printf("  %-28s %8.3f ms\n", e.name.c_str(), e.seconds * ms);
      const std::string piece = e.name.substr(e.name.find('/') + 1);
      const bool product = piece == "fwd" || piece == "dW" || piece == "dX";
      const std::string kind = product ? "products (fwd, dW, dX)" : piece;
      auto it = std::find_if(kinds.begin(), kinds.end(), [&](const auto& k) { return k.first == kind; });
      if (it == kinds.end()) kinds.push_back({kind, 0.0}), it = kinds.end() - 1;
      it->second += e.seconds;
      charged += e.seconds;
    }
    kinds.push_back({"not charged", total - charged});
    std::printf("  by kind:\n");
    for (const auto& [kind, sec] : kinds)
      std::printf("    %-26s %8.3f ms  %5.1f %%\n", kind.c_str(), sec * ms, 100.0 * sec / total);
  }
}

// Multiply-adds of the products of one predictor training step
// (learn/src/nn_lstm.cpp, predictor.cpp): per LSTM layer and step the gate
// products forward, their weight gradients, W_h^T dz and (above the first
// layer) W_x^T dz; the heads on the last step's h forward, dW and dX.
double predictor_step_flops(const learn::PredictorConfig& c, int n) {
  const double H = c.hidden, G = 4.0 * c.hidden, T = c.history;
  double macs = 0;
  for (int l = 0; l < c.layers; ++l) {
    const double in = l == 0 ? c.lstm_input_size() : c.hidden;
    macs += T * G * in * n + (T - 1) * G * H * n;         // forward
    macs += T * G * in * n + (T - 1) * 2 * G * H * n;     // dW_x; dW_h and dh
    if (l > 0) macs += T * G * in * n;                    // dx into the layer below
  }
  macs += 3.0 * H * 2 * c.latent * n;                        // latent head
  macs += 3.0 * (H * c.pose_hidden + c.pose_hidden * 2.0) * n;  // pose MLP
  return 2 * macs;
}

void bench_predictor_isa(const Peaks& peaks) {
  const int n = 64;
  learn::PredictorConfig c;
  std::vector<std::unique_ptr<learn::Predictor>> ps;
  for (const std::string& v : variants()) {
    c.dense_kernel = v == "eigen" ? learn::DenseKernel::Eigen : learn::DenseKernel::FixedOrder;
    ps.push_back(std::make_unique<learn::Predictor>(c));
  }
  common::Rng rng(1, "bench.predictor");
  learn::PredictorBatch b;
  b.inputs = random_frames(n, c.input_size(), rng);
  b.next_latent = random_frames(n, c.latent, rng);
  b.next_pose = random_frames(n, 2, rng);
  const double flops = predictor_step_flops(c, n);
  std::printf("predictor train step: %.2f MFLOP of products per step (batch 64, 5 steps, 2x64 LSTM)\n", flops * 1e-6);
  side_by_side("predictor train sequences/s", 15, 40, n, flops / n, peaks, [&](size_t v) { ps[v]->train_step(b); });
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  if (what == "td3" || what == "all") bench_td3();
  if (what == "vae" || what == "all") bench_vae();
  if (what == "predictor" || what == "all") bench_predictor();
  if (what == "vaeprof") bench_vae_profile(argc > 2 && std::string(argv[2]) == "im2col");
  if (what == "peak" || what == "dense" || what == "td3isa" || what == "vaeisa" || what == "predisa" ||
      what == "all") {
    const Peaks peaks = measure_peaks(true);
    if (what == "dense" || what == "all") bench_dense(peaks);
    if (what == "td3isa" || what == "all") bench_td3_isa(peaks);
    if (what == "vaeisa" || what == "all") bench_vae_isa(peaks);
    if (what == "predisa" || what == "all") bench_predictor_isa(peaks);
  }
  return 0;
}
