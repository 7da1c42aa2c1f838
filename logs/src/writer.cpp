#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>

#include "internal.h"

namespace logs {

using detail::Bytes;
namespace op = detail;

namespace {

struct ChannelIndexEntries {
  uint16_t channel_id;
  std::vector<std::pair<uint64_t, uint64_t>> records;  // (log_time, offset in the chunk)
};

}  // namespace

struct Writer::Impl {
  std::filesystem::path path;
  std::filesystem::path temp;
  WriterOptions opt;
  std::FILE* file = nullptr;
  bool closed = false;

  // Bytes not yet handed to the OS; `file_offset` counts everything written.
  Bytes out;
  uint64_t flushed = 0;
  uint32_t data_crc = 0;  // over every flushed byte of the data section

  // The open chunk.
  Bytes chunk;
  uint64_t chunk_start_ns = 0, chunk_end_ns = 0;
  uint64_t chunk_messages = 0;
  std::vector<ChannelIndexEntries> chunk_index_entries;  // in order of first appearance
  std::vector<uint8_t> compressed;
  detail::Compressor compressor;

  // Summary material.
  std::vector<Schema> schemas;    // in write order
  std::vector<Channel> channels;  // in write order
  std::map<uint16_t, size_t> schema_at, channel_at;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;
  Statistics stats;
  bool any_message = false;

  Impl(std::filesystem::path p, WriterOptions o)
      : path(std::move(p)), opt(std::move(o)),
        compressor(opt.use_chunks ? opt.compression : Compression::none, opt.compression_level) {
    temp = path;
    temp += ".tmp";
  }

  uint64_t offset() const { return flushed + out.size(); }

  [[noreturn]] void fail(const std::string& what) const { throw McapError(temp.string(), offset(), what); }

  void flush_out() {
    if (out.v.empty()) return;
    if (opt.compute_crcs) data_crc = crc32(out.v, data_crc);
    if (std::fwrite(out.v.data(), 1, out.v.size(), file) != out.v.size()) fail(std::string("write failed: ") + std::strerror(errno));
    flushed += out.v.size();
    out.v.clear();
  }

  // Extensible records get the conformance padding; the caller passes the
  // record's fields already serialized.
  static size_t begin(Bytes& b, uint8_t opcode) {
    b.u8(opcode);
    const size_t len_at = b.size();
    b.u64(0);
    return len_at;
  }
  void end(Bytes& b, size_t len_at, bool pad) const {
    if (pad && opt.pad_records) {
      b.u8(0x01);
      b.u8(0xff);
      b.u8(0xff);
    }
    b.put_u64_at(len_at, b.size() - len_at - 8);
  }

  void put_schema(Bytes& b, const Schema& s, bool pad) const {
    const size_t at = begin(b, op::kSchema);
    b.u16(s.id);
    b.str(s.name);
    b.str(s.encoding);
    b.u32(static_cast<uint32_t>(s.data.size()));
    b.raw(s.data.data(), s.data.size());
    end(b, at, pad);
  }
  static void put_map(Bytes& b, const StringMap& m) {
    const size_t at = b.size();
    b.u32(0);
    for (const auto& [k, v] : m) {
      b.str(k);
      b.str(v);
    }
    const uint32_t len = static_cast<uint32_t>(b.size() - at - 4);
    std::memcpy(b.v.data() + at, &len, 4);
  }
  void put_channel(Bytes& b, const Channel& c, bool pad) const {
    const size_t at = begin(b, op::kChannel);
    b.u16(c.id);
    b.u16(c.schema_id);
    b.str(c.topic);
    b.str(c.message_encoding);
    put_map(b, c.metadata);
    end(b, at, pad);
  }

  void check_open() const {
    if (closed) throw std::logic_error("logs::Writer: write after close() on " + path.string());
  }

  void schema(const Schema& s) {
    check_open();
    if (s.id == 0) fail("schema id 0 is reserved");
    if (auto it = schema_at.find(s.id); it != schema_at.end()) {
      const Schema& old = schemas[it->second];
      if (old.name != s.name || old.encoding != s.encoding || old.data != s.data) fail("schema id " + std::to_string(s.id) + " redefined");
      return;
    }
    schema_at[s.id] = schemas.size();
    schemas.push_back(s);
    if (opt.use_chunks) put_schema(chunk, s, false);
    else put_schema(out, s, true);
  }

