// The checkpoint format: exact round trips, and every kind of bad file is an
// error that names the file and what is wrong.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "common/hash.h"
#include "learn/buffers.h"
#include "learn/checkpoint.h"

namespace {

namespace fs = std::filesystem;

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("pernav_learn_ckpt_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name) const { return dir_ / name; }

  // The sample's sections: a float and a double matrix, u64s and an RNG.
  void put_sample(learn::CheckpointWriter& w) {
    learn::MatF f(3, 2);
    f << 1, 2, 3, 4, 5, 6.5f;
    learn::Mat<double> d(1, 2);
    d << 0.1, -0.2;
    w.put("f", f);
    w.put("d", d);
    const uint64_t u[3] = {1, 2, 0xFFFFFFFFFFFFFFFFull};
    w.put_u64("u", u);
    w.put_rng("rng", rng_);
  }
  fs::path write_sample(const std::string& name) {
    learn::CheckpointWriter w("sample");
    put_sample(w);
    const fs::path p = file(name);
    w.write(p);
    return p;
  }
  static std::string slurp(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
  }
  static void spit(const fs::path& p, const std::string& s) {
    std::ofstream f(p, std::ios::binary | std::ios::trunc);
    f.write(s.data(), std::streamsize(s.size()));
  }
  // Expects CheckpointError mentioning the file and `fragment`.
  template <class F>
  static void expect_error(F&& f, const fs::path& p, const std::string& fragment) {
    try {
      f();
      ADD_FAILURE() << "no error for " << fragment;
    } catch (const learn::CheckpointError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
      EXPECT_NE(msg.find(fragment), std::string::npos) << msg;
    }
  }

  fs::path dir_;
  common::Rng rng_{42, "test.ckpt"};
};

TEST_F(CheckpointTest, RoundTripIsExact) {
  rng_.next_u64();
  const fs::path p = write_sample("a.ckpt");
  EXPECT_FALSE(fs::exists(file("a.ckpt.tmp")));
  learn::CheckpointReader r(p, "sample");
  learn::MatF f(3, 2);
  r.get("f", f);
  EXPECT_EQ(f(2, 1), 6.5f);
  EXPECT_EQ(f(0, 1), 2.0f);  // the comma initializer fills row by row
  learn::Mat<double> d(1, 2);
  r.get("d", d);
  EXPECT_EQ(d(0, 1), -0.2);
  EXPECT_EQ(r.get_u64("u"), (std::vector<uint64_t>{1, 2, 0xFFFFFFFFFFFFFFFFull}));
  common::Rng restored(0);
  r.get_rng("rng", restored);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(restored.next_u64(), rng_.next_u64());
}

TEST_F(CheckpointTest, MissingFile) {
  const fs::path p = file("nope.ckpt");
  expect_error([&] { learn::CheckpointReader r(p, "sample"); }, p, "cannot open");
}

TEST_F(CheckpointTest, ForeignFile) {
  const fs::path p = file("foreign.ckpt");
  spit(p, "this is a text file, not a checkpoint at all");
  expect_error([&] { learn::CheckpointReader r(p, "sample"); }, p, "bad magic");
}

TEST_F(CheckpointTest, TruncatedFile) {
  const fs::path p = write_sample("t.ckpt");
  const std::string full = slurp(p);
  for (size_t keep : {size_t(4), size_t(14), size_t(30), full.size() / 2, full.size() - 1}) {
    spit(p, full.substr(0, keep));
    try {
      learn::CheckpointReader r(p, "sample");
      ADD_FAILURE() << "truncated to " << keep << " bytes was accepted";
    } catch (const learn::CheckpointError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(p.string()), std::string::npos) << msg;
      EXPECT_TRUE(msg.find("truncated") != std::string::npos || msg.find("bad magic") != std::string::npos) << msg;
    }
  }
}

TEST_F(CheckpointTest, FlippedBitFailsTheChecksum) {
  const fs::path p = write_sample("flip.ckpt");
  std::string s = slurp(p);
  s[s.size() / 2] ^= 0x10;
  spit(p, s);
  expect_error([&] { learn::CheckpointReader r(p, "sample"); }, p, "checksum mismatch");
}

