#include "common/hash.h"

#include <openssl/evp.h>
#include <xxhash.h>

#include <stdexcept>

namespace common {

uint64_t xxh64(const void* data, size_t size, uint64_t seed) { return XXH64(data, size, seed); }

namespace {
EVP_MD_CTX* ctx(void* p) { return static_cast<EVP_MD_CTX*>(p); }
}  // namespace

Sha256::Sha256() : ctx_(EVP_MD_CTX_new()) {
  if (ctx_ == nullptr || EVP_DigestInit_ex(ctx(ctx_), EVP_sha256(), nullptr) != 1) {
    EVP_MD_CTX_free(ctx(ctx_));
    throw std::runtime_error("SHA-256: libcrypto could not start a digest");
  }
}

Sha256::~Sha256() { EVP_MD_CTX_free(ctx(ctx_)); }

Sha256::Sha256(Sha256&& other) noexcept : ctx_(other.ctx_) { other.ctx_ = nullptr; }

Sha256& Sha256::update(const void* data, size_t size) {
  if (EVP_DigestUpdate(ctx(ctx_), data, size) != 1) throw std::runtime_error("SHA-256: libcrypto update failed");
  return *this;
}

std::array<uint8_t, 32> Sha256::digest() {
  std::array<uint8_t, 32> out;
  unsigned int size = 0;
  if (EVP_DigestFinal_ex(ctx(ctx_), out.data(), &size) != 1 || size != out.size()) {
    throw std::runtime_error("SHA-256: libcrypto final failed");
  }
  return out;
}

std::string Sha256::hex_digest() {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string s;
  for (uint8_t b : digest()) {
    s.push_back(kHex[b >> 4]);
    s.push_back(kHex[b & 15]);
  }
  return s;
}

std::string sha256_hex(std::string_view data) { return Sha256().update(data).hex_digest(); }

std::string to_hex(uint64_t value) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i, value >>= 4) s[i] = kHex[value & 15];
  return s;
}

}  // namespace common
