// Writes every conformance variant (../shared/mcap-conformance/*/*.json) with
// the variant's features, reads it back with our streamed reader and compares
// the record list with the expectation. Offsets, lengths and CRCs inside the
// expectations pin the byte layout, so a match means byte-exact output.
#include <gtest/gtest.h>

#include <algorithm>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "logs/mcap.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string num(uint64_t v) { return std::to_string(v); }
json bytes_json(const std::vector<uint8_t>& b) {
  json a = json::array();
  for (uint8_t x : b) a.push_back(num(x));
  return a;
}
std::vector<uint8_t> bytes_of(const json& a) {
  std::vector<uint8_t> out;
  for (const auto& x : a) out.push_back(static_cast<uint8_t>(std::stoul(x.get<std::string>())));
  return out;
}
json string_map(const logs::StringMap& m) {
  json o = json::object();
  for (const auto& [k, v] : m) o[k] = v;
  return o;
}
json u64_map(const std::map<uint16_t, uint64_t>& m) {
  json o = json::object();
  for (const auto& [k, v] : m) o[num(k)] = num(v);
  return o;
}
logs::StringMap string_map_of(const json& o) {
  logs::StringMap m;
  for (auto it = o.begin(); it != o.end(); ++it) m[it.key()] = it.value().get<std::string>();
  return m;
}

