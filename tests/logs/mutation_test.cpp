// Bounded, deterministic fuzzing that runs with g++ in the ordinary suite:
// valid files we wrote, thousands of seeded mutations (bit flips,
// truncations, length-field overwrites, splices), each fed to every reader
// mode. The only allowed outcomes: the read returns, or it throws McapError.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "common/rng.h"
#include "logs/mcap.h"

namespace fs = std::filesystem;
using namespace logs;

namespace {

std::vector<uint8_t> slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::vector<std::vector<uint8_t>> seeds() {
  const fs::path dir = fs::temp_directory_path() / ("pernav-logs-mutation-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::vector<std::vector<uint8_t>> out;
  int k = 0;
  for (auto c : {Compression::zstd, Compression::lz4, Compression::none})
    for (bool chunked : {true, false}) {
      WriterOptions o;
      o.compression = c;
      o.use_chunks = chunked;
      o.chunk_size_bytes = 160;
      o.pad_records = (k % 2) == 1;
      const fs::path p = dir / ("seed" + std::to_string(k++) + ".mcap");
      Writer w(p, o);
      const uint16_t s = w.add_schema("pernav.T", "jsonschema", R"({"type":"object"})");
      const uint16_t a = w.add_channel(s, "/a", "json", {{"k", "v"}});
      const uint16_t b = w.add_channel(0, "/b", "raw");
      w.write(Metadata{"pernav.run", {{"seed", "1"}}});
      for (int i = 0; i < 24; ++i) {
        w.write_message(i % 3 ? a : b, 500 - uint64_t(i) * 7 % 50, std::string_view(R"({"v":12345})"));
        if (i == 10) w.write(Attachment{3, 4, "m.toml", "text/plain", {1, 2, 3, 4}});
      }
      w.close();
      out.push_back(slurp(p));
    }
  fs::remove_all(dir);
  return out;
}

// Offsets of the top-level record frames of a valid file.
std::vector<size_t> frame_offsets(const std::vector<uint8_t>& b) {
  std::vector<size_t> out;
  size_t pos = 8;
  while (pos + 9 <= b.size() - 8) {
    uint64_t len;
    std::memcpy(&len, b.data() + pos + 1, 8);
    out.push_back(pos);
    pos += 9 + len;
  }
  return out;
}

uint64_t interesting(common::Rng& rng, uint64_t near) {
  switch (rng.below(8)) {
    case 0: return 0;
    case 1: return near + 1;
    case 2: return near - 1;
    case 3: return UINT64_MAX;
    case 4: return UINT64_MAX - rng.below(64);
    case 5: return uint64_t(1) << rng.below(64);
    case 6: return near * 2;
    default: return rng.next_u64();
  }
}

std::vector<uint8_t> mutate(const std::vector<std::vector<uint8_t>>& corpus, common::Rng& rng, std::string& how) {
  std::vector<uint8_t> b = corpus[rng.below(corpus.size())];
  const size_t kinds = rng.below(6);
  if (kinds == 0) {  // bit flips
    const size_t n = 1 + rng.below(4);
    for (size_t i = 0; i < n; ++i) b[rng.below(b.size())] ^= uint8_t(1u << rng.below(8));
    how = "bit flips";
  } else if (kinds == 1) {  // truncation
    b.resize(rng.below(b.size()));
    how = "truncation to " + std::to_string(b.size());
  } else if (kinds == 2) {  // a record's u64 length
    const auto frames = frame_offsets(b);
    const size_t at = frames[rng.below(frames.size())] + 1;
    uint64_t len;
    std::memcpy(&len, b.data() + at, 8);
    len = interesting(rng, len);
    std::memcpy(b.data() + at, &len, 8);
    how = "record length at " + std::to_string(at) + " set to " + std::to_string(len);
  } else if (kinds == 3) {  // an inner u32 / u64 field (string, map and array lengths, sizes, offsets)
    const size_t width = rng.bernoulli(0.5) ? 4 : 8;
    const size_t at = rng.below(b.size() - width);
    uint64_t v = 0;
    std::memcpy(&v, b.data() + at, width);
    v = interesting(rng, v);
    std::memcpy(b.data() + at, &v, width);
    how = "field at " + std::to_string(at) + " overwritten";
  } else if (kinds == 4) {  // splice two files
    const auto& other = corpus[rng.below(corpus.size())];
    const size_t cut = rng.below(b.size()), from = rng.below(other.size());
    b.resize(cut);
    b.insert(b.end(), other.begin() + static_cast<std::ptrdiff_t>(from), other.end());
    how = "splice at " + std::to_string(cut);
  } else {  // duplicate or drop a range
    const size_t at = rng.below(b.size()), n = 1 + rng.below(64);
    const size_t end = std::min(b.size(), at + n);
    if (rng.bernoulli(0.5)) {
      std::vector<uint8_t> range(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(end));
      b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), range.begin(), range.end());
      how = "duplicated range";
    } else {
      b.erase(b.begin() + static_cast<std::ptrdiff_t>(at), b.begin() + static_cast<std::ptrdiff_t>(end));
      how = "dropped range";
    }
  }
  return b;
}

TEST(McapMutation, EveryMutantReadsOrThrowsMcapError) {
  const auto corpus = seeds();
  for (const auto& s : corpus) {
    const Reader r(s, "seed");
    ASSERT_NO_THROW(r.read(ReadMode::streamed));
  }
  common::Rng rng(20231001, "logs-mutation");
  constexpr int kMutants = 20000;
  int thrown = 0, returned = 0;
  ReadOptions options;
  options.max_chunk_uncompressed_bytes = 64u << 20;
  options.max_total_uncompressed_bytes = 256u << 20;
  for (int i = 0; i < kMutants; ++i) {
    std::string how;
    const Reader r(mutate(corpus, rng, how), "mutant");
    for (const auto mode : {ReadMode::streamed, ReadMode::indexed, ReadMode::recover}) {
      try {
        (void)r.read(mode, options);
        ++returned;
      } catch (const McapError&) {
        ++thrown;
      } catch (const std::exception& e) {
        FAIL() << "mutant " << i << " (" << how << ") mode " << int(mode) << ": " << e.what();
      }
    }
    try {
      (void)r.records();
    } catch (const McapError&) {
    } catch (const std::exception& e) {
      FAIL() << "mutant " << i << " (" << how << ") records(): " << e.what();
    }
  }
  std::printf("mutants: %d, reads returned %d, McapError %d\n", kMutants, returned, thrown);
  EXPECT_GT(thrown, kMutants);  // most mutants must be caught by some mode
  EXPECT_GT(returned, 0);
}

}  // namespace
