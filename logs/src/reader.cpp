#include <algorithm>
#include <cstring>
#include <fstream>
#include <functional>
#include <set>

#include "internal.h"

namespace logs {

namespace op = detail;

namespace {

constexpr uint64_t kFooterRecord = 1 + 8 + 8 + 8 + 4;

uint64_t get_u64(const uint8_t* p) {
  uint64_t x;
  std::memcpy(&x, p, 8);
  return x;
}

// Where an error is reported: a file offset, plus (inside a chunk) the offset
// in the decompressed records.
struct Place {
  const std::string* file;
  uint64_t chunk_offset = UINT64_MAX;  // set for records inside a chunk

  [[noreturn]] void fail(uint64_t offset, const std::string& what) const {
    if (chunk_offset != UINT64_MAX) {
      throw McapError(*file, chunk_offset, what + " (at offset " + std::to_string(offset) + " inside the chunk's records)");
    }
    throw McapError(*file, offset, what);
  }
};

// Reads the fields of one record's content; every read is checked against
// what the record holds, so a lying length field ends in an error.
class Cursor {
 public:
  Cursor(std::span<const uint8_t> content, uint64_t base, const Place& place, const char* record)
      : d_(content), base_(base), place_(place), record_(record) {}

  uint8_t u8() { return *take(1, "u8"); }
  uint16_t u16() { uint16_t x; std::memcpy(&x, take(2, "u16"), 2); return x; }
  uint32_t u32() { uint32_t x; std::memcpy(&x, take(4, "u32"), 4); return x; }
  uint64_t u64() { uint64_t x; std::memcpy(&x, take(8, "u64"), 8); return x; }
  std::string str(const char* field) {
    const uint32_t n = u32();
    const uint8_t* p = take(n, field);
    return std::string(reinterpret_cast<const char*>(p), n);
  }
  std::span<const uint8_t> bytes(uint64_t n, const char* field) { return {take(n, field), static_cast<size_t>(n)}; }
  std::span<const uint8_t> rest() {
    auto r = d_.subspan(pos_);
    pos_ = d_.size();
    return r;
  }
  Cursor sub(uint64_t n, const char* field) { const uint64_t at = here(); return Cursor(bytes(n, field), at, place_, record_); }
  bool done() const { return pos_ == d_.size(); }
  size_t pos() const { return pos_; }
  uint64_t here() const { return base_ + pos_; }
  [[noreturn]] void fail(const std::string& what) const { place_.fail(here(), std::string(record_) + ": " + what); }

