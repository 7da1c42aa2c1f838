#include "learn/checkpoint.h"

#include <cstring>
#include <fstream>
#include <type_traits>

#include "common/binary.h"
#include "common/hash.h"

namespace learn {

namespace {
constexpr std::string_view kMagic = "PNLEARN1";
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

// An RNG record is its four 64-bit state words, little-endian.
static_assert(sizeof(common::Rng::State) == 32, "an RNG state is 32 bytes");

template <class S>
constexpr uint8_t type_of() {
  return std::is_same_v<S, float> ? kF32 : kF64;
}
}  // namespace

CheckpointWriter::CheckpointWriter(std::string kind) : kind_(std::move(kind)) {}

void CheckpointWriter::header(const std::string& name, uint8_t type, uint64_t rows, uint64_t cols) {
  records_.put_string(name).put(type).put(rows).put(cols);
  ++count_;
}

template <class S>
void CheckpointWriter::put(const std::string& name, const Mat<S>& m) {
  header(name, type_of<S>(), uint64_t(m.rows()), uint64_t(m.cols()));
  records_.put_array(std::span<const S>(m.data(), size_t(m.size())));
}

void CheckpointWriter::put_u64(const std::string& name, std::span<const uint64_t> values) {
  header(name, kU64, values.size(), 1);
  records_.put_array(values);
}

void CheckpointWriter::put_bytes(const std::string& name, std::span<const uint8_t> bytes) {
  header(name, kBytes, 1, bytes.size());
  records_.put_array(bytes);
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
  common::BinaryWriter out;
  out.put_bytes(kMagic).put(kCheckpointVersion).put_string(kind_).put(count_).put_bytes(records_.bytes());
  out.put(common::xxh64(out.bytes().data(), out.size(), 0));
  return out.take();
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
  try {
    parse(expected_kind);
  } catch (const common::BinaryError& e) {
    throw CheckpointError(e.what());
  }
}

void CheckpointReader::parse(std::string_view expected_kind) {
  common::BinaryReader head(data_, path_.string());
  head.expect_magic(kMagic, "a pernav learn checkpoint");
  const uint32_t version = head.get<uint32_t>("version");
  if (version != kCheckpointVersion)
    fail("unsupported format version " + std::to_string(version) + " at byte offset 8 (this build reads " +
         std::to_string(kCheckpointVersion) + ")");
  // The checksum covers everything, so verify it before trusting any length.
  if (head.remaining() < 8) fail("truncated: no checksum");
  const size_t body_size = data_.size() - 8;
  common::BinaryReader tail(data_, path_.string());
  tail.seek(body_size);
  const uint64_t stored = tail.get<uint64_t>("checksum");
  const uint64_t actual = common::xxh64(data_.data(), body_size, 0);
  if (stored != actual)
    fail("checksum mismatch (stored " + common::to_hex(stored) + ", computed " + common::to_hex(actual) +
         "): the file is truncated or corrupt");
  common::BinaryReader in(std::string_view(data_).substr(0, body_size), path_.string());
  in.seek(head.offset());
  const std::string kind = in.get_string("kind");
  if (kind != expected_kind)
    fail("checkpoint holds a '" + kind + "', expected a '" + std::string(expected_kind) + "'");
  const uint64_t count = in.get<uint64_t>("record count");
  for (uint64_t k = 0; k < count; ++k) {
    const size_t at = in.offset();
    const std::string name = in.get_string("record name");
    Record r{};
    r.type = in.get<uint8_t>("record type");
    r.rows = in.get<uint64_t>("record rows");
    r.cols = in.get<uint64_t>("record cols");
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
    if (r.rows > (uint64_t(1) << 40) || r.cols > (uint64_t(1) << 40) || (r.cols != 0 && r.rows > (uint64_t(1) << 40) / r.cols))
      fail("record '" + name + "': absurd shape");
    r.offset = in.offset();
    in.get_bytes(r.rows * r.cols * elem, "record data");  // no overflow: both below 2^40, elem <= 8
    if (!records_.emplace(name, r).second)
      fail("duplicate record '" + name + "' at byte offset " + std::to_string(at));
  }
  in.expect_end("the last record");
}

template <class S>
void CheckpointReader::read_at(const Record& r, std::span<S> into) const {
  common::BinaryReader in(data_, path_.string());
  in.seek(r.offset);
  in.get_array(into, "record data");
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
  read_at(r, std::span<S>(into.data(), size_t(into.size())));
}

std::vector<uint64_t> CheckpointReader::get_u64(const std::string& name) const {
  const Record& r = find(name, kU64);
  std::vector<uint64_t> out(r.rows);
  read_at(r, std::span<uint64_t>(out));
  return out;
}

std::vector<uint8_t> CheckpointReader::get_bytes(const std::string& name) const {
  const Record& r = find(name, kBytes);
  std::vector<uint8_t> out(r.cols);
  read_at(r, std::span<uint8_t>(out));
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