  void channel(const Channel& c) {
    check_open();
    if (c.schema_id != 0 && !schema_at.count(c.schema_id)) fail("channel " + c.topic + " refers to unknown schema id " + std::to_string(c.schema_id));
    if (auto it = channel_at.find(c.id); it != channel_at.end()) {
      const Channel& old = channels[it->second];
      if (old.schema_id != c.schema_id || old.topic != c.topic || old.message_encoding != c.message_encoding || old.metadata != c.metadata)
        fail("channel id " + std::to_string(c.id) + " redefined");
      return;
    }
    channel_at[c.id] = channels.size();
    channels.push_back(c);
    if (opt.use_chunks) {
      put_channel(chunk, c, false);
      index_entries(c.id);  // a channel added in a chunk gets its (maybe empty) index, as the reference writer does
    } else {
      put_channel(out, c, true);
    }
  }

  ChannelIndexEntries& index_entries(uint16_t channel_id) {
    for (auto& e : chunk_index_entries)
      if (e.channel_id == channel_id) return e;
    chunk_index_entries.push_back({channel_id, {}});
    return chunk_index_entries.back();
  }

  void message(uint16_t channel_id, uint32_t sequence, uint64_t log_time, uint64_t publish_time,
               std::span<const uint8_t> data) {
    check_open();
    if (!channel_at.count(channel_id)) fail("message on unknown channel id " + std::to_string(channel_id));
    Bytes& b = opt.use_chunks ? chunk : out;
    const uint64_t at_in_chunk = b.size();
    b.u8(op::kMessage);
    b.u64(2 + 4 + 8 + 8 + data.size());
    b.u16(channel_id);
    b.u32(sequence);
    b.u64(log_time);
    b.u64(publish_time);
    b.raw(data.data(), data.size());

    if (!any_message || log_time < stats.message_start_time_ns) stats.message_start_time_ns = log_time;
    if (!any_message || log_time > stats.message_end_time_ns) stats.message_end_time_ns = log_time;
    any_message = true;
    ++stats.message_count;
    ++stats.channel_message_counts[channel_id];

    if (opt.use_chunks) {
      if (chunk_messages == 0 || log_time < chunk_start_ns) chunk_start_ns = log_time;
      if (chunk_messages == 0 || log_time > chunk_end_ns) chunk_end_ns = log_time;
      ++chunk_messages;
      if (opt.message_index) index_entries(channel_id).records.emplace_back(log_time, at_in_chunk);
      if (opt.chunk_size_bytes != 0 && chunk.size() >= opt.chunk_size_bytes) close_chunk();
    } else if (out.size() >= (1u << 20)) {
      flush_out();
    }
  }

  void close_chunk() {
    if (chunk.v.empty()) return;
    const uint32_t crc = opt.compute_crcs ? crc32(chunk.v) : 0;
    compressor.compress(chunk.v, compressed);

    ChunkIndex ci;
    ci.message_start_time_ns = chunk_messages ? chunk_start_ns : 0;
    ci.message_end_time_ns = chunk_messages ? chunk_end_ns : 0;
    ci.chunk_start_offset = offset();
    ci.compression = std::string(compression_name(opt.compression));
    ci.compressed_size = compressed.size();
    ci.uncompressed_size = chunk.size();

    const size_t at = begin(out, op::kChunk);
    out.u64(ci.message_start_time_ns);
    out.u64(ci.message_end_time_ns);
    out.u64(ci.uncompressed_size);
    out.u32(crc);
    out.str(ci.compression);
    out.u64(compressed.size());
    out.raw(compressed.data(), compressed.size());
    end(out, at, false);  // a chunk cannot be padded: its records run to the end
    ci.chunk_length = offset() - ci.chunk_start_offset;

    const uint64_t index_start = offset();
    if (opt.message_index) {
      for (const auto& e : chunk_index_entries) {
        ci.message_index_offsets[e.channel_id] = offset();
        const size_t mat = begin(out, op::kMessageIndex);
        out.u16(e.channel_id);
        out.u32(static_cast<uint32_t>(e.records.size() * 16));
        for (const auto& [t, o] : e.records) {
          out.u64(t);
          out.u64(o);
        }
        end(out, mat, true);
      }
    }
    ci.message_index_length = offset() - index_start;
    if (opt.chunk_index) chunk_indexes.push_back(std::move(ci));
    ++stats.chunk_count;

    chunk.v.clear();
    chunk_messages = 0;
    chunk_start_ns = chunk_end_ns = 0;
    chunk_index_entries.clear();
    // A chunk that reached the OS survives the process: recover mode finds it.
    flush_out();
    if (std::fflush(file) != 0) fail(std::string("flush failed: ") + std::strerror(errno));
  }

