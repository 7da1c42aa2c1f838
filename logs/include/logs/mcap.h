// MCAP writer and reader (spec: ../shared/mcap-conformance/SPEC.md).
//
// The writer produces chunked (zstd / lz4 frame / uncompressed) files with
// message indexes, a summary (repeated schemas and channels, statistics,
// chunk / attachment / metadata indexes), summary offsets and every CRC; each
// feature can be switched off, which the conformance variants need. A file is
// written to `<path>.tmp` and renamed on close(); every chunk is flushed to
// the OS when it closes, so a process that dies leaves a temp file whose
// complete chunks ReadMode::recover returns.
//
// The reader never trusts a length: every malformed input ends in McapError
// naming the file and the byte offset, never in a crash, a hang or an
// allocation larger than the input can justify.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace logs {

// Malformed input or a failed write. `offset()` is the byte offset in the file
// where the problem was found (for records inside a chunk: the chunk's offset;
// the message also names the offset inside the decompressed records).
class McapError : public std::runtime_error {
 public:
  McapError(const std::string& file, uint64_t offset, const std::string& what);
  const std::string& file() const { return file_; }
  uint64_t offset() const { return offset_; }

 private:
  std::string file_;
  uint64_t offset_;
};

enum class Compression { none, zstd, lz4 };
std::string_view compression_name(Compression c);  // "", "zstd", "lz4"

using StringMap = std::map<std::string, std::string>;  // sorted: deterministic bytes

// ---- Records (names and fields as in the spec; times are nanoseconds) ----
struct Header { std::string profile, library; };
struct Footer { uint64_t summary_start = 0, summary_offset_start = 0; uint32_t summary_crc = 0; };
struct Schema { uint16_t id = 0; std::string name, encoding; std::vector<uint8_t> data; };
struct Channel {
  uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  StringMap metadata;
};
struct Message {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time_ns = 0, publish_time_ns = 0;
  std::vector<uint8_t> data;
};
struct ChunkInfo {  // a Chunk record without its records (they are returned inlined)
  uint64_t message_start_time_ns = 0, message_end_time_ns = 0, uncompressed_size = 0;
  uint32_t uncompressed_crc = 0;
  std::string compression;
  uint64_t compressed_size = 0;
};
struct MessageIndex { uint16_t channel_id = 0; std::vector<std::pair<uint64_t, uint64_t>> records; };
struct ChunkIndex {
  uint64_t message_start_time_ns = 0, message_end_time_ns = 0, chunk_start_offset = 0, chunk_length = 0;
  std::map<uint16_t, uint64_t> message_index_offsets;
  uint64_t message_index_length = 0;
  std::string compression;
  uint64_t compressed_size = 0, uncompressed_size = 0;
};
struct Attachment {
  uint64_t log_time_ns = 0, create_time_ns = 0;
  std::string name, media_type;
  std::vector<uint8_t> data;
};
struct AttachmentIndex {
  uint64_t offset = 0, length = 0, log_time_ns = 0, create_time_ns = 0, data_size = 0;
  std::string name, media_type;
};
struct Statistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  uint64_t message_start_time_ns = 0, message_end_time_ns = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
};
struct Metadata { std::string name; StringMap metadata; };
struct MetadataIndex { uint64_t offset = 0, length = 0; std::string name; };
struct SummaryOffset { uint8_t group_opcode = 0; uint64_t group_start = 0, group_length = 0; };
struct DataEnd { uint32_t data_section_crc = 0; };
struct UnknownRecord { uint8_t opcode = 0; uint64_t length = 0; };  // private / future records, skipped

using Record = std::variant<Header, Footer, Schema, Channel, Message, ChunkInfo, MessageIndex, ChunkIndex,
                            Attachment, AttachmentIndex, Statistics, Metadata, MetadataIndex,
                            SummaryOffset, DataEnd, UnknownRecord>;

