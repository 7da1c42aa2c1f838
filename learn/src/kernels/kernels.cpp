// The public entry points of learn/kernels.h: the run-time choice of ISA and
// the dense products written as the GEMM of gemm.h.
#include "learn/kernels.h"

#include <immintrin.h>

#include <atomic>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "gemm.h"

namespace learn::kernels {

namespace {
std::atomic<int> g_active{-1};

void gemm(Isa isa, detail::Gemm g) {
  thread_local std::vector<float> scratch;  // the few-rows path's packed panel
  const size_t need = size_t(g.R > 0 ? g.R : 1) * detail::kRowPanel;
  if (scratch.size() < need) scratch.resize(need);
  g.scratch = scratch.data();
  if (isa == Isa::Avx512)
    detail::gemm_avx512(g);
  else
    detail::gemm_avx2(g);
}

// 8 x 8 block: dst[k + i * lds] = src[i + k * lss] for i, k < 8 (AVX2, the
// baseline; a copy, so no ISA question).
inline void transpose8(const float* src, long lss, float* dst, long lds) {
  __m256 r0 = _mm256_loadu_ps(src + 0 * lss), r1 = _mm256_loadu_ps(src + 1 * lss);
  __m256 r2 = _mm256_loadu_ps(src + 2 * lss), r3 = _mm256_loadu_ps(src + 3 * lss);
  __m256 r4 = _mm256_loadu_ps(src + 4 * lss), r5 = _mm256_loadu_ps(src + 5 * lss);
  __m256 r6 = _mm256_loadu_ps(src + 6 * lss), r7 = _mm256_loadu_ps(src + 7 * lss);
  const __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1);
  const __m256 t2 = _mm256_unpacklo_ps(r2, r3), t3 = _mm256_unpackhi_ps(r2, r3);
  const __m256 t4 = _mm256_unpacklo_ps(r4, r5), t5 = _mm256_unpackhi_ps(r4, r5);
  const __m256 t6 = _mm256_unpacklo_ps(r6, r7), t7 = _mm256_unpackhi_ps(r6, r7);
  const __m256 u0 = _mm256_shuffle_ps(t0, t2, 0x44), u1 = _mm256_shuffle_ps(t0, t2, 0xEE);
  const __m256 u2 = _mm256_shuffle_ps(t1, t3, 0x44), u3 = _mm256_shuffle_ps(t1, t3, 0xEE);
  const __m256 u4 = _mm256_shuffle_ps(t4, t6, 0x44), u5 = _mm256_shuffle_ps(t4, t6, 0xEE);
  const __m256 u6 = _mm256_shuffle_ps(t5, t7, 0x44), u7 = _mm256_shuffle_ps(t5, t7, 0xEE);
  _mm256_storeu_ps(dst + 0 * lds, _mm256_permute2f128_ps(u0, u4, 0x20));
  _mm256_storeu_ps(dst + 1 * lds, _mm256_permute2f128_ps(u1, u5, 0x20));
  _mm256_storeu_ps(dst + 2 * lds, _mm256_permute2f128_ps(u2, u6, 0x20));
  _mm256_storeu_ps(dst + 3 * lds, _mm256_permute2f128_ps(u3, u7, 0x20));
  _mm256_storeu_ps(dst + 4 * lds, _mm256_permute2f128_ps(u0, u4, 0x31));
  _mm256_storeu_ps(dst + 5 * lds, _mm256_permute2f128_ps(u1, u5, 0x31));
  _mm256_storeu_ps(dst + 6 * lds, _mm256_permute2f128_ps(u2, u6, 0x31));
  _mm256_storeu_ps(dst + 7 * lds, _mm256_permute2f128_ps(u3, u7, 0x31));
}

// wt (in x out) = w (out x in)^T, both column-major; copies only.
void transpose(int out, int in, const float* w, float* wt) {
  const int out8 = out - out % 8, in8 = in - in % 8;
  constexpr int kTile = 32;  // 32 x 32 tiles: 5x faster than whole rows of blocks at 256 x 256 (cache sets)
  for (int i0 = 0; i0 < out8; i0 += kTile)
    for (int k0 = 0; k0 < in8; k0 += kTile) {
      const int i1 = i0 + kTile < out8 ? i0 + kTile : out8, k1 = k0 + kTile < in8 ? k0 + kTile : in8;
      for (int k = k0; k < k1; k += 8)
        for (int i = i0; i < i1; i += 8) transpose8(w + i + long(k) * out, out, wt + k + long(i) * in, in);
    }
  for (int k = 0; k < in; ++k)  // the edges
    for (int i = k < in8 ? out8 : 0; i < out; ++i) wt[k + long(i) * in] = w[i + long(k) * out];
}
}  // namespace