 private:
  const uint8_t* take(uint64_t n, const char* field) {
    if (n > d_.size() - pos_) {
      fail(std::string("field ") + field + " needs " + std::to_string(n) + " bytes, the record has " +
           std::to_string(d_.size() - pos_) + " left");
    }
    const uint8_t* p = d_.data() + pos_;
    pos_ += static_cast<size_t>(n);
    return p;
  }
  std::span<const uint8_t> d_;
  size_t pos_ = 0;
  uint64_t base_;
  const Place& place_;
  const char* record_;
};

StringMap string_map(Cursor& c, const char* field) {
  Cursor m = c.sub(c.u32(), field);
  StringMap out;
  while (!m.done()) {
    std::string k = m.str("map key");
    std::string v = m.str("map value");
    out[std::move(k)] = std::move(v);
  }
  return out;
}

std::map<uint16_t, uint64_t> u16_u64_map(Cursor& c, const char* field) {
  Cursor m = c.sub(c.u32(), field);
  std::map<uint16_t, uint64_t> out;
  while (!m.done()) {
    const uint16_t k = m.u16();
    out[k] = m.u64();
  }
  return out;
}

std::vector<uint8_t> to_vec(std::span<const uint8_t> s) { return {s.begin(), s.end()}; }

Compression parse_compression(const std::string& name, const Place& place, uint64_t at) {
  if (name.empty()) return Compression::none;
  if (name == "zstd") return Compression::zstd;
  if (name == "lz4") return Compression::lz4;
  place.fail(at, "Chunk: unknown compression '" + name + "'");
}

// Parses every record type except Chunk (handled by the walker).
Record parse(uint8_t opcode, Cursor& c) {
  switch (opcode) {
    case op::kHeader: {
      Header h;
      h.profile = c.str("profile");
      h.library = c.str("library");
      return h;
    }
    case op::kFooter: {
      Footer f;
      f.summary_start = c.u64();
      f.summary_offset_start = c.u64();
      f.summary_crc = c.u32();
      return f;
    }
    case op::kSchema: {
      Schema s;
      s.id = c.u16();
      s.name = c.str("name");
      s.encoding = c.str("encoding");
      s.data = to_vec(c.bytes(c.u32(), "data"));
      return s;
    }
    case op::kChannel: {
      Channel ch;
      ch.id = c.u16();
      ch.schema_id = c.u16();
      ch.topic = c.str("topic");
      ch.message_encoding = c.str("message_encoding");
      ch.metadata = string_map(c, "metadata");
      return ch;
    }
    case op::kMessage: {
      Message m;
      m.channel_id = c.u16();
      m.sequence = c.u32();
      m.log_time_ns = c.u64();
      m.publish_time_ns = c.u64();
      m.data = to_vec(c.rest());
      return m;
    }
    case op::kMessageIndex: {
      MessageIndex mi;
      mi.channel_id = c.u16();
      Cursor a = c.sub(c.u32(), "records");
      while (!a.done()) {
        const uint64_t t = a.u64();
        mi.records.emplace_back(t, a.u64());
      }
      return mi;
    }
    case op::kChunkIndex: {
      ChunkIndex ci;
      ci.message_start_time_ns = c.u64();
      ci.message_end_time_ns = c.u64();
      ci.chunk_start_offset = c.u64();
      ci.chunk_length = c.u64();
      ci.message_index_offsets = u16_u64_map(c, "message_index_offsets");
      ci.message_index_length = c.u64();
      ci.compression = c.str("compression");
      ci.compressed_size = c.u64();
      ci.uncompressed_size = c.u64();
      return ci;
    }
    case op::kAttachment: {
      Attachment a;
      a.log_time_ns = c.u64();
      a.create_time_ns = c.u64();
      a.name = c.str("name");
      a.media_type = c.str("media_type");
      a.data = to_vec(c.bytes(c.u64(), "data"));
      (void)c.u32();  // crc: checked by the caller, which knows the record's bytes
      return a;
    }
    case op::kAttachmentIndex: {
      AttachmentIndex ai;
      ai.offset = c.u64();
      ai.length = c.u64();
      ai.log_time_ns = c.u64();
      ai.create_time_ns = c.u64();
      ai.data_size = c.u64();
      ai.name = c.str("name");
      ai.media_type = c.str("media_type");
      return ai;
    }
    case op::kStatistics: {
      Statistics s;
      s.message_count = c.u64();
      s.schema_count = c.u16();
      s.channel_count = c.u32();
      s.attachment_count = c.u32();
      s.metadata_count = c.u32();
      s.chunk_count = c.u32();
      s.message_start_time_ns = c.u64();
      s.message_end_time_ns = c.u64();
      s.channel_message_counts = u16_u64_map(c, "channel_message_counts");
      return s;
    }
    case op::kMetadata: {
      Metadata m;
      m.name = c.str("name");
      m.metadata = string_map(c, "metadata");
      return m;
    }
    case op::kMetadataIndex: {
      MetadataIndex mi;
      mi.offset = c.u64();
      mi.length = c.u64();
      mi.name = c.str("name");
      return mi;
    }
    case op::kSummaryOffset: {
      SummaryOffset so;
      so.group_opcode = c.u8();
      so.group_start = c.u64();
      so.group_length = c.u64();
      return so;
    }
    case op::kDataEnd: return DataEnd{c.u32()};
    default: break;
  }
  return UnknownRecord{opcode, 0};
}

const char* record_name(uint8_t opcode) {
  switch (opcode) {
    case op::kHeader: return "Header";
    case op::kFooter: return "Footer";
    case op::kSchema: return "Schema";
    case op::kChannel: return "Channel";
    case op::kMessage: return "Message";
    case op::kChunk: return "Chunk";
    case op::kMessageIndex: return "MessageIndex";
    case op::kChunkIndex: return "ChunkIndex";
    case op::kAttachment: return "Attachment";
    case op::kAttachmentIndex: return "AttachmentIndex";
    case op::kStatistics: return "Statistics";
    case op::kMetadata: return "Metadata";
    case op::kMetadataIndex: return "MetadataIndex";
    case op::kSummaryOffset: return "SummaryOffset";
    case op::kDataEnd: return "DataEnd";
    default: return "record";
  }
}

struct Framed {
  uint8_t opcode;
  uint64_t offset;  // of the opcode byte
  std::span<const uint8_t> content;
};

// One record's frame at `pos` within [0, end), or an error naming the lie.
Framed frame(std::span<const uint8_t> b, uint64_t pos, uint64_t end, const Place& place) {
  if (end - pos < op::kRecordPrefix) {
    place.fail(pos, "truncated record: " + std::to_string(end - pos) + " bytes left, a record needs at least 9");
  }
  const uint8_t opcode = b[pos];
  if (opcode == 0) place.fail(pos, "invalid opcode 0x00");
  const uint64_t len = get_u64(b.data() + pos + 1);
  if (len > end - pos - op::kRecordPrefix) {
    place.fail(pos, std::string(record_name(opcode)) + " record length " + std::to_string(len) + " exceeds the " +
                        std::to_string(end - pos - op::kRecordPrefix) + " bytes that remain");
  }
  return {opcode, pos, b.subspan(pos + op::kRecordPrefix, static_cast<size_t>(len))};
}

Record parse_framed(const Framed& f, const Place& place, bool check_crcs) {
  Cursor c(f.content, f.offset + op::kRecordPrefix, place, record_name(f.opcode));
  Record r = parse(f.opcode, c);
  if (auto* u = std::get_if<UnknownRecord>(&r)) u->length = f.content.size();
  if (f.opcode == op::kAttachment && check_crcs) {
    const size_t crc_at = c.pos() - 4;
    uint32_t stored;
    std::memcpy(&stored, f.content.data() + crc_at, 4);
    if (stored != 0) {
      const uint32_t computed = crc32(f.content.first(crc_at));
      if (computed != stored) place.fail(f.offset, "Attachment CRC mismatch (stored " + std::to_string(stored) +
                                                       ", computed " + std::to_string(computed) + ")");
    }
  }
  return r;
}

// A chunk record: its info and its records, decompressed, checked, parsed.
// What a read may still decompress in total: a small file of forged
// highly-compressed chunks must not add up to unbounded memory.
struct Budget {
  uint64_t per_chunk, left;
};

void read_chunk(const Framed& f, const std::string& file, bool check_crcs, Budget& budget,
                detail::Decompressor& dec, std::vector<uint8_t>& scratch, ChunkInfo& info, std::vector<Record>& out) {
  const Place top{&file};
  Cursor c(f.content, f.offset + op::kRecordPrefix, top, "Chunk");
  info.message_start_time_ns = c.u64();
  info.message_end_time_ns = c.u64();
  const uint64_t size_at = c.here();
  info.uncompressed_size = c.u64();
  if (info.uncompressed_size > budget.per_chunk) {
    top.fail(size_at, "Chunk: declared uncompressed size " + std::to_string(info.uncompressed_size) +
                          " exceeds the reader's limit " + std::to_string(budget.per_chunk));
  }
  if (info.uncompressed_size > budget.left) {
    top.fail(size_at, "Chunk: declared uncompressed size " + std::to_string(info.uncompressed_size) +
                          " exceeds what is left of the reader's total limit (" + std::to_string(budget.left) + " bytes)");
  }
  budget.left -= info.uncompressed_size;
  info.uncompressed_crc = c.u32();
  const uint64_t compression_at = c.here();
  info.compression = c.str("compression");
  const Compression comp = parse_compression(info.compression, top, compression_at);
  const uint64_t n = c.u64();
  info.compressed_size = n;
  const auto compressed = c.bytes(n, "records");
  dec.decompress(comp, compressed, info.uncompressed_size, scratch, file, f.offset);
  if (check_crcs && info.uncompressed_crc != 0) {
    const uint32_t computed = crc32(scratch);
    if (computed != info.uncompressed_crc) {
      top.fail(f.offset, "Chunk CRC mismatch (stored " + std::to_string(info.uncompressed_crc) + ", computed " +
                             std::to_string(computed) + ")");
    }
  }
  const Place inner{&file, f.offset};
  const std::span<const uint8_t> recs(scratch);
  uint64_t pos = 0;
  while (pos < recs.size()) {
    const Framed r = frame(recs, pos, recs.size(), inner);
    Cursor rc(r.content, r.offset + op::kRecordPrefix, inner, record_name(r.opcode));
    if (r.opcode == op::kSchema || r.opcode == op::kChannel || r.opcode == op::kMessage) {
      out.push_back(parse(r.opcode, rc));
    } else {
      out.push_back(UnknownRecord{r.opcode, r.content.size()});  // future / private records: skipped
    }
    pos = r.offset + op::kRecordPrefix + r.content.size();
  }
}

void check_magic(std::span<const uint8_t> b, const std::string& file) {
  if (b.size() < 8 || std::memcmp(b.data(), detail::kMagic, 8) != 0) {
    throw McapError(file, 0, "not an MCAP file: the first 8 bytes are not the MCAP magic");
  }
}

struct WalkOptions {
  bool check_crcs = true;
  bool recover = false;
  uint64_t max_chunk = 1ull << 30;
  uint64_t max_total = 1ull << 34;
};

// Reads the file from the start. `on(record)` sees every record in file order,
// chunk contents after their ChunkInfo. In recover mode a problem in a
// complete record skips it, a broken frame ends the walk; both are reported.
void walk(std::span<const uint8_t> b, const std::string& file, const WalkOptions& o, ReadResult* report,
          const std::function<void(Record&&, uint64_t)>& on_at) {
  check_magic(b, file);
  const Place top{&file};
  detail::Decompressor dec;
  std::vector<uint8_t> scratch;
  std::vector<Record> inner;
  Budget budget{o.max_chunk, o.max_total};
  uint64_t pos = 8;
  bool first = true;
  for (;;) {
    if (pos == b.size()) {
      if (!o.recover) top.fail(pos, "file ends without a Footer record");
      report->complete = false;
      report->problems.push_back(file + ": byte " + std::to_string(pos) + ": file ends without a Footer record");
      return;
    }
    Framed f;
    try {
      f = frame(b, pos, b.size(), top);
      if (first && f.opcode != op::kHeader) top.fail(pos, "the first record is not a Header");
    } catch (const McapError& e) {
      if (!o.recover) throw;
      report->complete = false;
      report->problems.push_back(e.what());
      return;
    }
    first = false;
    const uint64_t next = pos + op::kRecordPrefix + f.content.size();
    auto on = [&](Record&& r) { on_at(std::move(r), pos); };
    try {
      if (f.opcode == op::kChunk) {
        ChunkInfo info;
        inner.clear();
        read_chunk(f, file, o.check_crcs, budget, dec, scratch, info, inner);
        on(std::move(info));
        for (auto& r : inner) on(std::move(r));
        if (report) ++report->chunks_read;
      } else {
        Record r = parse_framed(f, top, o.check_crcs);
        if (auto* de = std::get_if<DataEnd>(&r); de && o.check_crcs && de->data_section_crc != 0) {
          const uint32_t computed = crc32(b.first(static_cast<size_t>(pos)));
          if (computed != de->data_section_crc) {
            top.fail(pos, "DataEnd data_section_crc mismatch (stored " + std::to_string(de->data_section_crc) +
                              ", computed " + std::to_string(computed) + ")");
          }
        }
        if (auto* ft = std::get_if<Footer>(&r)) {
          if (b.size() - next != 8 || std::memcmp(b.data() + next, detail::kMagic, 8) != 0) {
            top.fail(next, "the Footer is not followed by the closing magic and the end of the file");
          }
          if (f.content.size() != 20) top.fail(pos, "Footer length is " + std::to_string(f.content.size()) + ", not 20");
          if (o.check_crcs && ft->summary_crc != 0) {
            const uint64_t from = ft->summary_start ? ft->summary_start : pos;
            if (from > pos) top.fail(pos, "Footer summary_start " + std::to_string(from) + " lies beyond the footer");
            const uint32_t computed = crc32(b.subspan(static_cast<size_t>(from), static_cast<size_t>(pos + 1 + 8 + 16 - from)));
            if (computed != ft->summary_crc) {
              top.fail(pos, "Footer summary_crc mismatch (stored " + std::to_string(ft->summary_crc) + ", computed " +
                                std::to_string(computed) + ")");
            }
          }
          on(std::move(r));
          if (report) report->valid_end_offset = b.size();
          return;
        }
        on(std::move(r));
      }
    } catch (const McapError& e) {
      if (!o.recover) throw;
      report->problems.push_back(e.what());
      if (f.opcode == op::kChunk) ++report->chunks_skipped;
    }
    pos = next;
    if (report) report->valid_end_offset = pos;
  }
}

// Builds a ReadResult from records in file order.
class Collector {
 public:
  Collector(const ReadOptions& o, ReadResult& r, const std::string& file, bool lenient)
      : o_(o), r_(r), file_(file), lenient_(lenient), topics_(o.topics.begin(), o.topics.end()) {}