TEST_F(CheckpointTest, OtherVersionIsNamed) {
  const fs::path p = write_sample("v.ckpt");
  std::string s = slurp(p);
  const uint32_t v = 7;
  std::memcpy(&s[8], &v, 4);
  const uint64_t h = common::xxh64(s.data(), s.size() - 8, 0);
  std::memcpy(&s[s.size() - 8], &h, 8);
  spit(p, s);
  expect_error([&] { learn::CheckpointReader r(p, "sample"); }, p, "unsupported format version 7");
}

TEST_F(CheckpointTest, WrongKindShapeTypeOrMissingRecord) {
  const fs::path p = write_sample("k.ckpt");
  expect_error([&] { learn::CheckpointReader r(p, "td3"); }, p, "expected a 'td3'");
  learn::CheckpointReader r(p, "sample");
  learn::MatF wrong(2, 3);
  expect_error([&] { r.get("f", wrong); }, p, "record 'f' has shape 3x2, expected 2x3");
  learn::Mat<double> as_double(3, 2);
  expect_error([&] { r.get("f", as_double); }, p, "is a f32 matrix, expected a f64 matrix");
  expect_error([&] { r.get_u64("absent"); }, p, "missing record 'absent'");
}

TEST_F(CheckpointTest, UnwritableDirectoryIsAnError) {
  learn::CheckpointWriter w("sample");
  const fs::path p = file("no/such/dir/x.ckpt");
  expect_error([&] { w.write(p); }, p, "cannot open for writing");
}

TEST_F(CheckpointTest, BufferRoundTripAndRingOrder) {
  learn::TransitionBuffer b(2, 1, 5, learn::TransitionBuffer::WhenFull::Overwrite);
  for (int k = 0; k < 8; ++k) {  // wraps: holds 3..7
    const std::vector<float> s{float(k), float(-k)}, a{float(k) / 10};
    b.add({s, a, float(k), s, k % 2 == 0});
  }
  EXPECT_EQ(b.size(), 5u);
  learn::CheckpointWriter w("buffer");
  b.save(w, "replay");
  const fs::path p = file("b.ckpt");
  w.write(p);
  learn::TransitionBuffer c(2, 1, 5, learn::TransitionBuffer::WhenFull::Overwrite);
  c.load(learn::CheckpointReader(p, "buffer"), "replay");
  EXPECT_EQ(c.hash(), b.hash());
  common::Rng r1(1, "s"), r2(1, "s");
  const learn::TransitionBatch x = b.sample(20, r1), y = c.sample(20, r2);
  EXPECT_EQ(x.states, y.states);
  EXPECT_EQ(x.dones, y.dones);
  EXPECT_GE(x.rewards.minCoeff(), 3.0f);  // the oldest were overwritten

  learn::TransitionBuffer wrong(3, 1, 5, learn::TransitionBuffer::WhenFull::Overwrite);
  expect_error([&] { wrong.load(learn::CheckpointReader(p, "buffer"), "replay"); }, p, "replay.meta");

  learn::TransitionBuffer demos(2, 1, 2, learn::TransitionBuffer::WhenFull::Reject);
  const std::vector<float> s{0, 0}, a{0};
  demos.add({s, a, 0, s, false});
  demos.add({s, a, 0, s, false});
  EXPECT_THROW(demos.add({s, a, 0, s, false}), std::invalid_argument);
  EXPECT_THROW(b.add({std::vector<float>{1}, a, 0, s, false}), std::invalid_argument);
}

}  // namespace

// The file's bytes are part of every golden hash: pinned to the bytes the
// format has always produced (a layout change must be a new version).
TEST_F(CheckpointTest, BytesArePinned) {
  learn::CheckpointWriter w("sample");
  put_sample(w);
  const uint8_t b[5] = {9, 8, 7, 6, 5};
  w.put_bytes("b", b);
  const std::string bytes = w.bytes();
  EXPECT_EQ(bytes.size(), 251u);
  EXPECT_EQ(common::to_hex(common::xxh64(bytes.data(), bytes.size(), 0)), "85f2060d017c2b99");
}
