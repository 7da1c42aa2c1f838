// Versioned binary checkpoints: parameters, optimizer state, RNG state and
// buffers save and load exactly (bit for bit).
//
// File layout (little endian):
//   magic "PNLEARN1" (8 bytes) | u32 format version | u32 kind length | kind
//   | u64 record count | records... | u64 xxh64 of every byte before it
// record: u32 name length | name | u8 type (1 f32, 2 f64, 3 u64, 4 bytes)
//   | u64 rows | u64 cols | rows*cols elements (column-major) or cols bytes.
// A file is written to "<path>.tmp" and renamed, so a reader never sees half
// a checkpoint.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "common/binary.h"
#include "common/rng.h"
#include "learn/nn.h"

namespace learn {

inline constexpr uint32_t kCheckpointVersion = 1;

// Every checkpoint problem: the message names the file and what is wrong.
class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class CheckpointWriter {
 public:
  explicit CheckpointWriter(std::string kind);
  template <class S>
  void put(const std::string& name, const Mat<S>& m);
  void put_u64(const std::string& name, std::span<const uint64_t> values);
  void put_bytes(const std::string& name, std::span<const uint8_t> bytes);
  void put_rng(const std::string& name, const common::Rng& rng);
  void put_params(const std::string& prefix, const ParamList<float>& params);
  // Temporary name, then rename; throws CheckpointError naming the file.
  void write(const std::filesystem::path& path) const;
  std::string bytes() const;  // the complete file contents

 private:
  void header(const std::string& name, uint8_t type, uint64_t rows, uint64_t cols);
  std::string kind_;
  common::BinaryWriter records_;
  uint64_t count_ = 0;
};

class CheckpointReader {
 public:
  // Reads and verifies the whole file (magic, version, kind, checksum,
  // record framing). Throws CheckpointError naming the file.
  CheckpointReader(const std::filesystem::path& path, std::string_view expected_kind);
  // The shape of `into` must match the record's; otherwise an error naming
  // the file, the record and both shapes.
  template <class S>
  void get(const std::string& name, Mat<S>& into) const;
  std::vector<uint64_t> get_u64(const std::string& name) const;
  std::vector<uint8_t> get_bytes(const std::string& name) const;
  void get_rng(const std::string& name, common::Rng& rng) const;
  void get_params(const std::string& prefix, const ParamList<float>& params) const;
  bool has(const std::string& name) const { return records_.count(name) != 0; }
  const std::filesystem::path& path() const { return path_; }

 private:
  struct Record {
    uint8_t type;
    uint64_t rows, cols;
    size_t offset;  // of the data, in data_
  };
  void parse(std::string_view expected_kind);
  template <class S>
  void read_at(const Record& r, std::span<S> into) const;
  const Record& find(const std::string& name, uint8_t type) const;
  [[noreturn]] void fail(const std::string& what) const;
  std::filesystem::path path_;
  std::string data_;
  std::map<std::string, Record> records_;
};

}  // namespace learn