  uint64_t at = 0;  // offset reported for problems: the record's (or its chunk's)

  void add(Record&& rec) {
    if (auto* s = std::get_if<Schema>(&rec)) {
      if (s->id == 0) return;  // invalid, ignored as the spec says
      auto [it, inserted] = r_.schemas.emplace(s->id, *s);
      if (!inserted && (it->second.name != s->name || it->second.encoding != s->encoding || it->second.data != s->data))
        problem("schema id " + std::to_string(s->id) + " is defined twice with different content");
    } else if (auto* c = std::get_if<Channel>(&rec)) {
      auto [it, inserted] = r_.channels.emplace(c->id, *c);
      if (!inserted && (it->second.topic != c->topic || it->second.schema_id != c->schema_id ||
                        it->second.message_encoding != c->message_encoding || it->second.metadata != c->metadata))
        problem("channel id " + std::to_string(c->id) + " is defined twice with different content");
    } else if (auto* m = std::get_if<Message>(&rec)) {
      auto it = r_.channels.find(m->channel_id);
      if (it == r_.channels.end()) {
        problem("message on channel id " + std::to_string(m->channel_id) + " before any Channel record defines it");
        return;
      }
      if (!topics_.empty() && !topics_.count(it->second.topic)) return;
      if (m->log_time_ns < o_.start_time_ns || m->log_time_ns > o_.end_time_ns) return;
      r_.messages.push_back(std::move(*m));
    } else if (auto* a = std::get_if<Attachment>(&rec)) {
      r_.attachments.push_back(std::move(*a));
    } else if (auto* md = std::get_if<Metadata>(&rec)) {
      r_.metadata.push_back(std::move(*md));
    } else if (auto* st = std::get_if<Statistics>(&rec)) {
      r_.statistics = std::move(*st);
    }
  }
  void finish() {
    std::stable_sort(r_.messages.begin(), r_.messages.end(),
                     [](const Message& a, const Message& b) { return a.log_time_ns < b.log_time_ns; });
  }

