// Dense products with a fixed reduction order, in two builds (AVX2 + FMA and
// AVX-512) chosen at run time, that give the same bits (issue 35).
//
// Every output element is ONE chain of fused multiply-adds over the reduced
// index, in increasing order, started from a defined value; the vector units
// only hold independent output elements (rows of the output), so neither the
// vector width nor the register blocking enters the arithmetic. The chains:
//
//   dense_forward:         y(i,j)  = b(i)      (+) W(i,0) x(0,j) (+) ... (+) W(i,K-1) x(K-1,j)
//   dense_backward_weight: dW(i,k) = dW(i,k)   (+) dy(i,0) x(k,0) (+) ... (+) dy(i,N-1) x(k,N-1)
//                          db(i)   = db(i) + dy(i,0) + ... + dy(i,N-1)   (plain adds)
//   dense_backward_input:  dx(k,j) = 0         (+) W(0,k) dy(0,j) (+) ... (+) W(O-1,k) dy(O-1,j)
//   dense_forward_accumulate: y(i,j) = y(i,j)  (+) W(i,0) x(0,j) (+) ... (+) W(i,K-1) x(K-1,j)
//
// The accumulating forward continues a chain another call started: an LSTM's
// gates z = b + W_x x + W_h h are one chain, b, then W_x's K terms, then W_h's.
//
// where a (+) u v is fma(u, v, a), evaluated left to right. Matrices are
// column-major (Eigen's default): W is out x in, x is in x n, y is out x n.
// These are not Eigen's orders: a layer on these kernels does not give
// Eigen's bits (see DenseKernel in learn/nn.h).
#pragma once

namespace learn::kernels {

enum class Isa { Avx2, Avx512 };

const char* isa_name(Isa isa);  // "avx2", "avx512"
bool cpu_has_avx512();          // AVX-512 F/VL/BW/DQ usable (CPU and OS)
// What the process runs unless told otherwise: AVX-512 when the CPU has it,
// AVX2 when the environment sets PERNAV_ISA=avx2 (PERNAV_ISA=avx512 on a CPU
// without it, or any other value, is an error: std::runtime_error).
Isa default_isa();
Isa active_isa();
// Tests and benchmarks: switch the process's path (std::runtime_error when
// the CPU lacks it). Not thread-safe against concurrent kernel calls.
void set_active_isa(Isa isa);

// b may be null: the chains then start from 0.
void dense_forward(Isa isa, int out, int in, int n, const float* w, const float* b, const float* x, float* y);
// db may be null: no bias gradient.
void dense_backward_weight(Isa isa, int out, int in, int n, const float* dy, const float* x, float* dw,
                           float* db);
// y continues its chains (see above); no bias.
void dense_forward_accumulate(Isa isa, int out, int in, int n, const float* w, const float* x, float* y);
// wt_scratch: out * in floats (W transposed is packed there).
void dense_backward_input(Isa isa, int out, int in, int n, const float* w, const float* dy, float* dx,
                          float* wt_scratch);

// wt (in x out) = w (out x in)^T, a copy. dense_forward(in, out, n, wt, nullptr,
// dy, dx) is then dense_backward_input's chain: callers that reuse one W for
// many products (an LSTM over its steps) transpose it once.
void transpose(int out, int in, const float* w, float* wt);

// dense_backward_input's dx (in x n), not stored whole: blocks of up to
// kBlockColumns columns (in x ncols, column-major) go to done(ctx, block, n0,
// ncols) in increasing n0, each while it is in cache. A convolution's input
// gradient scatters them onto the image there (col2im on a block) instead of
// writing and reading back a patch matrix. block_scratch: in * kBlockColumns floats.
constexpr int kBlockColumns = 48;
using BlockDone = void (*)(void* ctx, const float* block, int n0, int ncols);
void dense_backward_input_blocks(Isa isa, int out, int in, int n, const float* w, const float* dy, float* wt_scratch,
                                 float* block_scratch, BlockDone done, void* ctx);

// A convolution's patch matrix P without forming it (no im2col copy): rows r
// (patch entries), columns n (output positions), P(r, n) = image[row_offset[r]
// + col_offset[n]], the image zero-padded so that every tap is inside it.
// The products below are dense_forward and dense_backward_weight with x = P:
// the same chains, so the same bits as on an im2col matrix of P.
struct Patches {
  const float* image = nullptr;
  int rows = 0, cols = 0;
  const int* row_offset = nullptr;  // rows entries
  const int* col_offset = nullptr;  // cols entries
};
// y (out x cols) = b (+) W P; b may be null.
void patches_forward(Isa isa, int out, const Patches& p, const float* w, const float* b, float* y);
// dW (out x rows) (+)= dy P^T, db += rowsum dy (db may be null).
void patches_backward_weight(Isa isa, int out, const Patches& p, const float* dy, float* dw, float* db);

inline void dense_forward(int out, int in, int n, const float* w, const float* b, const float* x, float* y) {
  dense_forward(active_isa(), out, in, n, w, b, x, y);
}
inline void dense_backward_weight(int out, int in, int n, const float* dy, const float* x, float* dw, float* db) {
  dense_backward_weight(active_isa(), out, in, n, dy, x, dw, db);
}
inline void dense_forward_accumulate(int out, int in, int n, const float* w, const float* x, float* y) {
  dense_forward_accumulate(active_isa(), out, in, n, w, x, y);
}
inline void patches_forward(int out, const Patches& p, const float* w, const float* b, float* y) {
  patches_forward(active_isa(), out, p, w, b, y);
}
inline void patches_backward_weight(int out, const Patches& p, const float* dy, float* dw, float* db) {
  patches_backward_weight(active_isa(), out, p, dy, dw, db);
}
inline void dense_backward_input(int out, int in, int n, const float* w, const float* dy, float* dx,
                                 float* wt_scratch) {
  dense_backward_input(active_isa(), out, in, n, w, dy, dx, wt_scratch);
}

}  // namespace learn::kernels
