// Writer and reader: round trips in every compression and mode, filters,
// time order, the temp-file protocol, recovery of an interrupted file and
// the errors malformed input must give.
#include <gtest/gtest.h>

#include <cstring>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "logs/mcap.h"

namespace fs = std::filesystem;
using namespace logs;

namespace {

const fs::path& tmp_dir() {
  // Removed when the test program ends.
  static const struct Dir {
    fs::path path = fs::temp_directory_path() / ("pernav-logs-tests-" + std::to_string(::getpid()));
    Dir() { fs::create_directories(path); }
    ~Dir() {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  } dir;
  return dir.path;
}

fs::path tmp(const std::string& name) { return tmp_dir() / name; }

std::vector<uint8_t> slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::string text(const std::vector<uint8_t>& b) { return {b.begin(), b.end()}; }

// Two topics with interleaved, slightly out-of-order log times.
fs::path write_sample(const std::string& name, WriterOptions o, int n = 200) {
  const fs::path p = tmp(name);
  Writer w(p, o);
  const uint16_t s = w.add_schema("pernav.Test", "jsonschema", R"({"type":"object"})");
  const uint16_t a = w.add_channel(s, "/a", "json");
  const uint16_t b = w.add_channel(s, "/b", "json", {{"unit", "m"}});
  w.write(Metadata{"pernav.run", {{"seed", "7"}, {"run_id", "r1"}}});
  for (int i = 0; i < n; ++i) {
    const uint64_t t = 1000 + uint64_t(i) * 10 + (i % 3 == 1 ? 15 : 0);  // some later than their successor
    const std::string msg = R"({"i":)" + std::to_string(i) + "}";
    w.write_message(i % 2 ? b : a, t, msg, static_cast<uint32_t>(i));
    if (i == n / 2) w.write(Attachment{t, 0, "manifest.toml", "application/toml", {'a', '=', '1'}});
  }
  w.close();
  return p;
}

void expect_sorted(const std::vector<Message>& m) {
  for (size_t i = 1; i < m.size(); ++i) EXPECT_LE(m[i - 1].log_time_ns, m[i].log_time_ns);
}

TEST(McapRoundTrip, EveryCompressionAndModeGivesTheSameMessages) {
  for (auto c : {Compression::zstd, Compression::lz4, Compression::none}) {
    WriterOptions o;
    o.compression = c;
    o.chunk_size_bytes = 512;  // many chunks
    const fs::path p = write_sample("roundtrip_" + std::string(compression_name(c)) + ".mcap", o);
    EXPECT_TRUE(fs::exists(p));
    EXPECT_FALSE(fs::exists(fs::path(p.string() + ".tmp")));
    const Reader r(p);
    const auto s = r.read(ReadMode::streamed);
    const auto x = r.read(ReadMode::indexed);
    const auto v = r.read(ReadMode::recover);
    ASSERT_EQ(s.messages.size(), 200u);
    ASSERT_EQ(x.messages.size(), 200u);
    ASSERT_EQ(v.messages.size(), 200u);
    EXPECT_GT(s.chunks_read, 5u);
    for (size_t i = 0; i < 200; ++i) {
      EXPECT_EQ(s.messages[i].data, x.messages[i].data);
      EXPECT_EQ(s.messages[i].log_time_ns, x.messages[i].log_time_ns);
      EXPECT_EQ(s.messages[i].data, v.messages[i].data);
    }
    expect_sorted(s.messages);
    ASSERT_TRUE(s.statistics.has_value());
    EXPECT_EQ(s.statistics->message_count, 200u);
    EXPECT_EQ(s.statistics->channel_message_counts.at(1), 100u);
    EXPECT_EQ(s.statistics->chunk_count, s.chunks_read);
    ASSERT_EQ(x.attachments.size(), 1u);
    EXPECT_EQ(text(x.attachments[0].data), "a=1");
    ASSERT_EQ(x.metadata.size(), 1u);
    EXPECT_EQ(x.metadata[0].metadata.at("seed"), "7");
    EXPECT_EQ(s.channels.at(2).metadata.at("unit"), "m");
    EXPECT_TRUE(v.complete);
    EXPECT_TRUE(v.problems.empty());
  }
}

TEST(McapRoundTrip, SameInputGivesIdenticalBytes) {
  WriterOptions o;
  o.chunk_size_bytes = 700;
  const auto a = slurp(write_sample("same_a.mcap", o));
  const auto b = slurp(write_sample("same_b.mcap", o));
  EXPECT_EQ(a, b);
}

TEST(McapRead, TopicAndTimeFiltersAgreeAcrossModes) {
  WriterOptions o;
  o.chunk_size_bytes = 300;
  const Reader r(write_sample("filters.mcap", o));
  ReadOptions f;
  f.topics = {"/b"};
  f.start_time_ns = 1500;
  f.end_time_ns = 2000;
  const auto s = r.read(ReadMode::streamed, f);
  const auto x = r.read(ReadMode::indexed, f);
  ASSERT_FALSE(s.messages.empty());
  ASSERT_EQ(s.messages.size(), x.messages.size());
  for (size_t i = 0; i < s.messages.size(); ++i) {
    EXPECT_EQ(s.messages[i].channel_id, 2);
    EXPECT_GE(s.messages[i].log_time_ns, 1500u);
    EXPECT_LE(s.messages[i].log_time_ns, 2000u);
    EXPECT_EQ(s.messages[i].data, x.messages[i].data);
  }
  // Indexed reading skips chunks outside the range.
  const auto all = r.read(ReadMode::indexed);
  EXPECT_LT(x.chunks_read, all.chunks_read);
}

TEST(McapRecover, TempFileOfAnInterruptedWriterGivesItsCompleteChunks) {
  const fs::path p = tmp("interrupted.mcap");
  fs::remove(p);
  uint64_t flushed_messages = 0;
  {
    WriterOptions o;
    o.chunk_size_bytes = 256;
    Writer w(p, o);
    const uint16_t c = w.add_channel(0, "/x", "raw");
    for (int i = 0; i < 102; ++i) w.write_message(c, uint64_t(i), std::string(40, char('a' + i % 26)));
    // No close(): as if the process died. The open chunk is lost.
    flushed_messages = 102;
  }
  EXPECT_FALSE(fs::exists(p));
  const fs::path t = p.string() + ".tmp";
  ASSERT_TRUE(fs::exists(t));
  auto bytes = slurp(t);
  // Cut the last complete record in half as well: a write interrupted mid-record.
  bytes.resize(bytes.size() - 30);
  const Reader r(bytes, t.string());
  EXPECT_THROW(r.read(ReadMode::streamed), McapError);
  EXPECT_THROW(r.read(ReadMode::indexed), McapError);
  const auto res = r.read(ReadMode::recover);
  EXPECT_FALSE(res.complete);
  EXPECT_FALSE(res.problems.empty());
  EXPECT_GT(res.chunks_read, 3u);
  EXPECT_GT(res.messages.size(), 50u);
  EXPECT_LT(res.messages.size(), flushed_messages);
  for (size_t i = 0; i < res.messages.size(); ++i) EXPECT_EQ(res.messages[i].log_time_ns, i);  // a prefix, in order
}

TEST(McapRecover, CorruptChunkIsSkippedAndReported) {
  WriterOptions o;
  o.compression = Compression::none;
  o.chunk_size_bytes = 400;
  const fs::path p = write_sample("corrupt_chunk.mcap", o, 60);
  auto bytes = slurp(p);
  const Reader good(bytes, "good");
  const auto records = good.read(ReadMode::indexed);
  // Flip a byte inside the first message's payload of the second chunk.
  const auto raw = Reader(bytes, "x").records();
  size_t seen = 0;
  std::string needle = R"({"i":)";
  size_t at = 0;
  for (size_t i = 0, hits = 0; i + needle.size() < bytes.size(); ++i)
    if (std::memcmp(bytes.data() + i, needle.data(), needle.size()) == 0 && ++hits == 20) {
      at = i + 2;
      break;
    }
  ASSERT_GT(at, 0u);
  bytes[at] ^= 0x20;
  (void)seen;
  const Reader bad(bytes, "bad.mcap");
  try {
    bad.read(ReadMode::streamed);
    FAIL() << "a flipped byte must fail the chunk CRC";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find("CRC mismatch"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.mcap: byte "), std::string::npos) << e.what();
  }
  const auto rec = bad.read(ReadMode::recover);
  EXPECT_EQ(rec.chunks_skipped, 1u);
  EXPECT_LT(rec.messages.size(), 60u);
  EXPECT_GT(rec.messages.size(), 40u);
  EXPECT_FALSE(rec.problems.empty());
  // With CRC checks off the flipped byte goes through.
  ReadOptions nocrc;
  nocrc.check_crcs = false;
  EXPECT_EQ(bad.read(ReadMode::indexed, nocrc).messages.size(), 60u);
  EXPECT_EQ(records.messages.size(), 60u);
}

// Offsets of every top-level record: (offset, opcode).
std::vector<std::pair<size_t, uint8_t>> frames(const std::vector<uint8_t>& b) {
  std::vector<std::pair<size_t, uint8_t>> out;
  size_t pos = 8;
  while (pos + 9 <= b.size() - 8) {
    uint64_t len;
    std::memcpy(&len, b.data() + pos + 1, 8);
    out.emplace_back(pos, b[pos]);
    pos += 9 + len;
  }
  return out;
}

size_t find_op(const std::vector<uint8_t>& b, uint8_t opcode) {
  for (auto [off, op] : frames(b))
    if (op == opcode) return off;
  ADD_FAILURE() << "no record with opcode " << int(opcode);
  return 0;
}

void expect_error(const std::vector<uint8_t>& b, ReadMode mode, const std::string& words, uint64_t offset) {
  const Reader r(b, "bad.mcap");
  try {
    r.read(mode);
    ADD_FAILURE() << "expected an error containing '" << words << "'";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    EXPECT_EQ(e.offset(), offset) << e.what();
    EXPECT_EQ(e.file(), "bad.mcap");
  }
}

TEST(McapErrors, NameWhatAndWhere) {
  WriterOptions o;
  o.compression = Compression::zstd;
  o.chunk_size_bytes = 400;
  const auto good = slurp(write_sample("errors.mcap", o, 30));

  auto b = good;
  b[1] = 'X';
  expect_error(b, ReadMode::streamed, "not an MCAP file", 0);

  b = std::vector<uint8_t>(good.begin(), good.begin() + 100);
  expect_error(b, ReadMode::indexed, "does not end with the MCAP magic", 92);

  // A record length that runs past the end of the file (and would overflow pos + len).
  const size_t chunk = find_op(good, 0x06);
  b = good;
  const uint64_t huge = UINT64_MAX - 3;
  std::memcpy(b.data() + chunk + 1, &huge, 8);
  expect_error(b, ReadMode::streamed, "exceeds the", chunk);

  // Unknown compression.
  b = good;
  const size_t comp = chunk + 9 + 8 + 8 + 8 + 4;  // the compression field
  b[comp + 4] = 'Z';
  expect_error(b, ReadMode::streamed, "unknown compression 'Zstd'", comp);

  // A declared uncompressed size that the data does not back.
  b = good;
  const uint64_t big = uint64_t(1) << 40;
  std::memcpy(b.data() + chunk + 9 + 16, &big, 8);
  expect_error(b, ReadMode::streamed, "exceeds the reader's limit", chunk + 9 + 16);
  ReadOptions generous;
  generous.max_chunk_uncompressed_bytes = UINT64_MAX;
  generous.max_total_uncompressed_bytes = UINT64_MAX;
  try {
    Reader(b, "bad.mcap").read(ReadMode::streamed, generous);
    ADD_FAILURE() << "expected a size mismatch";
  } catch (const McapError& e) {
    EXPECT_NE(std::string(e.what()).find("the chunk declares"), std::string::npos) << e.what();
    EXPECT_EQ(e.offset(), chunk);
  }

  // The total limit counts what every chunk declares.
  {
    ReadOptions tight;
    tight.max_total_uncompressed_bytes = 500;
    try {
      Reader(good, "bad.mcap").read(ReadMode::streamed, tight);
      ADD_FAILURE() << "expected the total limit to stop the read";
    } catch (const McapError& e) {
      EXPECT_NE(std::string(e.what()).find("total limit"), std::string::npos) << e.what();
    }
  }

  // Bad data-section CRC.
  b = good;
  const size_t data_end = find_op(good, 0x0F);
  b[data_end + 9] ^= 1;
  expect_error(b, ReadMode::streamed, "data_section_crc mismatch", data_end);

  // Bad summary CRC: streamed and indexed both check it.
  b = good;
  b[b.size() - 8 - 1] ^= 1;
  expect_error(b, ReadMode::indexed, "summary_crc mismatch", b.size() - 8 - 29);
  expect_error(b, ReadMode::streamed, "summary_crc mismatch", b.size() - 8 - 29);

  // A string length inside a Channel record larger than the record.
  b = good;
  WriterOptions plain;
  plain.use_chunks = false;
  b = slurp(write_sample("errors_plain.mcap", plain, 5));
  const size_t ch = find_op(b, 0x04);
  const uint32_t long_topic = 1000000;
  std::memcpy(b.data() + ch + 9 + 4, &long_topic, 4);
  expect_error(b, ReadMode::streamed, "field topic needs 1000000 bytes", ch + 9 + 8);
}

TEST(McapWriter, RefusesInconsistentRecords) {
  Writer w(tmp("refuse.mcap"), {});
  EXPECT_THROW(w.write(Schema{0, "x", "y", {}}), McapError);
  EXPECT_THROW(w.add_channel(9, "/t", "json"), McapError);
  EXPECT_THROW(w.write_message(3, 0, std::string_view("x")), McapError);
  const uint16_t s = w.add_schema("a", "b", "c");
  EXPECT_EQ(w.add_schema("a", "b", "c"), s);
  EXPECT_THROW(w.write(Schema{s, "other", "b", {}}), McapError);
  w.close();
  EXPECT_THROW(w.add_channel(0, "/late", "json"), std::logic_error);
}

TEST(McapRead, MissingFileOrDirectoryIsAnError) {
  EXPECT_THROW(Reader(tmp("does-not-exist.mcap")), McapError);
  EXPECT_THROW(Reader(fs::temp_directory_path()), McapError);
  EXPECT_THROW(Reader(std::vector<uint8_t>{}, "empty").read(ReadMode::recover), McapError);
}

TEST(McapCrc, KnownValue) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32({reinterpret_cast<const uint8_t*>(s.data()), s.size()}), 0xCBF43926u);
  // Chained updates equal one pass.
  const auto* p = reinterpret_cast<const uint8_t*>(s.data());
  EXPECT_EQ(crc32({p + 4, 5}, crc32({p, 4})), 0xCBF43926u);
}

TEST(McapCrc, FastPathMatchesBitwiseDefinition) {
  auto bitwise = [](const uint8_t* d, size_t n) {
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; ++i) {
      c ^= d[i];
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? (c >> 1) ^ 0xEDB88320u : c >> 1;
    }
    return ~c;
  };
  std::vector<uint8_t> buf(5000);
  uint64_t x = 88172645463325252ull;
  for (auto& b : buf) {
    x ^= x << 13, x ^= x >> 7, x ^= x << 17;
    b = uint8_t(x);
  }
  for (size_t n : {0, 1, 15, 16, 63, 64, 65, 79, 80, 127, 128, 129, 200, 1000, 4095, 4999})
    for (size_t off : {0, 1, 3})
      EXPECT_EQ(crc32({buf.data() + off, n}), bitwise(buf.data() + off, n)) << n << " at " << off;
  // Chaining across the fast path's block boundary.
  EXPECT_EQ(crc32({buf.data() + 100, 900}, crc32({buf.data(), 100})), bitwise(buf.data(), 1000));
}

}  // namespace