 private:
  void problem(const std::string& what) {
    if (!lenient_) throw McapError(file_, at, what);
    r_.problems.push_back(file_ + ": byte " + std::to_string(at) + ": " + what);
  }
  const ReadOptions& o_;
  ReadResult& r_;
  const std::string& file_;
  bool lenient_;
  std::set<std::string> topics_;
};

ReadResult read_indexed(std::span<const uint8_t> b, const std::string& file, const ReadOptions& o) {
  check_magic(b, file);
  const Place top{&file};
  if (b.size() < 8 + op::kRecordPrefix + kFooterRecord + 8) top.fail(0, "file too short for a Header, a Footer and the magic");
  if (std::memcmp(b.data() + b.size() - 8, detail::kMagic, 8) != 0) {
    top.fail(b.size() - 8, "the file does not end with the MCAP magic (unfinished file: use recover mode)");
  }
  const uint64_t footer_at = b.size() - 8 - kFooterRecord;
  const Framed ff = frame(b, footer_at, b.size() - 8, top);
  if (ff.opcode != op::kFooter || ff.content.size() != 20) top.fail(footer_at, "no Footer record before the closing magic");
  const Footer footer = std::get<Footer>(parse_framed(ff, top, false));
  if (b[8] != op::kHeader) top.fail(8, "the first record is not a Header");
  if (footer.summary_start == 0) top.fail(footer_at, "the file has no summary section (read it streamed)");
  if (footer.summary_start < 8 + op::kRecordPrefix || footer.summary_start > footer_at) {
    top.fail(footer_at, "Footer summary_start " + std::to_string(footer.summary_start) + " is outside the file's data");
  }
  if (o.check_crcs && footer.summary_crc != 0) {
    const uint32_t computed = crc32(b.subspan(footer.summary_start, footer_at + 1 + 8 + 16 - footer.summary_start));
    if (computed != footer.summary_crc) {
      top.fail(footer_at, "Footer summary_crc mismatch (stored " + std::to_string(footer.summary_crc) + ", computed " +
                              std::to_string(computed) + ")");
    }
  }
  ReadResult result;
  Collector col(o, result, file, false);
  std::vector<ChunkIndex> chunks;
  std::vector<AttachmentIndex> attachments;
  std::vector<MetadataIndex> metadata;
  for (uint64_t pos = footer.summary_start; pos < footer_at;) {
    const Framed f = frame(b, pos, footer_at, top);
    Record r = parse_framed(f, top, o.check_crcs);
    if (auto* ci = std::get_if<ChunkIndex>(&r)) chunks.push_back(*ci);
    else if (auto* ai = std::get_if<AttachmentIndex>(&r)) attachments.push_back(*ai);
    else if (auto* mi = std::get_if<MetadataIndex>(&r)) metadata.push_back(*mi);
    else if (std::holds_alternative<Message>(r) || std::holds_alternative<Footer>(r) || std::holds_alternative<DataEnd>(r))
      top.fail(pos, std::string(record_name(f.opcode)) + " record in the summary section");
    else {
      col.at = pos;
      col.add(std::move(r));
    }
    pos = f.offset + op::kRecordPrefix + f.content.size();
  }
  if (chunks.empty() && !(result.statistics && result.statistics->message_count == 0)) {
    top.fail(footer.summary_start, "the summary has no ChunkIndex records: the file is not indexed (read it streamed)");
  }
  // A record the index points at must be exactly where and what it says.
  auto at = [&](uint64_t offset, uint64_t length, uint8_t opcode, const char* what) {
    if (offset < 8 || offset > footer.summary_start || length > footer.summary_start - offset || length < op::kRecordPrefix) {
      top.fail(offset, std::string(what) + " index points outside the data section");
    }
    const Framed f = frame(b, offset, offset + length, top);
    if (f.opcode != opcode || op::kRecordPrefix + f.content.size() != length) {
      top.fail(offset, std::string(what) + " index does not point at a " + record_name(opcode) + " record of its length");
    }
    return f;
  };
  std::set<uint16_t> wanted;
  for (const auto& [id, ch] : result.channels)
    if (o.topics.empty() || std::find(o.topics.begin(), o.topics.end(), ch.topic) != o.topics.end()) wanted.insert(id);
  std::stable_sort(chunks.begin(), chunks.end(),
                   [](const ChunkIndex& a, const ChunkIndex& c) { return a.chunk_start_offset < c.chunk_start_offset; });
  detail::Decompressor dec;
  std::vector<uint8_t> scratch;
  std::vector<Record> inner;
  Budget budget{o.max_chunk_uncompressed_bytes, o.max_total_uncompressed_bytes};
  for (const auto& ci : chunks) {
    if (ci.message_end_time_ns < o.start_time_ns || ci.message_start_time_ns > o.end_time_ns) continue;
    // Skip a chunk only when its index names channels the summary knows and none is wanted.
    if (!o.topics.empty() && !ci.message_index_offsets.empty() &&
        std::none_of(ci.message_index_offsets.begin(), ci.message_index_offsets.end(), [&](const auto& kv) {
          return wanted.count(kv.first) != 0 || result.channels.count(kv.first) == 0;
        }))
      continue;
    const Framed f = at(ci.chunk_start_offset, ci.chunk_length, op::kChunk, "ChunkIndex");
    ChunkInfo info;
    inner.clear();
    read_chunk(f, file, o.check_crcs, budget, dec, scratch, info, inner);
    col.at = ci.chunk_start_offset;
    for (auto& r : inner) col.add(std::move(r));
    ++result.chunks_read;
  }
  for (const auto& ai : attachments) {
    Record r = parse_framed(at(ai.offset, ai.length, op::kAttachment, "AttachmentIndex"), top, o.check_crcs);
    col.add(std::move(r));
  }
  for (const auto& mi : metadata) {
    Record r = parse_framed(at(mi.offset, mi.length, op::kMetadata, "MetadataIndex"), top, o.check_crcs);
    col.add(std::move(r));
  }
  col.finish();
  result.valid_end_offset = b.size();
  return result;
}

}  // namespace

Reader::Reader(const std::filesystem::path& path) : name_(path.string()) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw McapError(name_, 0, "not a regular file (or missing)");
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw McapError(name_, 0, "cannot determine the file size: " + ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw McapError(name_, 0, "cannot open the file");
  bytes_.resize(static_cast<size_t>(size));
  if (!in.read(reinterpret_cast<char*>(bytes_.data()), static_cast<std::streamsize>(size))) {
    throw McapError(name_, 0, "cannot read the file");
  }
}

Reader::Reader(std::vector<uint8_t> bytes, std::string name) : bytes_(std::move(bytes)), name_(std::move(name)) {}

std::vector<Record> Reader::records(bool check_crcs) const {
  std::vector<Record> out;
  WalkOptions o;
  o.check_crcs = check_crcs;
  walk(bytes_, name_, o, nullptr, [&](Record&& r, uint64_t) { out.push_back(std::move(r)); });
  return out;
}

ReadResult Reader::read(ReadMode mode, const ReadOptions& options) const {
  if (mode == ReadMode::indexed) return read_indexed(bytes_, name_, options);
  ReadResult result;
  WalkOptions o;
  o.check_crcs = options.check_crcs;
  o.recover = mode == ReadMode::recover;
  o.max_chunk = options.max_chunk_uncompressed_bytes;
  o.max_total = options.max_total_uncompressed_bytes;
  Collector col(options, result, name_, o.recover);
  walk(bytes_, name_, o, &result, [&](Record&& r, uint64_t offset) {
    col.at = offset;
    col.add(std::move(r));
  });
  col.finish();
  return result;
}

}  // namespace logs