// ---- Writer ----
struct WriterOptions {
  std::string profile;
  std::string library = "pernav-logs";
  Compression compression = Compression::zstd;
  int compression_level = 1;  // zstd level (fast) or lz4 frame level (0 = fast)
  // A chunk closes once its uncompressed records reach this size; 0 puts the
  // whole file in one chunk (the conformance files are written that way).
  uint64_t chunk_size_bytes = 1u << 20;
  bool use_chunks = true;
  bool message_index = true;
  bool statistics = true;
  bool repeated_schemas = true;
  bool repeated_channels = true;
  bool attachment_index = true;
  bool metadata_index = true;
  bool chunk_index = true;
  bool summary_offsets = true;
  bool pad_records = false;  // conformance "pad": 3 extra bytes on every extensible record
  bool compute_crcs = true;  // off writes 0 ("not computed") everywhere
};

class Writer {
 public:
  // Creates `<path>.tmp` (truncating it) and writes the magic and Header.
  explicit Writer(std::filesystem::path path, WriterOptions options = {});
  // Without close() the destructor flushes complete records but does NOT
  // rename: an interrupted run leaves only the temp file, as a crash would.
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Ids are assigned 1, 2, ... Registering the same content twice returns the same id.
  uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view data);
  uint16_t add_channel(uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
                       const StringMap& metadata = {});
  void write_message(uint16_t channel_id, uint64_t log_time_ns, std::span<const uint8_t> data,
                     uint32_t sequence = 0, std::optional<uint64_t> publish_time_ns = std::nullopt);
  void write_message(uint16_t channel_id, uint64_t log_time_ns, std::string_view data, uint32_t sequence = 0);

  // Records with caller-chosen ids (the conformance test writes these).
  void write(const Schema& schema);
  void write(const Channel& channel);
  void write(const Message& message);
  void write(const Attachment& attachment);
  void write(const Metadata& metadata);

  // Closes the open chunk, writes DataEnd, summary and footer, renames the
  // temp file onto the final path. Further writes throw.
  void close();

  const std::filesystem::path& path() const;
  std::filesystem::path temp_path() const;
  uint64_t bytes_written() const;  // including what is still buffered

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---- Reader ----
enum class ReadMode {
  streamed,  // linear scan from the start; needs the whole file to be well formed
  indexed,   // footer -> summary -> chunk indexes; reads only the chunks it needs
  recover,   // linear scan of a file without footer or summary: every complete chunk
};

struct ReadOptions {
  std::vector<std::string> topics;  // empty: all topics
  uint64_t start_time_ns = 0;                // inclusive
  uint64_t end_time_ns = UINT64_MAX;         // inclusive
  bool check_crcs = true;
  // Memory bounds: a chunk declaring more than this uncompressed is refused,
  // and so is a chunk once the chunks read so far declare more than the total.
  uint64_t max_chunk_uncompressed_bytes = 1ull << 30;
  uint64_t max_total_uncompressed_bytes = 1ull << 34;
};

struct ReadResult {
  std::map<uint16_t, Schema> schemas;
  std::map<uint16_t, Channel> channels;
  std::vector<Message> messages;  // in log-time order; ties keep file order
  std::vector<Attachment> attachments;
  std::vector<Metadata> metadata;
  std::optional<Statistics> statistics;
  // Recovery report (also filled by the other modes: they either succeed or throw).
  uint64_t chunks_read = 0;
  uint64_t chunks_skipped = 0;      // complete but corrupt chunks (recover mode only)
  uint64_t valid_end_offset = 0;    // where the last complete record ended
  bool complete = true;             // false: recover mode stopped before a footer
  std::vector<std::string> problems;  // what recover mode skipped or could not read, with offsets
};

class Reader {
 public:
  explicit Reader(const std::filesystem::path& path);  // reads the file into memory
  Reader(std::vector<uint8_t> bytes, std::string name);

  // Every record in file order, chunk contents inlined after their ChunkInfo.
  std::vector<Record> records(bool check_crcs = true) const;
  ReadResult read(ReadMode mode, const ReadOptions& options = {}) const;

  const std::string& name() const { return name_; }
  std::span<const uint8_t> bytes() const { return bytes_; }

 private:
  std::vector<uint8_t> bytes_;
  std::string name_;
};

// CRC-32 (zlib / IEEE), exposed for the tests and the fuzz target.
uint32_t crc32(std::span<const uint8_t> data, uint32_t previous = 0);

}  // namespace logs
