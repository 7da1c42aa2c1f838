// Stable hashes for content keys, golden hashes and per-step observation
// hashes. Both are defined by their published algorithms, so a value computed
// here matches any other implementation on any machine; the implementations
// are libxxhash's XXH64 and libcrypto's SHA-256.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace common {

// XXH64 of the bytes, chained through `seed`: xxh64(b, xxh64(a)) hashes a then b.
uint64_t xxh64(const void* data, size_t size, uint64_t seed);
inline uint64_t xxh64(std::string_view s, uint64_t seed = 0) {
  return xxh64(s.data(), s.size(), seed);
}
template <class T>
uint64_t xxh64_span(std::span<const T> values, uint64_t seed = 0) {
  return xxh64(values.data(), values.size_bytes(), seed);
}

// SHA-256, for artifact keys and file checksums where collisions must not matter.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(Sha256&& other) noexcept;
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  Sha256& update(const void* data, size_t size);
  Sha256& update(std::string_view s) { return update(s.data(), s.size()); }
  std::array<uint8_t, 32> digest();  // finishes; the object must not be updated after
  std::string hex_digest();

 private:
  void* ctx_;  // libcrypto's EVP_MD_CTX, kept out of this header
};

std::string sha256_hex(std::string_view data);
std::string to_hex(uint64_t value);  // 16 lower-case hex digits

}  // namespace common
