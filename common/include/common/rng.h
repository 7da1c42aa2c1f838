// Seeded random streams (docs/design.md section 6). Every stream is derived from
// (master seed, purpose, index) by hashing, so stream k of a stage can be
// re-created alone, in any order, on any machine. There is no global RNG.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace common {

// The key of one stream: a hash of (seed, purpose, index).
uint64_t stream_key(uint64_t seed, std::string_view purpose, uint64_t index = 0);

// xoshiro256** seeded from a stream key through SplitMix64. All
// distributions are written here (not <random>'s), so values do not depend
// on the standard library's version.
class Rng {
 public:
  explicit Rng(uint64_t key);
  Rng(uint64_t seed, std::string_view purpose, uint64_t index = 0)
      : Rng(stream_key(seed, purpose, index)) {}

  uint64_t next_u64();
  double uniform();                      // [0, 1), 53 random bits
  double uniform(double lo, double hi);  // [lo, hi)
  uint64_t below(uint64_t n);            // uniform in [0, n), unbiased; n > 0
  double normal(double mean = 0.0, double stddev = 1.0);  // Box-Muller
  bool bernoulli(double p) { return uniform() < p; }
  // A new independent stream named by this one and `index` (for sub-tasks).
  Rng fork(uint64_t index);

  // The generator's whole state, for checkpoints: from_state(state())
  // continues the same sequence.
  using State = std::array<uint64_t, 4>;
  State state() const { return {s_[0], s_[1], s_[2], s_[3]}; }
  static Rng from_state(const State& state);

 private:
  uint64_t s_[4];
};

}  // namespace common
