// The one primitive both ISA builds implement (private to learn).
// No standard headers here: this file is compiled with AVX-512 flags too, and
// an inline function it instantiated could be chosen by the linker for code
// that runs on CPUs without AVX-512.
#pragma once

namespace learn::kernels::detail {

enum class Init { Zero, Bias, Accumulate };

// C(m, n) = init(m, n) (+) A(m, 0) B(0, n) (+) ... (+) A(m, R-1) B(R-1, n), one
// fma chain per element in increasing r, for m < M, n < N, with
//   A(m, r) = a[m + r * lda]            (contiguous in m)
//   B(r, n) = b[r * b_rs + n * b_cs]    (any strides: broadcast one at a time)
//   C(m, n) = c[m + n * ldc]            (contiguous in m)
//   init: 0, bias[m], or C(m, n) itself.
// or, with b_roff set, B gathered: B(r, n) = b[b_roff[r] + b_coff[n]] (a
// convolution's patches read from its zero-padded image, no im2col matrix).
struct Gemm {
  int M = 0, N = 0, R = 0;
  const float* a = nullptr;
  long lda = 0;
  const float* b = nullptr;
  long b_rs = 0, b_cs = 0;
  const int* b_roff = nullptr;
  const int* b_coff = nullptr;
  float* c = nullptr;
  long ldc = 0;
  Init init = Init::Zero;
  const float* bias = nullptr;
  // Set: C is not stored whole. Blocks of up to kBlockColumns columns are
  // computed into block (M x that, ldc M) and handed to done(ctx, block, n0,
  // ncols) in increasing n0; c and ldc are unused.
  void (*done)(void* ctx, const float* block, int n0, int ncols) = nullptr;
  void* ctx = nullptr;
  float* block = nullptr;
  // At least R * kRowPanel floats for the few-rows path (B's packed panel),
  // or null: then that path is not taken. Which path runs never changes a result.
  float* scratch = nullptr;
};

constexpr int kBlockColumns = 48;  // a multiple of both ISAs' column tiles

// The widest panel of B's columns the few-rows path packs.
constexpr int kRowPanel = 48;

void gemm_avx2(const Gemm& g);
void gemm_avx512(const Gemm& g);

}  // namespace learn::kernels::detail