// The expectation format: {"type": T, "fields": [[name, value], ...]} sorted by name.
json rec(const char* type, std::vector<std::pair<std::string, json>> fields) {
  std::sort(fields.begin(), fields.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  json f = json::array();
  for (auto& [k, v] : fields) f.push_back(json::array({k, v}));
  return {{"type", type}, {"fields", f}};
}

std::optional<json> to_json(const logs::Record& r) {
  using namespace logs;
  if (auto* x = std::get_if<Header>(&r)) return rec("Header", {{"library", x->library}, {"profile", x->profile}});
  if (auto* x = std::get_if<Footer>(&r))
    return rec("Footer", {{"summary_crc", num(x->summary_crc)}, {"summary_offset_start", num(x->summary_offset_start)},
                          {"summary_start", num(x->summary_start)}});
  if (auto* x = std::get_if<Schema>(&r))
    return rec("Schema", {{"data", bytes_json(x->data)}, {"encoding", x->encoding}, {"id", num(x->id)}, {"name", x->name}});
  if (auto* x = std::get_if<Channel>(&r))
    return rec("Channel", {{"id", num(x->id)}, {"message_encoding", x->message_encoding}, {"metadata", string_map(x->metadata)},
                           {"schema_id", num(x->schema_id)}, {"topic", x->topic}});
  if (auto* x = std::get_if<Message>(&r))
    return rec("Message", {{"channel_id", num(x->channel_id)}, {"data", bytes_json(x->data)}, {"log_time", num(x->log_time_ns)},
                           {"publish_time", num(x->publish_time_ns)}, {"sequence", num(x->sequence)}});
  if (auto* x = std::get_if<ChunkIndex>(&r))
    return rec("ChunkIndex", {{"chunk_length", num(x->chunk_length)}, {"chunk_start_offset", num(x->chunk_start_offset)},
                              {"compressed_size", num(x->compressed_size)}, {"compression", x->compression},
                              {"message_end_time", num(x->message_end_time_ns)},
                              {"message_index_length", num(x->message_index_length)},
                              {"message_index_offsets", u64_map(x->message_index_offsets)},
                              {"message_start_time", num(x->message_start_time_ns)},
                              {"uncompressed_size", num(x->uncompressed_size)}});
  if (auto* x = std::get_if<Attachment>(&r))
    return rec("Attachment", {{"create_time", num(x->create_time_ns)}, {"data", bytes_json(x->data)},
                              {"log_time", num(x->log_time_ns)}, {"media_type", x->media_type}, {"name", x->name}});
  if (auto* x = std::get_if<AttachmentIndex>(&r))
    return rec("AttachmentIndex", {{"create_time", num(x->create_time_ns)}, {"data_size", num(x->data_size)},
                                   {"length", num(x->length)}, {"log_time", num(x->log_time_ns)},
                                   {"media_type", x->media_type}, {"name", x->name}, {"offset", num(x->offset)}});
  if (auto* x = std::get_if<Statistics>(&r))
    return rec("Statistics", {{"attachment_count", num(x->attachment_count)}, {"channel_count", num(x->channel_count)},
                              {"channel_message_counts", u64_map(x->channel_message_counts)},
                              {"chunk_count", num(x->chunk_count)}, {"message_count", num(x->message_count)},
                              {"message_end_time", num(x->message_end_time_ns)},
                              {"message_start_time", num(x->message_start_time_ns)},
                              {"metadata_count", num(x->metadata_count)}, {"schema_count", num(x->schema_count)}});
  if (auto* x = std::get_if<Metadata>(&r)) return rec("Metadata", {{"metadata", string_map(x->metadata)}, {"name", x->name}});
  if (auto* x = std::get_if<MetadataIndex>(&r))
    return rec("MetadataIndex", {{"length", num(x->length)}, {"name", x->name}, {"offset", num(x->offset)}});
  if (auto* x = std::get_if<SummaryOffset>(&r))
    return rec("SummaryOffset", {{"group_length", num(x->group_length)}, {"group_opcode", num(x->group_opcode)},
                                 {"group_start", num(x->group_start)}});
  if (auto* x = std::get_if<DataEnd>(&r)) return rec("DataEnd", {{"data_section_crc", num(x->data_section_crc)}});
  return std::nullopt;  // ChunkInfo, MessageIndex, unknown: left out of the expectations
}

json field(const json& record, const std::string& name) {
  for (const auto& f : record["fields"])
    if (f[0] == name) return f[1];
  throw std::runtime_error("expectation record " + record["type"].get<std::string>() + " has no field " + name);
}
uint64_t u(const json& record, const std::string& name) { return std::stoull(field(record, name).get<std::string>()); }

struct Variant {
  fs::path path;
  std::set<std::string> features;
  json expected;
};

std::vector<Variant> variants() {
  std::vector<Variant> out;
  const fs::path root = fs::path(PERNAV_SHARED_DIR) / "mcap-conformance";
  std::vector<fs::path> files;
  for (const auto& dir : fs::directory_iterator(root))
    if (dir.is_directory())
      for (const auto& f : fs::directory_iterator(dir.path()))
        if (f.path().extension() == ".json") files.push_back(f.path());
  std::sort(files.begin(), files.end());
  for (const auto& p : files) {
    std::ifstream in(p);
    Variant v{p, {}, json::parse(in)};
    for (const auto& f : v.expected["meta"]["variant"]["features"]) v.features.insert(f.get<std::string>());
    out.push_back(std::move(v));
  }
  return out;
}

// Writes the variant's data-section records with its features; returns the file.
fs::path write_variant(const Variant& v, const fs::path& dir) {
  logs::WriterOptions o;
  o.profile = "";
  o.library = "";
  o.compression = logs::Compression::none;
  o.chunk_size_bytes = 0;  // one chunk, as the reference files
  auto has = [&](const char* f) { return v.features.count(f) != 0; };
  o.use_chunks = has("ch");
  o.message_index = has("mx");
  o.statistics = has("st");
  o.repeated_schemas = has("rsh");
  o.repeated_channels = has("rch");
  o.attachment_index = has("ax");
  o.metadata_index = has("mdx");
  o.chunk_index = has("chx");
  o.summary_offsets = has("sum");
  o.pad_records = has("pad");
  const fs::path out = dir / (v.path.stem().string() + ".mcap");
  logs::Writer w(out, o);
  for (const auto& r : v.expected["records"]) {
    const std::string type = r["type"];
    if (type == "DataEnd") break;
    if (type == "Schema") {
      w.write(logs::Schema{static_cast<uint16_t>(u(r, "id")), field(r, "name"), field(r, "encoding"), bytes_of(field(r, "data"))});
    } else if (type == "Channel") {
      w.write(logs::Channel{static_cast<uint16_t>(u(r, "id")), static_cast<uint16_t>(u(r, "schema_id")), field(r, "topic"),
                            field(r, "message_encoding"), string_map_of(field(r, "metadata"))});
    } else if (type == "Message") {
      w.write(logs::Message{static_cast<uint16_t>(u(r, "channel_id")), static_cast<uint32_t>(u(r, "sequence")),
                            u(r, "log_time"), u(r, "publish_time"), bytes_of(field(r, "data"))});
    } else if (type == "Attachment") {
      w.write(logs::Attachment{u(r, "log_time"), u(r, "create_time"), field(r, "name"), field(r, "media_type"),
                               bytes_of(field(r, "data"))});
    } else if (type == "Metadata") {
      w.write(logs::Metadata{field(r, "name"), string_map_of(field(r, "metadata"))});
    }
  }
  w.close();
  return out;
}

TEST(McapConformance, EveryVariantReadsBackToItsExpectation) {
  const auto all = variants();
  ASSERT_EQ(all.size(), 416u) << "the conformance folder should hold 416 expectation files";
  const fs::path dir = fs::temp_directory_path() / ("pernav-logs-conformance-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  size_t passed = 0, pad_passed = 0, pad_total = 0;
  std::vector<std::string> failures;
  for (const auto& v : all) {
    const bool pad = v.features.count("pad") != 0;
    pad_total += pad;
    std::string why;
    try {
      const fs::path file = write_variant(v, dir);
      const logs::Reader reader(file);
      json got = json::array();
      for (const auto& r : reader.records(true))
        if (auto j = to_json(r)) got.push_back(*j);
      if (got != v.expected["records"]) {
        why = "records differ";
        for (size_t i = 0; i < std::max(got.size(), v.expected["records"].size()); ++i) {
          const json a = i < got.size() ? got[i] : json();
          const json b = i < v.expected["records"].size() ? v.expected["records"][i] : json();
          if (a != b) {
            why += " at record " + std::to_string(i) + ": got " + a.dump() + " expected " + b.dump();
            break;
          }
        }
      } else {
        // Our reader gives the same messages in every mode that applies.
        const auto streamed = reader.read(logs::ReadMode::streamed);
        const auto recovered = reader.read(logs::ReadMode::recover);
        if (streamed.messages.size() != recovered.messages.size() || !recovered.complete) why = "recover mode differs";
        if (v.features.count("chx")) {
          const auto indexed = reader.read(logs::ReadMode::indexed);
          if (indexed.messages.size() != streamed.messages.size()) why = "indexed mode found a different message count";
          for (size_t i = 0; why.empty() && i < indexed.messages.size(); ++i)
            if (indexed.messages[i].data != streamed.messages[i].data ||
                indexed.messages[i].log_time_ns != streamed.messages[i].log_time_ns)
              why = "indexed mode message " + std::to_string(i) + " differs";
        }
      }
      fs::remove(file);
    } catch (const std::exception& e) {
      why = e.what();
    }
    if (why.empty()) {
      ++passed;
      pad_passed += pad;
    } else {
      failures.push_back(v.path.filename().string() + ": " + why);
    }
  }
  fs::remove_all(dir);
  std::printf("MCAP conformance: %zu of %zu variants pass (%zu of %zu with pad)\n", passed, all.size(), pad_passed, pad_total);
  for (size_t i = 0; i < std::min<size_t>(failures.size(), 10); ++i) ADD_FAILURE() << failures[i];
  EXPECT_EQ(passed, all.size());
}

}  // namespace
