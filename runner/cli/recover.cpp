// runner recover LOG --out FIXED: what the MCAP reader's recover mode finds
// in an unfinished log (a job killed while writing leaves `episodes.mcap.tmp`),
// written as a whole MCAP file that every reader opens.
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "logs/mcap.h"

namespace runner {
namespace fs = std::filesystem;

namespace {

void recover_log(const fs::path& in, const fs::path& out) {
  if (fs::exists(out) && fs::equivalent(in, out)) throw std::runtime_error("--out must not be the input " + in.string());
  const logs::Reader reader(in);
  const logs::ReadResult r = reader.read(logs::ReadMode::recover);
  // Written to OUT.tmp and renamed by close(), as every log is.
  logs::Writer writer(out);
  for (const auto& [id, schema] : r.schemas) writer.write(schema);
  for (const auto& [id, channel] : r.channels) writer.write(channel);
  for (const logs::Message& m : r.messages) writer.write(m);
  for (const logs::Attachment& a : r.attachments) writer.write(a);
  for (const logs::Metadata& m : r.metadata) writer.write(m);
  writer.close();
  std::printf("%s: %s; %zu messages on %zu channels from %llu chunks, the valid part ends at byte %llu of %zu\n",
              in.c_str(), r.complete ? "complete (nothing to recover)" : "unfinished", r.messages.size(),
              r.channels.size(), (unsigned long long)r.chunks_read, (unsigned long long)r.valid_end_offset,
              reader.bytes().size());
  for (const std::string& p : r.problems) std::printf("  skipped: %s\n", p.c_str());
  std::printf("wrote %s\n", out.c_str());
}

}  // namespace

void register_recover(CLI::App& app) {
  static std::string log, out;
  CLI::App* cmd = app.add_subcommand(
      "recover", "write what the reader recovers from an unfinished MCAP log (every complete chunk) as a whole file");
  cmd->add_option("log", log, "the unfinished log, e.g. a killed job's episodes.mcap.tmp")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", out, "the recovered log to write")->required();
  cmd->callback([] { recover_log(log, out); });
}

}  // namespace runner
