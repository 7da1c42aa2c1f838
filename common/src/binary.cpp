#include "common/binary.h"

namespace common {

BinaryWriter& BinaryWriter::put_string(std::string_view s) {
  if (s.size() > UINT32_MAX) throw BinaryError("a string of " + std::to_string(s.size()) + " bytes does not fit a u32 length");
  put(uint32_t(s.size()));
  return put_bytes(s);
}

void BinaryReader::fail(const std::string& problem) const { throw BinaryError(name_ + ": " + problem); }

void BinaryReader::need(uint64_t size, std::string_view what) const {
  if (size <= remaining()) return;
  fail("truncated: " + std::string(what) + " at byte offset " + std::to_string(pos_) + " needs " +
       std::to_string(size) + " bytes, " + std::to_string(remaining()) + " remain");
}

void BinaryReader::too_many(uint64_t count, size_t element_size, std::string_view what) const {
  fail("truncated: " + std::string(what) + " at byte offset " + std::to_string(pos_) + ": " + std::to_string(count) +
       " elements of " + std::to_string(element_size) + " bytes, " + std::to_string(remaining()) + " bytes remain");
}

std::string_view BinaryReader::get_bytes(uint64_t size, std::string_view what) {
  need(size, what);
  const std::string_view out = data_.substr(pos_, size_t(size));
  pos_ += size_t(size);
  return out;
}

std::string BinaryReader::get_string(std::string_view what) {
  const uint32_t size = get<uint32_t>(std::string(what) + " length");
  return std::string(get_bytes(size, what));
}

void BinaryReader::expect_magic(std::string_view magic, std::string_view description) {
  if (remaining() < magic.size() || data_.substr(pos_, magic.size()) != magic) {
    fail("not " + std::string(description) + " (bad magic at byte offset " + std::to_string(pos_) + ")");
  }
  pos_ += magic.size();
}

void BinaryReader::expect_end(std::string_view what) const {
  if (remaining() == 0) return;
  fail(std::to_string(remaining()) + " unexpected bytes after " + std::string(what) + " at byte offset " +
       std::to_string(pos_));
}

void BinaryReader::seek(size_t offset) {
  if (offset > data_.size()) {
    fail("offset " + std::to_string(offset) + " is past the end (" + std::to_string(data_.size()) + " bytes)");
  }
  pos_ = offset;
}

}  // namespace common
