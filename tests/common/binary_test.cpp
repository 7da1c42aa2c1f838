// Binary records: values come back as written, in little-endian bytes, and a
// short input fails with the name, the field and the byte offset.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>

#include "common/binary.h"

namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const common::BinaryError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Binary, RoundTripInLittleEndianBytes) {
  common::BinaryWriter w;
  const std::vector<float> floats{1.5f, -0.0f, std::nextafter(1.0f, 2.0f)};
  w.put_bytes("MAGIC").put(uint32_t(0x01020304)).put(int8_t(-2)).put(3.25).put_string("name").put_array(floats);
  const std::string& b = w.bytes();
  ASSERT_EQ(b.size(), 5u + 4 + 1 + 8 + 4 + 4 + 12);
  EXPECT_EQ(b.substr(5, 4), std::string("\x04\x03\x02\x01", 4));
  EXPECT_EQ(b.substr(18, 4), std::string("\x04\x00\x00\x00", 4));

  common::BinaryReader r(b, "x.bin");
  r.expect_magic("MAGIC", "an x file");
  EXPECT_EQ(r.get<uint32_t>("version"), 0x01020304u);
  EXPECT_EQ(r.get<int8_t>("small"), -2);
  EXPECT_EQ(r.get<double>("value"), 3.25);
  EXPECT_EQ(r.get_string("name"), "name");
  const std::vector<float> back = r.get_vector<float>(3, "floats");
  EXPECT_EQ(std::memcmp(back.data(), floats.data(), 12), 0);  // -0 and the last ulp survive
  r.expect_end("the floats");
}

TEST(Binary, ShortOrForeignInputNamesFieldAndOffset) {
  const std::string data("MAGIC\x07\x00\x00", 8);
  common::BinaryReader r(data, "x.bin");
  EXPECT_EQ(error_of([&] { common::BinaryReader(data, "x.bin").expect_magic("MAGIX", "an x file"); }),
            "x.bin: not an x file (bad magic at byte offset 0)");
  r.expect_magic("MAGIC", "an x file");
  EXPECT_EQ(error_of([&] { r.get<uint32_t>("version"); }), "x.bin: truncated: version at byte offset 5 needs 4 bytes, 3 remain");
  EXPECT_EQ(r.offset(), 5u);  // a failed read consumes nothing
  EXPECT_EQ(error_of([&] { r.get_vector<double>(uint64_t(1) << 62, "frames"); }),
            "x.bin: truncated: frames at byte offset 5: 4611686018427387904 elements of 8 bytes, 3 bytes remain");
  EXPECT_EQ(error_of([&] { r.get_string("name"); }), "x.bin: truncated: name length at byte offset 5 needs 4 bytes, 3 remain");
  EXPECT_EQ(r.get<uint16_t>("short"), 7u);
  EXPECT_EQ(error_of([&] { r.expect_end("the header"); }), "x.bin: 1 unexpected bytes after the header at byte offset 7");
  EXPECT_EQ(error_of([&] { r.seek(9); }), "x.bin: offset 9 is past the end (8 bytes)");
}

}  // namespace
