#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "common/hash.h"
#include "common/rng.h"

TEST(Hash, Xxh64KnownValues) {
  EXPECT_EQ(common::xxh64("", 0), 0xEF46DB3751D8E999ULL);
  EXPECT_EQ(common::xxh64("abc", 0), 0x44BC2CF5AD770999ULL);
  // The long-input path (>= 32 bytes) must differ from chaining short pieces.
  std::string long_input(100, 'x');
  EXPECT_NE(common::xxh64(long_input), common::xxh64(long_input.substr(0, 99)));
}

TEST(Hash, Sha256KnownValues) {
  EXPECT_EQ(common::sha256_hex(""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(common::sha256_hex("abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(common::sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  common::Sha256 pieces;
  pieces.update("ab").update("c");
  EXPECT_EQ(pieces.hex_digest(), common::sha256_hex("abc"));
}

TEST(Rng, StreamsAreReproducibleAndDistinct) {
  common::Rng a(7, "episode", 3), b(7, "episode", 3), c(7, "episode", 4), d(8, "episode", 3);
  const uint64_t first = a.next_u64();
  EXPECT_EQ(first, b.next_u64());
  EXPECT_NE(first, c.next_u64());
  EXPECT_NE(first, d.next_u64());
}

TEST(Rng, GoldenFirstValues) {
  // Pins the stream derivation: changing it changes every seeded result.
  common::Rng r(42, "golden", 0);
  EXPECT_EQ(common::to_hex(common::stream_key(42, "golden", 0)), "6f993e7da5531347");
  EXPECT_EQ(common::to_hex(r.next_u64()), "c96683a5f2c6b39b");
}

TEST(Rng, StateRoundTripContinuesTheSequence) {
  common::Rng a(3, "state");
  for (int i = 0; i < 5; ++i) a.next_u64();
  common::Rng b = common::Rng::from_state(a.state());
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.next_u64(), b.next_u64()) << i;
  EXPECT_NE(common::Rng::from_state({1, 2, 3, 4}).next_u64(), common::Rng(3, "state").next_u64());
}

TEST(Rng, DistributionsHaveTheirMoments) {
  common::Rng r(1, "moments");
  const int n = 200000;
  double sum = 0, sum2 = 0, usum = 0;
  int below_counts[5] = {};
  for (int i = 0; i < n; ++i) {
    double x = r.normal(0.5, 0.3);
    sum += x;
    sum2 += x * x;
    double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    usum += u;
    ++below_counts[r.below(5)];
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.5, 0.005);
  EXPECT_NEAR(std::sqrt(var), 0.3, 0.005);
  EXPECT_NEAR(usum / n, 0.5, 0.005);
  for (int c : below_counts) EXPECT_NEAR(c / double(n), 0.2, 0.01);
}
