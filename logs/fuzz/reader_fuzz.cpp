// libFuzzer entry for the MCAP reader: any input must either read or end in
// logs::McapError; anything else (crash, other exception, sanitizer report,
// timeout, out-of-memory) is a finding.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "logs/mcap.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const logs::Reader reader(std::vector<uint8_t>(data, data + size), "fuzz-input");
  logs::ReadOptions options;
  options.max_chunk_uncompressed_bytes = 64u << 20;
  options.max_total_uncompressed_bytes = 256u << 20;
  for (const auto mode : {logs::ReadMode::streamed, logs::ReadMode::indexed, logs::ReadMode::recover}) {
    try {
      (void)reader.read(mode, options);
    } catch (const logs::McapError&) {
    }
  }
  try {
    (void)reader.records(false);
  } catch (const logs::McapError&) {
  }
  return 0;
}
