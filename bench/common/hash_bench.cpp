// Throughput of the hashes every artifact goes through: XXH64 (observation
// and golden hashes), SHA-256 (artifact keys) and the MCAP CRC-32, with
// zlib's crc32 beside ours on the same bytes. Prints the median of 15 runs.
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <vector>

#include "common/hash.h"
#include "common/rng.h"
#include "logs/mcap.h"

namespace {

double median_gbps(size_t bytes_per_run, const std::function<uint64_t()>& run) {
  std::vector<double> gbps;
  volatile uint64_t sink = 0;
  for (int i = 0; i < 15; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    sink = sink + run();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    gbps.push_back(double(bytes_per_run) / s / 1e9);
  }
  std::sort(gbps.begin(), gbps.end());
  return gbps[gbps.size() / 2];
}

}  // namespace

int main() {
  common::Rng rng(1, "hash_bench");
  std::vector<uint8_t> data(4 << 20);
  for (auto& b : data) b = uint8_t(rng.next_u64());
  const size_t frame = 128 * 80 * 4;  // one float depth observation
  const size_t n_frames = data.size() / frame;
  std::printf("%-34s %10s\n", "hash (4 MiB of random bytes)", "GB/s");
  std::printf("%-34s %10.2f\n", "xxh64, 40 KiB observations", median_gbps(n_frames * frame, [&] {
                uint64_t h = 0;
                for (size_t i = 0; i < n_frames; ++i) h ^= common::xxh64(data.data() + i * frame, frame, i);
                return h;
              }));
  std::printf("%-34s %10.2f\n", "xxh64, 16-byte keys", median_gbps(data.size(), [&] {
                uint64_t h = 0;
                for (size_t i = 0; i + 16 <= data.size(); i += 16) h ^= common::xxh64(data.data() + i, 16, 0);
                return h;
              }));
  std::printf("%-34s %10.2f\n", "sha256, one 4 MiB update", median_gbps(data.size(), [&] {
                return uint64_t(common::Sha256().update(data.data(), data.size()).digest()[0]);
              }));
  std::printf("%-34s %10.2f\n", "sha256, 64-byte messages", median_gbps(data.size() / 16, [&] {
                uint64_t h = 0;
                for (size_t i = 0; i + 64 <= data.size() / 16; i += 64) h ^= common::Sha256().update(data.data() + i, 64).digest()[0];
                return h;
              }));
  std::printf("%-34s %10.2f\n", "crc32, logs (ours)", median_gbps(data.size(), [&] {
                return uint64_t(logs::crc32(data));
              }));
  std::printf("%-34s %10.2f\n", "crc32, zlib", median_gbps(data.size(), [&] {
                return uint64_t(::crc32(0, data.data(), uInt(data.size())));
              }));
  const bool same = logs::crc32(data) == uint32_t(::crc32(0, data.data(), uInt(data.size())));
  std::printf("crc32 ours == zlib: %s\n", same ? "yes" : "NO");
  return same ? 0 : 1;
}
