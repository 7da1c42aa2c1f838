#include "common/rng.h"

#include <bit>
#include <cmath>
#include <numbers>

#include "common/hash.h"

namespace common {
namespace {
uint64_t splitmix64(uint64_t& x) {
  uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
}  // namespace

uint64_t stream_key(uint64_t seed, std::string_view purpose, uint64_t index) {
  uint64_t h = xxh64(&seed, sizeof seed, 0x70657276u);
  h = xxh64(purpose, h);
  return xxh64(&index, sizeof index, h);
}

Rng::Rng(uint64_t key) {
  for (uint64_t& s : s_) s = splitmix64(key);
}

uint64_t Rng::next_u64() {
  const uint64_t result = std::rotl(s_[1] * 5, 7) * 9;
  const uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = std::rotl(s_[3], 45);
  return result;
}

double Rng::uniform() { return double(next_u64() >> 11) * 0x1.0p-53; }

double Rng::uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

uint64_t Rng::below(uint64_t n) {
  // Rejection keeps the result unbiased for any n.
  const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
  uint64_t x;
  do {
    x = next_u64();
  } while (x >= limit);
  return x % n;
}

double Rng::normal(double mean, double stddev) {
  double u1;
  do {
    u1 = uniform();
  } while (u1 <= 0.0);
  const double u2 = uniform();
  return mean + stddev * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

Rng Rng::from_state(const State& state) {
  Rng r(0);
  for (int i = 0; i < 4; ++i) r.s_[i] = state[size_t(i)];
  return r;
}

Rng Rng::fork(uint64_t index) {
  uint64_t base = next_u64();
  return Rng(xxh64(&index, sizeof index, base));
}

}  // namespace common
