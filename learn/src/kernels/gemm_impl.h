// The fixed-order GEMM of gemm.h, written once over a vector type V and
// compiled once per ISA (gemm_avx2.cpp, gemm_avx512.cpp). Everything here has
// internal linkage (see gemm.h on standard headers).
//
// Blocking: an MV-vector by NR-column tile of C is held in registers while r
// runs over the whole reduction; there is no blocking over r, so each element
// is exactly the chain gemm.h defines, whatever MV, NR or the vector width.
// The last vector of a tile may be partial: masked loads and stores.
#pragma once

#include <immintrin.h>

#include "gemm.h"

namespace learn::kernels::detail {
namespace {

template <class V, int MV, int NR, bool MaskLast>
void micro(const Gemm& g, int m0, int n0, typename V::Mask mask) {
  using T = typename V::T;
  constexpr int W = V::W;
  T acc[MV][NR];
#pragma GCC unroll 16
  for (int v = 0; v < MV; ++v) {
    const bool masked = MaskLast && v == MV - 1;
#pragma GCC unroll 16
    for (int j = 0; j < NR; ++j) {
      if (g.init == Init::Zero)
        acc[v][j] = V::zero();
      else if (g.init == Init::Bias)
        acc[v][j] = masked ? V::load_mask(g.bias + m0 + v * W, mask) : V::load(g.bias + m0 + v * W);
      else {
        const float* c = g.c + m0 + v * W + long(n0 + j) * g.ldc;
        acc[v][j] = masked ? V::load_mask(c, mask) : V::load(c);
      }
    }
  }
  const float* a = g.a + m0;
  const float* b = g.b + long(n0) * g.b_cs;
  const long lda = g.lda, b_rs = g.b_rs, b_cs = g.b_cs;
  for (int r = 0; r < g.R; ++r) {
    T av[MV];
#pragma GCC unroll 16
    for (int v = 0; v < MV; ++v)
      av[v] = (MaskLast && v == MV - 1) ? V::load_mask(a + v * W, mask) : V::load(a + v * W);
#pragma GCC unroll 16
    for (int j = 0; j < NR; ++j) {
      const T bj = V::broadcast(b + j * b_cs);
#pragma GCC unroll 16
      for (int v = 0; v < MV; ++v) acc[v][j] = V::fma(av[v], bj, acc[v][j]);
    }
    a += lda;
    b += b_rs;
  }
#pragma GCC unroll 16
  for (int v = 0; v < MV; ++v)
#pragma GCC unroll 16
    for (int j = 0; j < NR; ++j) {
      float* c = g.c + m0 + v * W + long(n0 + j) * g.ldc;
      if (MaskLast && v == MV - 1)
        V::store_mask(c, mask, acc[v][j]);
      else
        V::store(c, acc[v][j]);
    }
}

// Picks the instantiation for the tile's vectors (mv) and columns (nr).
template <class V, int MV, int NR>
void pick_nr(const Gemm& g, int m0, int n0, int nr, bool masked, typename V::Mask mask) {
  if constexpr (NR > 1) {
    if (nr < NR) return pick_nr<V, MV, NR - 1>(g, m0, n0, nr, masked, mask);
  }
  if (masked)
    micro<V, MV, NR, true>(g, m0, n0, mask);
  else
    micro<V, MV, NR, false>(g, m0, n0, mask);
}

template <class V, int MV, int NR>
void pick_mv(const Gemm& g, int m0, int n0, int mv, int nr, bool masked, typename V::Mask mask) {
  if constexpr (MV > 1) {
    if (mv < MV) return pick_mv<V, MV - 1, NR>(g, m0, n0, mv, nr, masked, mask);
  }
  pick_nr<V, MV, NR>(g, m0, n0, nr, masked, mask);
}

// Tiles of up to MV vectors by NR columns; C's rows outer (a tile's strip of A
// stays in cache over the columns), columns inner.
template <class V, int MV, int NR>
void run(const Gemm& g) {
  constexpr int W = V::W;
  for (int m0 = 0; m0 < g.M;) {
    const int rem = g.M - m0;
    const int vectors = (rem + W - 1) / W;
    // Tiles of MV vectors; the last MV + 1 split evenly (256 rows in 16-wide
    // vectors: 3 3 3 3 2 2, not 3 3 3 3 3 1, whose one-vector tile is bound
    // by its broadcasts).
    const int mv = vectors <= MV ? vectors : vectors == MV + 1 ? (vectors + 1) / 2 : MV;
    const bool last = mv == vectors;
    const int tail = last ? rem % W : 0;
    const typename V::Mask mask = V::mask(tail);
    for (int n0 = 0; n0 < g.N; n0 += NR) {
      const int nr = g.N - n0 < NR ? g.N - n0 : NR;
      pick_mv<V, MV, NR>(g, m0, n0, mv, nr, tail != 0, mask);
    }
    m0 += mv * W;
  }
}

// One column (a batch of one): more rows per tile, so that enough independent
// chains are in flight to cover the FMA latency.
template <class V>
void gemm(const Gemm& g) {
  if (g.M <= 0 || g.N <= 0) return;
  if (g.N == 1)
    run<V, V::kGemvVectors, 1>(g);
  else
    run<V, V::kVectors, V::kColumns>(g);
}

}  // namespace
}  // namespace learn::kernels::detail
