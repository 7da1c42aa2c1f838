// The fixed-order GEMM for AVX2 + FMA (the build's x86-64-v3 baseline).
#include "gemm_impl.h"

namespace learn::kernels::detail {
namespace {
struct Avx2 {
  using T = __m256;
  using Mask = __m256i;
  static constexpr int W = 8;
  static constexpr int kVectors = 2, kColumns = 6;  // 12 accumulators of 16 registers
  static constexpr int kGemvVectors = 8;
  static constexpr int kRowsMaxM = 4, kRowTile = 4, kRowVectors = 3;  // few rows (output layers): 4 rows x 24 columns
  static T zero() { return _mm256_setzero_ps(); }
  static T load(const float* p) { return _mm256_loadu_ps(p); }
  static T load_mask(const float* p, Mask m) { return _mm256_maskload_ps(p, m); }
  static void store(float* p, T v) { _mm256_storeu_ps(p, v); }
  static void store_mask(float* p, Mask m, T v) { _mm256_maskstore_ps(p, m, v); }
  static T broadcast(const float* p) { return _mm256_broadcast_ss(p); }
  static T fma(T a, T b, T c) { return _mm256_fmadd_ps(a, b, c); }
  static Mask mask(int n) {
    return _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  }
};
}  // namespace

void gemm_avx2(const Gemm& g) { gemm<Avx2>(g); }

}  // namespace learn::kernels::detail
