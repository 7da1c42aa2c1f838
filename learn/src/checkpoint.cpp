#include "learn/checkpoint.h"

#include <cstring>
#include <fstream>
#include <type_traits>

#include "common/hash.h"

namespace learn {

namespace {
constexpr char kMagic[8] = {'P', 'N', 'L', 'E', 'A', 'R', 'N', '1'};
enum : uint8_t { kF32 = 1, kF64 = 2, kU64 = 3, kBytes = 4 };

const char* type_name(uint8_t t) {
  switch (t) {
    case kF32:
      return "f32 matrix";
    case kF64:
      return "f64 matrix";
    case kU64:
      return "u64 array";
    case kBytes:
      return "bytes";
  }
  return "unknown";
}

template <class T>
void append(std::string& out, const T& v) {
  static_assert(std::is_trivially_copyable_v<T>);
  out.append(reinterpret_cast<const char*>(&v), sizeof v);
}

// An RNG record is its four 64-bit state words, little-endian.
static_assert(sizeof(common::Rng::State) == 32, "an RNG state is 32 bytes");

template <class S>
constexpr uint8_t type_of() {
  return std::is_same_v<S, float> ? kF32 : kF64;
}
}  // namespace

CheckpointWriter::CheckpointWriter(std::string kind) : kind_(std::move(kind)) {}

namespace {
void append_header(std::string& out, const std::string& name, uint8_t type, uint64_t rows,
                   uint64_t cols) {
  append(out, uint32_t(name.size()));
  out += name;
  append(out, type);
  append(out, rows);
  append(out, cols);
}
}  // namespace

template <class S>
void CheckpointWriter::put(const std::string& name, const Mat<S>& m) {
  append_header(records_, name, type_of<S>(), uint64_t(m.rows()), uint64_t(m.cols()));
  records_.append(reinterpret_cast<const char*>(m.data()), sizeof(S) * size_t(m.size()));
  ++count_;
}

void CheckpointWriter::put_u64(const std::string& name, std::span<const uint64_t> values) {
  append_header(records_, name, kU64, values.size(), 1);
  records_.append(reinterpret_cast<const char*>(values.data()), values.size_bytes());
  ++count_;
}

void CheckpointWriter::put_bytes(const std::string& name, std::span<const uint8_t> bytes) {
  append_header(records_, name, kBytes, 1, bytes.size());
  records_.append(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  ++count_;
}

void CheckpointWriter::put_rng(const std::string& name, const common::Rng& rng) {
  const common::Rng::State state = rng.state();
  uint8_t raw[sizeof state];
  std::memcpy(raw, state.data(), sizeof raw);
  put_bytes(name, raw);
}

void CheckpointWriter::put_params(const std::string& prefix, const ParamList<float>& params) {
  for (const Param<float>* p : params) put(prefix + "." + p->name, p->value);
}

std::string CheckpointWriter::bytes() const {
  std::string out(kMagic, sizeof kMagic);
  append(out, kCheckpointVersion);
  append(out, uint32_t(kind_.size()));
  out += kind_;
  append(out, count_);
  out += records_;
  append(out, common::xxh64(out.data(), out.size(), 0));
  return out;
}

void CheckpointWriter::write(const std::filesystem::path& path) const {
  const std::string data = bytes();
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw CheckpointError(tmp.string() + ": cannot open for writing");
    f.write(data.data(), std::streamsize(data.size()));
    f.flush();
    if (!f) throw CheckpointError(tmp.string() + ": write failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw CheckpointError(path.string() + ": cannot rename from " + tmp.string() + ": " + ec.message());
}

// ---------------------------------------------------------------- reader
void CheckpointReader::fail(const std::string& what) const {
  throw CheckpointError(path_.string() + ": " + what);
}

CheckpointReader::CheckpointReader(const std::filesystem::path& path, std::string_view expected_kind)
    : path_(path) {
  {
    std::ifstream f(path, std::ios::binary);
    if (!f) fail("cannot open checkpoint");
    data_.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  size_t pos = 0;
  auto need = [&](size_t n, const char* what) {
    if (data_.size() < 8 || pos + n > data_.size() - 8)
      fail(std::string("truncated: ") + what + " at byte offset " + std::to_string(pos) +
           " runs past the end (file has " + std::to_string(data_.size()) + " bytes)");
  };
  auto read = [&](auto& v, const char* what) {
    need(sizeof v, what);
    std::memcpy(&v, data_.data() + pos, sizeof v);
    pos += sizeof v;
  };
  if (data_.size() < sizeof kMagic || std::memcmp(data_.data(), kMagic, sizeof kMagic) != 0)
    fail("not a pernav learn checkpoint (bad magic at byte offset 0)");
  pos = sizeof kMagic;
  uint32_t version = 0, kind_len = 0;
  read(version, "version");
  if (version != kCheckpointVersion)
    fail("unsupported format version " + std::to_string(version) + " at byte offset 8 (this build reads " +
         std::to_string(kCheckpointVersion) + ")");
  // The checksum covers everything, so verify it before trusting any length.
  if (data_.size() < pos + 8) fail("truncated: no checksum");
  uint64_t stored = 0;
  std::memcpy(&stored, data_.data() + data_.size() - 8, 8);
  const uint64_t actual = common::xxh64(data_.data(), data_.size() - 8, 0);
  if (stored != actual)
    fail("checksum mismatch (stored " + common::to_hex(stored) + ", computed " + common::to_hex(actual) +
         "): the file is truncated or corrupt");
  read(kind_len, "kind length");
  need(kind_len, "kind");
  const std::string kind = data_.substr(pos, kind_len);
  pos += kind_len;
  if (kind != expected_kind)
    fail("checkpoint holds a '" + kind + "', expected a '" + std::string(expected_kind) + "'");
  uint64_t count = 0;
  read(count, "record count");
  for (uint64_t k = 0; k < count; ++k) {
    const size_t at = pos;
    uint32_t name_len = 0;
    read(name_len, "record name length");
    need(name_len, "record name");
    std::string name = data_.substr(pos, name_len);
    pos += name_len;
    Record r{};
    read(r.type, "record type");
    read(r.rows, "record rows");
    read(r.cols, "record cols");
    size_t elem = 0;
    switch (r.type) {
      case kF32:
        elem = 4;
        break;
      case kF64:
      case kU64:
        elem = 8;
        break;
      case kBytes:
        elem = 1;
        break;
      default:
        fail("record '" + name + "' at byte offset " + std::to_string(at) + " has unknown type " +
             std::to_string(r.type));
    }
    if (r.rows > (uint64_t(1) << 40) || r.cols > (uint64_t(1) << 40)) fail("record '" + name + "': absurd shape");
    const size_t size = size_t(r.rows * r.cols) * elem;
    need(size, "record data");
    r.offset = pos;
    pos += size;
    if (!records_.emplace(name, r).second)
      fail("duplicate record '" + name + "' at byte offset " + std::to_string(at));
  }
  if (pos != data_.size() - 8)
    fail(std::to_string(data_.size() - 8 - pos) + " unexpected bytes after the last record at byte offset " +
         std::to_string(pos));
}

const CheckpointReader::Record& CheckpointReader::find(const std::string& name, uint8_t type) const {
  auto it = records_.find(name);
  if (it == records_.end()) fail("missing record '" + name + "'");
  if (it->second.type != type)
    fail("record '" + name + "' is a " + type_name(it->second.type) + ", expected a " + type_name(type));
  return it->second;
}

template <class S>
void CheckpointReader::get(const std::string& name, Mat<S>& into) const {
  const Record& r = find(name, type_of<S>());
  if (r.rows != uint64_t(into.rows()) || r.cols != uint64_t(into.cols()))
    fail("record '" + name + "' has shape " + std::to_string(r.rows) + "x" + std::to_string(r.cols) +
         ", expected " + std::to_string(into.rows()) + "x" + std::to_string(into.cols()));
  std::memcpy(into.data(), data_.data() + r.offset, sizeof(S) * size_t(into.size()));
}

std::vector<uint64_t> CheckpointReader::get_u64(const std::string& name) const {
  const Record& r = find(name, kU64);
  std::vector<uint64_t> out(r.rows);
  std::memcpy(out.data(), data_.data() + r.offset, 8 * out.size());
  return out;
}

std::vector<uint8_t> CheckpointReader::get_bytes(const std::string& name) const {
  const Record& r = find(name, kBytes);
  std::vector<uint8_t> out(r.cols);
  std::memcpy(out.data(), data_.data() + r.offset, out.size());
  return out;
}

void CheckpointReader::get_rng(const std::string& name, common::Rng& rng) const {
  const std::vector<uint8_t> raw = get_bytes(name);
  common::Rng::State state;
  if (raw.size() != sizeof state)
    fail("record '" + name + "' has " + std::to_string(raw.size()) + " bytes, an RNG state has 32");
  std::memcpy(state.data(), raw.data(), raw.size());
  rng = common::Rng::from_state(state);
}

void CheckpointReader::get_params(const std::string& prefix, const ParamList<float>& params) const {
  for (Param<float>* p : params) get(prefix + "." + p->name, p->value);
}

template void CheckpointWriter::put<float>(const std::string&, const Mat<float>&);
template void CheckpointWriter::put<double>(const std::string&, const Mat<double>&);
template void CheckpointReader::get<float>(const std::string&, Mat<float>&) const;
template void CheckpointReader::get<double>(const std::string&, Mat<double>&) const;

}  // namespace learn