  void attachment(const Attachment& a) {
    check_open();
    AttachmentIndex ai{offset(), 0, a.log_time_ns, a.create_time_ns, a.data.size(), a.name, a.media_type};
    const size_t at = begin(out, op::kAttachment);
    const size_t crc_from = out.size();
    out.u64(a.log_time_ns);
    out.u64(a.create_time_ns);
    out.str(a.name);
    out.str(a.media_type);
    out.u64(a.data.size());
    out.raw(a.data.data(), a.data.size());
    out.u32(opt.compute_crcs ? crc32(std::span<const uint8_t>(out.v).subspan(crc_from)) : 0);
    end(out, at, true);
    ai.length = offset() - ai.offset;
    ++stats.attachment_count;
    if (opt.attachment_index) attachment_indexes.push_back(std::move(ai));
  }

  void metadata(const Metadata& m) {
    check_open();
    MetadataIndex mi{offset(), 0, m.name};
    const size_t at = begin(out, op::kMetadata);
    out.str(m.name);
    put_map(out, m.metadata);
    end(out, at, true);
    mi.length = offset() - mi.offset;
    ++stats.metadata_count;
    if (opt.metadata_index) metadata_indexes.push_back(std::move(mi));
  }

  void finish() {
    check_open();
    if (opt.use_chunks) close_chunk();
    flush_out();  // data_crc now covers [0, DataEnd)
    out.u8(op::kDataEnd);
    out.u64(4);
    out.u32(opt.compute_crcs ? data_crc : 0);

    const uint64_t summary_start = offset();
    struct Group { uint8_t opcode; uint64_t start, length; };
    std::vector<Group> groups;
    auto group = [&](uint8_t opcode, auto&& write_all) {
      const uint64_t start = offset();
      write_all();
      if (offset() != start) groups.push_back({opcode, start, offset() - start});
    };
    if (opt.repeated_schemas) group(op::kSchema, [&] { for (const auto& s : schemas) put_schema(out, s, true); });
    if (opt.repeated_channels) group(op::kChannel, [&] { for (const auto& c : channels) put_channel(out, c, true); });
    if (opt.statistics) {
      group(op::kStatistics, [&] {
        stats.schema_count = static_cast<uint16_t>(schemas.size());
        stats.channel_count = static_cast<uint32_t>(channels.size());
        const size_t at = begin(out, op::kStatistics);
        out.u64(stats.message_count);
        out.u16(stats.schema_count);
        out.u32(stats.channel_count);
        out.u32(stats.attachment_count);
        out.u32(stats.metadata_count);
        out.u32(stats.chunk_count);
        out.u64(stats.message_start_time_ns);
        out.u64(stats.message_end_time_ns);
        out.u32(static_cast<uint32_t>(stats.channel_message_counts.size() * 10));
        for (const auto& [id, n] : stats.channel_message_counts) {
          out.u16(id);
          out.u64(n);
        }
        end(out, at, true);
      });
    }
    group(op::kMetadataIndex, [&] {
      for (const auto& m : metadata_indexes) {
        const size_t at = begin(out, op::kMetadataIndex);
        out.u64(m.offset);
        out.u64(m.length);
        out.str(m.name);
        end(out, at, true);
      }
    });
    group(op::kAttachmentIndex, [&] {
      for (const auto& a : attachment_indexes) {
        const size_t at = begin(out, op::kAttachmentIndex);
        out.u64(a.offset);
        out.u64(a.length);
        out.u64(a.log_time_ns);
        out.u64(a.create_time_ns);
        out.u64(a.data_size);
        out.str(a.name);
        out.str(a.media_type);
        end(out, at, true);
      }
    });
    group(op::kChunkIndex, [&] {
      for (const auto& c : chunk_indexes) {
        const size_t at = begin(out, op::kChunkIndex);
        out.u64(c.message_start_time_ns);
        out.u64(c.message_end_time_ns);
        out.u64(c.chunk_start_offset);
        out.u64(c.chunk_length);
        out.u32(static_cast<uint32_t>(c.message_index_offsets.size() * 10));
        for (const auto& [id, o] : c.message_index_offsets) {
          out.u16(id);
          out.u64(o);
        }
        out.u64(c.message_index_length);
        out.str(c.compression);
        out.u64(c.compressed_size);
        out.u64(c.uncompressed_size);
        end(out, at, true);
      }
    });
    const bool has_summary = offset() != summary_start;
    uint64_t summary_offset_start = 0;
    if (opt.summary_offsets && !groups.empty()) {
      summary_offset_start = offset();
      for (const auto& g : groups) {
        const size_t at = begin(out, op::kSummaryOffset);
        out.u8(g.opcode);
        out.u64(g.start);
        out.u64(g.length);
        end(out, at, true);
      }
    }
    out.u8(op::kFooter);
    out.u64(8 + 8 + 4);
    out.u64(has_summary ? summary_start : 0);
    out.u64(summary_offset_start);
    uint32_t summary_crc = 0;
    if (opt.compute_crcs) {
      // From summary_start (or the footer when there is no summary) through summary_offset_start.
      const size_t crc_from = static_cast<size_t>(summary_start - flushed);
      summary_crc = crc32(std::span<const uint8_t>(out.v).subspan(crc_from));
    }
    out.u32(summary_crc);
    out.raw(detail::kMagic, 8);
    // Not part of the data CRC any more; write the tail directly.
    if (std::fwrite(out.v.data(), 1, out.v.size(), file) != out.v.size()) fail(std::string("write failed: ") + std::strerror(errno));
    flushed += out.v.size();
    out.v.clear();
    if (std::fflush(file) != 0 || std::fclose(file) != 0) {
      file = nullptr;
      fail(std::string("close failed: ") + std::strerror(errno));
    }
    file = nullptr;
    closed = true;
    std::error_code ec;
    std::filesystem::rename(temp, path, ec);
    if (ec) throw McapError(path.string(), 0, "cannot rename " + temp.string() + ": " + ec.message());
  }
};

Writer::Writer(std::filesystem::path path, WriterOptions options)
    : impl_(std::make_unique<Impl>(std::move(path), std::move(options))) {
  Impl& m = *impl_;
  m.file = std::fopen(m.temp.c_str(), "wb");
  if (!m.file) throw McapError(m.temp.string(), 0, std::string("cannot create: ") + std::strerror(errno));
  m.out.raw(detail::kMagic, 8);
  const size_t at = Impl::begin(m.out, op::kHeader);
  m.out.str(m.opt.profile);
  m.out.str(m.opt.library);
  m.end(m.out, at, true);
  m.flush_out();
  std::fflush(m.file);
}

Writer::~Writer() {
  if (impl_ && impl_->file) {
    // Keep what is complete; the open chunk is lost, as in a crash.
    try {
      impl_->flush_out();
    } catch (...) {
    }
    std::fclose(impl_->file);
  }
}

uint16_t Writer::add_schema(std::string_view name, std::string_view encoding, std::string_view data) {
  for (const auto& s : impl_->schemas)
    if (s.name == name && s.encoding == encoding && std::string_view(reinterpret_cast<const char*>(s.data.data()), s.data.size()) == data)
      return s.id;
  Schema s;
  s.id = static_cast<uint16_t>(impl_->schemas.empty() ? 1 : impl_->schemas.back().id + 1);
  if (s.id == 0) impl_->fail("more than 65535 schemas");
  s.name = name;
  s.encoding = encoding;
  s.data.assign(data.begin(), data.end());
  impl_->schema(s);
  return s.id;
}

uint16_t Writer::add_channel(uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
                             const StringMap& metadata) {
  for (const auto& c : impl_->channels)
    if (c.schema_id == schema_id && c.topic == topic && c.message_encoding == message_encoding && c.metadata == metadata)
      return c.id;
  Channel c;
  c.id = static_cast<uint16_t>(impl_->channels.empty() ? 1 : impl_->channels.back().id + 1);
  if (c.id == 0) impl_->fail("more than 65535 channels");
  c.schema_id = schema_id;
  c.topic = topic;
  c.message_encoding = message_encoding;
  c.metadata = metadata;
  impl_->channel(c);
  return c.id;
}

void Writer::write_message(uint16_t channel_id, uint64_t log_time_ns, std::span<const uint8_t> data, uint32_t sequence,
                           std::optional<uint64_t> publish_time_ns) {
  impl_->message(channel_id, sequence, log_time_ns, publish_time_ns.value_or(log_time_ns), data);
}

void Writer::write_message(uint16_t channel_id, uint64_t log_time_ns, std::string_view data, uint32_t sequence) {
  impl_->message(channel_id, sequence, log_time_ns, log_time_ns,
                 std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(data.data()), data.size()));
}

void Writer::write(const Schema& schema) { impl_->schema(schema); }
void Writer::write(const Channel& channel) { impl_->channel(channel); }
void Writer::write(const Message& m) { impl_->message(m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns, m.data); }
void Writer::write(const Attachment& attachment) { impl_->attachment(attachment); }
void Writer::write(const Metadata& metadata) { impl_->metadata(metadata); }
void Writer::close() { impl_->finish(); }
const std::filesystem::path& Writer::path() const { return impl_->path; }
std::filesystem::path Writer::temp_path() const { return impl_->temp; }
uint64_t Writer::bytes_written() const { return impl_->offset() + impl_->chunk.size(); }

}  // namespace logs