const char* isa_name(Isa isa) { return isa == Isa::Avx512 ? "avx512" : "avx2"; }

bool cpu_has_avx512() {
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
           __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq");
  }();
  return has;
}

Isa default_isa() {
  const char* env = std::getenv("PERNAV_ISA");
  const std::string want = env ? env : "";
  if (want.empty() || want == "auto") return cpu_has_avx512() ? Isa::Avx512 : Isa::Avx2;
  if (want == "avx2") return Isa::Avx2;
  if (want == "avx512") {
    if (!cpu_has_avx512()) throw std::runtime_error("PERNAV_ISA=avx512: this CPU has no AVX-512 (F, VL, BW, DQ)");
    return Isa::Avx512;
  }
  throw std::runtime_error("PERNAV_ISA='" + want + "': expected avx2, avx512 or auto");
}

Isa active_isa() {
  int v = g_active.load(std::memory_order_relaxed);
  if (v < 0) {
    v = int(default_isa());
    int expected = -1;
    if (!g_active.compare_exchange_strong(expected, v)) v = expected;
  }
  return Isa(v);
}

void set_active_isa(Isa isa) {
  if (isa == Isa::Avx512 && !cpu_has_avx512())
    throw std::runtime_error("set_active_isa(avx512): this CPU has no AVX-512 (F, VL, BW, DQ)");
  g_active.store(int(isa), std::memory_order_relaxed);
}

namespace {
void check_isa(Isa isa) {
  if (isa == Isa::Avx512 && !cpu_has_avx512())
    throw std::runtime_error("learn::kernels: AVX-512 requested on a CPU without it");
}
}  // namespace

void dense_forward(Isa isa, int out, int in, int n, const float* w, const float* b, const float* x, float* y) {
  check_isa(isa);
  detail::Gemm g;
  g.M = out, g.N = n, g.R = in;
  g.a = w, g.lda = out;
  g.b = x, g.b_rs = 1, g.b_cs = in;
  g.c = y, g.ldc = out;
  g.init = b ? detail::Init::Bias : detail::Init::Zero, g.bias = b;
  gemm(isa, g);
}

void dense_backward_weight(Isa isa, int out, int in, int n, const float* dy, const float* x, float* dw,
                           float* db) {
  check_isa(isa);
  detail::Gemm g;
  g.M = out, g.N = in, g.R = n;
  g.a = dy, g.lda = out;
  g.b = x, g.b_rs = in, g.b_cs = 1;
  g.c = dw, g.ldc = out;
  g.init = detail::Init::Accumulate;
  gemm(isa, g);
  if (db)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < out; ++i) db[i] += dy[i + long(j) * out];
}

void dense_backward_input(Isa isa, int out, int in, int n, const float* w, const float* dy, float* dx,
                          float* wt_scratch) {
  check_isa(isa);
  transpose(out, in, w, wt_scratch);
  detail::Gemm g;
  g.M = in, g.N = n, g.R = out;
  g.a = wt_scratch, g.lda = in;
  g.b = dy, g.b_rs = 1, g.b_cs = out;
  g.c = dx, g.ldc = in;
  g.init = detail::Init::Zero;
  gemm(isa, g);
}

}  // namespace learn::kernels
