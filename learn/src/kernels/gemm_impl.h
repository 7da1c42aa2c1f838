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
#include "transpose.h"

namespace learn::kernels::detail {
namespace {

template <class V, int MV, int NR, bool MaskLast, bool Gather>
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
  const long lda = g.lda;
  if constexpr (Gather) {
    const float* bcol[NR];
#pragma GCC unroll 16
    for (int j = 0; j < NR; ++j) bcol[j] = g.b + g.b_coff[n0 + j];
    const int* roff = g.b_roff;
    for (int r = 0; r < g.R; ++r) {
      const long ro = roff[r];
      T av[MV];
#pragma GCC unroll 16
      for (int v = 0; v < MV; ++v)
        av[v] = (MaskLast && v == MV - 1) ? V::load_mask(a + v * W, mask) : V::load(a + v * W);
#pragma GCC unroll 16
      for (int j = 0; j < NR; ++j) {
        const T bj = V::broadcast(bcol[j] + ro);
#pragma GCC unroll 16
        for (int v = 0; v < MV; ++v) acc[v][j] = V::fma(av[v], bj, acc[v][j]);
      }
      a += lda;
    }
  } else {
    const float* b = g.b + long(n0) * g.b_cs;
    const long b_rs = g.b_rs, b_cs = g.b_cs;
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
  const bool gather = g.b_roff != nullptr;
  if (masked)
    gather ? micro<V, MV, NR, true, true>(g, m0, n0, mask) : micro<V, MV, NR, true, false>(g, m0, n0, mask);
  else
    gather ? micro<V, MV, NR, false, true>(g, m0, n0, mask) : micro<V, MV, NR, false, false>(g, m0, n0, mask);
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

// ------------------------------------------------------------ few rows
// When C has few rows (a network's output layer, a convolution's few
// channels), vectors of rows would be mostly empty: the vectors hold C's
// columns instead. B's panel of up to kRowPanel columns is packed r-major
// (panel[r * pw + j] = B(r, n0 + j), zeros up to pw), A's entries are
// broadcast, and each element is the same chain as above.

void pack_panel(const Gemm& g, float* panel, int pw, int n0, int ncols, int r0, int rc) {
  if (g.b_roff) {
    for (int r = 0; r < rc; ++r) {
      const float* src = g.b + g.b_roff[r0 + r];
      float* dst = panel + long(r) * pw;
      for (int j = 0; j < ncols; ++j) dst[j] = src[g.b_coff[n0 + j]];
      for (int j = ncols; j < pw; ++j) dst[j] = 0.0f;
    }
    return;
  }
  const float* b = g.b + long(r0) * g.b_rs + long(n0) * g.b_cs;
  if (g.b_cs == 1) {  // rows of B contiguous
    for (int r = 0; r < rc; ++r) {
      const float* src = b + long(r) * g.b_rs;
      float* dst = panel + long(r) * pw;
      for (int j = 0; j < ncols; ++j) dst[j] = src[j];
      for (int j = ncols; j < pw; ++j) dst[j] = 0.0f;
    }
    return;
  }
  const int r8 = g.b_rs == 1 ? rc - rc % 8 : 0, c8 = g.b_rs == 1 ? ncols - ncols % 8 : 0;
  for (int j = 0; j < c8; j += 8)  // columns of B contiguous: 8 x 8 transposes
    for (int r = 0; r < r8; r += 8) transpose8(b + r + long(j) * g.b_cs, g.b_cs, panel + long(r) * pw + j, pw);
  for (int r = 0; r < rc; ++r) {  // the rest one by one
    float* dst = panel + long(r) * pw;
    for (int j = r < r8 ? c8 : 0; j < ncols; ++j) dst[j] = b[long(r) * g.b_rs + long(j) * g.b_cs];
    for (int j = ncols; j < pw; ++j) dst[j] = 0.0f;
  }
}

template <class V, int MR, int NV>
void micro_rows(const Gemm& g, const float* panel, int m0, int n0, int ncols) {
  using T = typename V::T;
  constexpr int W = V::W, PW = NV * W;
  const bool direct = g.ldc == 1 && ncols == PW;  // C's row contiguous (one row) and whole
  alignas(64) float tmp[W];
  T acc[MR][NV];
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i)
#pragma GCC unroll 16
    for (int v = 0; v < NV; ++v) {
      if (g.init == Init::Zero) {
        acc[i][v] = V::zero();
      } else if (g.init == Init::Bias) {
        acc[i][v] = V::broadcast(g.bias + m0 + i);
      } else {
        const float* c = g.c + (m0 + i) + long(n0 + v * W) * g.ldc;
        if (direct) {
          acc[i][v] = V::load(c);
        } else {
          for (int l = 0; l < W; ++l) tmp[l] = v * W + l < ncols ? c[long(l) * g.ldc] : 0.0f;
          acc[i][v] = V::load(tmp);
        }
      }
    }
  const float* a = g.a + m0;
  const long lda = g.lda;
  const float* p = panel;
  for (int r = 0; r < g.R; ++r) {
    T bv[NV];
#pragma GCC unroll 16
    for (int v = 0; v < NV; ++v) bv[v] = V::load(p + v * W);
#pragma GCC unroll 16
    for (int i = 0; i < MR; ++i) {
      const T ai = V::broadcast(a + i);
#pragma GCC unroll 16
      for (int v = 0; v < NV; ++v) acc[i][v] = V::fma(ai, bv[v], acc[i][v]);
    }
    a += lda;
    p += PW;
  }
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i)
#pragma GCC unroll 16
    for (int v = 0; v < NV; ++v) {
      float* c = g.c + (m0 + i) + long(n0 + v * W) * g.ldc;
      if (direct) {
        V::store(c, acc[i][v]);
      } else {
        V::store(tmp, acc[i][v]);
        for (int l = 0; l < W && v * W + l < ncols; ++l) c[long(l) * g.ldc] = tmp[l];
      }
    }
}

template <class V, int MR, int NV>
void pick_rows(const Gemm& g, const float* panel, int m0, int n0, int ncols, int mr, int nv) {
  if constexpr (MR > 1) {
    if (mr < MR) return pick_rows<V, MR - 1, NV>(g, panel, m0, n0, ncols, mr, nv);
  }
  if constexpr (NV > 1) {
    if (nv < NV) return pick_rows<V, MR, NV - 1>(g, panel, m0, n0, ncols, mr, nv);
  }
  micro_rows<V, MR, NV>(g, panel, m0, n0, ncols);
}

// Panels outer (each packed once, over the whole reduction), row tiles inner.
template <class V, int MR, int NV>
void run_rows(const Gemm& g) {
  constexpr int W = V::W, PW = NV * V::W;
  static_assert(PW <= kRowPanel, "the panel must fit the caller's scratch");
  for (int n0 = 0; n0 < g.N; n0 += PW) {
    const int ncols = g.N - n0 < PW ? g.N - n0 : PW;
    const int nv = (ncols + W - 1) / W;
    pack_panel(g, g.scratch, nv * W, n0, ncols, 0, g.R);
    for (int m0 = 0; m0 < g.M; m0 += MR)
      pick_rows<V, MR, NV>(g, g.scratch, m0, n0, ncols, g.M - m0 < MR ? g.M - m0 : MR, nv);
  }
}

// One column (a batch of one): more rows per tile, so that enough independent
// chains are in flight to cover the FMA latency. Few rows and many columns:
// the few-rows path.
//
// A long reduction (a convolution's weight gradient runs over every position
// of the batch) with several column tiles would stream all of A from memory
// once per tile: it runs in blocks of r instead, each tile's chains stored to
// C and taken up again by the next block (Init::Accumulate). Storing a float
// and loading it back is exact, so each element is still the one chain.
template <class V>
void gemm(const Gemm& g);

// Blocks of columns into g.block, each handed on while it is in cache (the
// caller scatters it, e.g. col2im); which kernel computes a block does not
// change its bits, and blocks go out in increasing columns on every ISA.
template <class V>
void gemm_blocks(const Gemm& g) {
  for (int n0 = 0; n0 < g.N; n0 += kBlockColumns) {
    Gemm part = g;
    part.done = nullptr;
    part.N = g.N - n0 < kBlockColumns ? g.N - n0 : kBlockColumns;
    if (g.b_roff)
      part.b_coff = g.b_coff + n0;
    else
      part.b = g.b + long(n0) * g.b_cs;
    part.c = g.block, part.ldc = g.M;
    gemm<V>(part);
    g.done(g.ctx, g.block, n0, part.N);
  }
}

template <class V>
void gemm(const Gemm& g) {
  if (g.M <= 0 || g.N <= 0) return;
  if (g.done) {
    gemm_blocks<V>(g);
  } else if (g.N == 1) {
    run<V, V::kGemvVectors, 1>(g);
  } else if (g.scratch && g.M <= V::kRowsMaxM && g.N >= 2 * V::W) {
    run_rows<V, V::kRowTile, V::kRowVectors>(g);
  } else {
    const int block = g.M >= 256 ? 256 : 65536 / g.M;  // A's block about 256 KB: it stays in L2
    if (g.R <= 2 * block || g.N <= V::kColumns) return run<V, V::kVectors, V::kColumns>(g);
    for (int r0 = 0; r0 < g.R; r0 += block) {
      Gemm part = g;
      part.R = g.R - r0 < block ? g.R - r0 : block;
      part.a = g.a + long(r0) * g.lda;
      if (g.b_roff)
        part.b_roff = g.b_roff + r0;
      else
        part.b = g.b + long(r0) * g.b_rs;
      if (r0 > 0) part.init = Init::Accumulate;
      run<V, V::kVectors, V::kColumns>(part);
    }
  }
}

}  // namespace
}  // namespace learn::kernels::detail
