// Little-endian fixed-layout binary records (checkpoints, the dataset, the
// demonstration buffer). The writer appends values to a byte string; the
// reader takes them back in the same order and refuses, before it copies or
// allocates, anything the remaining bytes cannot hold: "NAME: truncated: WHAT
// at byte offset N needs K bytes, R remain".
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace common {

class BinaryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace binary_detail {
template <class T>
concept Scalar = std::is_arithmetic_v<T> || std::is_enum_v<T>;

// Reverses each element's bytes in place; a no-op on little-endian hosts.
template <Scalar T>
void to_little_endian(std::span<uint8_t> bytes) {
  if constexpr (std::endian::native == std::endian::big && sizeof(T) > 1) {
    for (size_t i = 0; i + sizeof(T) <= bytes.size(); i += sizeof(T)) {
      for (size_t a = i, b = i + sizeof(T) - 1; a < b; ++a, --b) std::swap(bytes[a], bytes[b]);
    }
  }
}
}  // namespace binary_detail

class BinaryWriter {
 public:
  template <binary_detail::Scalar T>
  BinaryWriter& put(T value) {
    return put_array(std::span<const T>(&value, 1));
  }
  template <binary_detail::Scalar T>
  BinaryWriter& put_array(std::span<const T> values) {
    const size_t at = out_.size();
    out_.append(reinterpret_cast<const char*>(values.data()), values.size_bytes());
    binary_detail::to_little_endian<T>({reinterpret_cast<uint8_t*>(out_.data() + at), values.size_bytes()});
    return *this;
  }
  template <binary_detail::Scalar T>
  BinaryWriter& put_array(const std::vector<T>& values) {
    return put_array(std::span<const T>(values));
  }
  BinaryWriter& put_bytes(std::string_view bytes) {
    out_.append(bytes);
    return *this;
  }
  BinaryWriter& put_string(std::string_view s);  // u32 length, then the bytes

  size_t size() const { return out_.size(); }
  const std::string& bytes() const { return out_; }
  std::string take() { return std::move(out_); }

 private:
  std::string out_;
};

class BinaryReader {
 public:
  // `data` must outlive the reader; `name` (a file name) starts every error.
  BinaryReader(std::string_view data, std::string name) : data_(data), name_(std::move(name)) {}

  template <binary_detail::Scalar T>
  T get(std::string_view what) {
    T v;
    get_array(std::span<T>(&v, 1), what);
    return v;
  }
  template <binary_detail::Scalar T>
  void get_array(std::span<T> into, std::string_view what) {
    need(into.size_bytes(), what);
    std::memcpy(into.data(), data_.data() + pos_, into.size_bytes());
    binary_detail::to_little_endian<T>({reinterpret_cast<uint8_t*>(into.data()), into.size_bytes()});
    pos_ += into.size_bytes();
  }
  // `count` elements; checked against the remaining bytes before allocating.
  template <binary_detail::Scalar T>
  std::vector<T> get_vector(uint64_t count, std::string_view what) {
    if (count > remaining() / sizeof(T)) too_many(count, sizeof(T), what);
    std::vector<T> v(count);
    get_array(std::span<T>(v), what);
    return v;
  }
  std::string_view get_bytes(uint64_t size, std::string_view what);
  std::string get_string(std::string_view what);  // u32 length, then the bytes
  // "NAME: not a DESCRIPTION (bad magic at byte offset 0)" unless the next bytes are `magic`.
  void expect_magic(std::string_view magic, std::string_view description);
  // "NAME: K unexpected bytes after WHAT at byte offset N" unless all is read.
  void expect_end(std::string_view what) const;
  // Throws BinaryError "NAME: truncated: ..." unless `size` bytes remain.
  void need(uint64_t size, std::string_view what) const;

  [[noreturn]] void fail(const std::string& problem) const;  // "NAME: problem"
  [[noreturn]] void too_many(uint64_t count, size_t element_size, std::string_view what) const;
  size_t offset() const { return pos_; }
  size_t remaining() const { return data_.size() - pos_; }
  void seek(size_t offset);  // within the data, else fails
  const std::string& name() const { return name_; }

 private:
  std::string_view data_;
  std::string name_;
  size_t pos_ = 0;
};

}  // namespace common
