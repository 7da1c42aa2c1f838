// The fixed-order GEMM for AVX-512 (F, VL, BW, DQ); this file alone is
// compiled with those flags (learn/CMakeLists.txt) and runs only where
// cpu_has_avx512() says so.
#include "gemm_impl.h"

namespace learn::kernels::detail {
namespace {
struct Avx512 {
  using T = __m512;
  using Mask = __mmask16;
  static constexpr int W = 16;
  static constexpr int kVectors = 3, kColumns = 8;  // 24 accumulators of 32 registers
  static constexpr int kGemvVectors = 8;
  static constexpr int kRowsMaxM = 4, kRowTile = 4, kRowVectors = 3;  // few rows: 4 rows x 48 columns
  static T zero() { return _mm512_setzero_ps(); }
  static T load(const float* p) { return _mm512_loadu_ps(p); }
  static T load_mask(const float* p, Mask m) { return _mm512_maskz_loadu_ps(m, p); }
  static void store(float* p, T v) { _mm512_storeu_ps(p, v); }
  static void store_mask(float* p, Mask m, T v) { _mm512_mask_storeu_ps(p, m, v); }
  static T broadcast(const float* p) { return _mm512_set1_ps(*p); }
  static T fma(T a, T b, T c) { return _mm512_fmadd_ps(a, b, c); }
  static Mask mask(int n) { return Mask((1u << n) - 1u); }
};
}  // namespace

void gemm_avx512(const Gemm& g) { gemm<Avx512>(g); }

}  // namespace learn::kernels::detail
