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
#include "transpose.h"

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

}  // namespace

// Both column-major; copies only.
void transpose(int out, int in, const float* w, float* wt) {
  const int out8 = out - out % 8, in8 = in - in % 8;
  constexpr int kTile = 32;  // 32 x 32 tiles: 5x faster than whole rows of blocks at 256 x 256 (cache sets)
  for (int i0 = 0; i0 < out8; i0 += kTile)
    for (int k0 = 0; k0 < in8; k0 += kTile) {
      const int i1 = i0 + kTile < out8 ? i0 + kTile : out8, k1 = k0 + kTile < in8 ? k0 + kTile : in8;
      for (int k = k0; k < k1; k += 8)
        for (int i = i0; i < i1; i += 8) detail::transpose8(w + i + long(k) * out, out, wt + k + long(i) * in, in);
    }
  for (int k = 0; k < in; ++k)  // the edges
    for (int i = k < in8 ? out8 : 0; i < out; ++i) wt[k + long(i) * in] = w[i + long(k) * out];
}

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

void dense_forward_accumulate(Isa isa, int out, int in, int n, const float* w, const float* x, float* y) {
  check_isa(isa);
  detail::Gemm g;
  g.M = out, g.N = n, g.R = in;
  g.a = w, g.lda = out;
  g.b = x, g.b_rs = 1, g.b_cs = in;
  g.c = y, g.ldc = out;
  g.init = detail::Init::Accumulate;
  gemm(isa, g);
}

static_assert(kBlockColumns == detail::kBlockColumns);

void dense_backward_input_blocks(Isa isa, int out, int in, int n, const float* w, const float* dy, float* wt_scratch,
                                 float* block_scratch, BlockDone done, void* ctx) {
  check_isa(isa);
  transpose(out, in, w, wt_scratch);
  detail::Gemm g;
  g.M = in, g.N = n, g.R = out;
  g.a = wt_scratch, g.lda = in;
  g.b = dy, g.b_rs = 1, g.b_cs = out;
  g.init = detail::Init::Zero;
  g.done = done, g.ctx = ctx, g.block = block_scratch;
  gemm(isa, g);
}

void patches_forward(Isa isa, int out, const Patches& p, const float* w, const float* b, float* y) {
  check_isa(isa);
  detail::Gemm g;
  g.M = out, g.N = p.cols, g.R = p.rows;
  g.a = w, g.lda = out;
  g.b = p.image, g.b_roff = p.row_offset, g.b_coff = p.col_offset;
  g.c = y, g.ldc = out;
  g.init = b ? detail::Init::Bias : detail::Init::Zero, g.bias = b;
  gemm(isa, g);
}

void patches_backward_weight(Isa isa, int out, const Patches& p, const float* dy, float* dw, float* db) {
  check_isa(isa);
  detail::Gemm g;
  g.M = out, g.N = p.rows, g.R = p.cols;  // the reduction runs over the positions
  g.a = dy, g.lda = out;
  g.b = p.image, g.b_roff = p.col_offset, g.b_coff = p.row_offset;
  g.c = dw, g.ldc = out;
  g.init = detail::Init::Accumulate;
  gemm(isa, g);
  if (db)
    for (int j = 0; j < p.cols; ++j)
      for (int i = 0; i < out; ++i) db[i] += dy[i + long(j) * out];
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
