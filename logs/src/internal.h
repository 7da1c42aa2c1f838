// Private helpers shared by the writer and the reader.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "logs/mcap.h"

namespace logs::detail {

inline constexpr uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
inline constexpr size_t kRecordPrefix = 9;  // opcode + u64 length

enum Op : uint8_t {
  kHeader = 0x01, kFooter = 0x02, kSchema = 0x03, kChannel = 0x04, kMessage = 0x05, kChunk = 0x06,
  kMessageIndex = 0x07, kChunkIndex = 0x08, kAttachment = 0x09, kAttachmentIndex = 0x0A,
  kStatistics = 0x0B, kMetadata = 0x0C, kMetadataIndex = 0x0D, kSummaryOffset = 0x0E, kDataEnd = 0x0F,
};

// Little-endian appends into a growing byte vector.
struct Bytes {
  std::vector<uint8_t> v;
  void u8(uint8_t x) { v.push_back(x); }
  void u16(uint16_t x) { raw(&x, 2); }
  void u32(uint32_t x) { raw(&x, 4); }
  void u64(uint64_t x) { raw(&x, 8); }
  void raw(const void* p, size_t n) {
    const auto* b = static_cast<const uint8_t*>(p);
    v.insert(v.end(), b, b + n);  // no zero-fill before the copy
  }
  void str(std::string_view s) { u32(static_cast<uint32_t>(s.size())); raw(s.data(), s.size()); }
  void put_u64_at(size_t at, uint64_t x) { std::memcpy(v.data() + at, &x, 8); }
  size_t size() const { return v.size(); }
};

class Decompressor {
 public:
  Decompressor();
  ~Decompressor();
  Decompressor(const Decompressor&) = delete;
  Decompressor& operator=(const Decompressor&) = delete;
  // Output is exactly `declared_size` bytes or McapError at `offset`.
  void decompress(Compression c, std::span<const uint8_t> in, uint64_t declared_size,
                  std::vector<uint8_t>& out, const std::string& file, uint64_t offset);

 private:
  void* zstd_ = nullptr;
  void* lz4_ = nullptr;
};

class Compressor {
 public:
  Compressor(Compression c, int level);
  ~Compressor();
  Compressor(const Compressor&) = delete;
  Compressor& operator=(const Compressor&) = delete;
  // Replaces `out` with the compressed form of `in`.
  void compress(std::span<const uint8_t> in, std::vector<uint8_t>& out);

 private:
  Compression c_;
  int level_;
  void* zstd_ = nullptr;
};

}  // namespace logs::detail
