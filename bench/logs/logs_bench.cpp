// MCAP writer throughput: 10,000 depth frames (128 x 80 uint16, the synthetic
// room of tests/logs/synthetic.h) plus robot and human poses, per compression.
// Prints MB/s of input (message payload bytes) and the compression ratio
// (payload bytes / file bytes), median of 3 runs. A benchmark, not a test:
// it never fails on a slow machine.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "logs/testing/synthetic.h"
#include "logs/episode.h"
#include "logs/mcap.h"

namespace fs = std::filesystem;
using namespace logs;

namespace {

constexpr int kFrames = 10000;
constexpr int kDistinct = 240;  // more than a chunk holds, so chunks never see repeated frames
constexpr uint64_t kDt_ns = 100'000'000;

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Result {
  double seconds = 0, cpu = 0;
  uint64_t input_bytes = 0, file_bytes = 0;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// mode "raw": depth as raw 16UC1 bytes; mode "json": the episode topics (RawImage JSON, base64).
Result run(const std::vector<episode::DepthFrame>& frames, WriterOptions o, bool json, const fs::path& path) {
  Result r;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpu_seconds();
  {
    Writer w(path, o);
    const uint16_t tf_schema = w.add_schema("foxglove.FrameTransform", "jsonschema", episode::json_schema("foxglove.FrameTransform"));
    const uint16_t img_schema = w.add_schema("foxglove.RawImage", "jsonschema", episode::json_schema("foxglove.RawImage"));
    const uint16_t depth = json ? w.add_channel(img_schema, "/camera/depth", "json") : w.add_channel(0, "/camera/depth_raw", "raw");
    const uint16_t robot = w.add_channel(tf_schema, "/tf/robot", "json");
    const uint16_t human = w.add_channel(tf_schema, "/tf/human", "json");
    for (int k = 0; k < kFrames; ++k) {
      const uint64_t t = uint64_t(k + 1) * kDt_ns;
      const auto& f = frames[size_t(k % kDistinct)];
      if (json) {
        const std::string m = episode::raw_image_json(t, f);
        w.write_message(depth, t, m);
        r.input_bytes += m.size();
      } else {
        const std::span<const uint8_t> raw(reinterpret_cast<const uint8_t*>(f.depth_mm.data()), f.depth_mm.size() * 2);
        w.write_message(depth, t, raw);
        r.input_bytes += raw.size();
      }
      const std::string a = episode::frame_transform_json(t, "world", "base_link", {0.001 * k, 0.0005 * k, 0.01 * k});
      const std::string b = episode::frame_transform_json(t, "world", "human", {5 - 0.0004 * k, 3, 3.1});
      w.write_message(robot, t, a);
      w.write_message(human, t, b);
      r.input_bytes += a.size() + b.size();
    }
    w.close();
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cpu = cpu_seconds() - c0;
  r.file_bytes = fs::file_size(path);
  return r;
}

}  // namespace

int main() {
  std::vector<episode::DepthFrame> frames;
  for (int k = 0; k < kDistinct; ++k) frames.push_back(logs_test::depth_frame(k));
  const fs::path path = fs::temp_directory_path() / "pernav-logs-bench.mcap";

  struct Case {
    const char* name;
    Compression c;
    int level;
    bool json;
  };
  const Case cases[] = {
      {"zstd-1 raw", Compression::zstd, 1, false}, {"zstd-3 raw", Compression::zstd, 3, false},
      {"lz4 raw", Compression::lz4, 0, false},     {"none raw", Compression::none, 0, false},
      {"zstd-1 json", Compression::zstd, 1, true}, {"lz4 json", Compression::lz4, 0, true},
  };
  std::printf("%d frames 128x80 uint16 + 2 poses each, chunk 1 MiB, median of 3 runs\n", kFrames);
  std::printf("%-12s %10s %10s %8s %12s %12s\n", "case", "input MB", "file MB", "ratio", "wall MB/s", "CPU MB/s");
  for (const Case& c : cases) {
    WriterOptions o;
    o.compression = c.c;
    o.compression_level = c.level;
    std::vector<double> mbps, cpu_mbps;
    Result last;
    for (int rep = 0; rep < 3; ++rep) {
      last = run(frames, o, c.json, path);
      mbps.push_back(last.input_bytes / 1e6 / last.seconds);
      cpu_mbps.push_back(last.input_bytes / 1e6 / last.cpu);
    }
    std::printf("%-12s %10.1f %10.2f %8.2f %12.1f %12.1f\n", c.name, last.input_bytes / 1e6, last.file_bytes / 1e6,
                double(last.input_bytes) / double(last.file_bytes), median(mbps), median(cpu_mbps));
  }
  // Reading back the zstd-1 raw file.
  {
    WriterOptions o;
    run(frames, o, false, path);
    std::vector<double> mbps;
    for (int rep = 0; rep < 3; ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      const Reader r(path);
      const auto res = r.read(ReadMode::indexed);
      uint64_t bytes = 0;
      for (const auto& m : res.messages) bytes += m.data.size();
      mbps.push_back(bytes / 1e6 / std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::printf("indexed read of zstd-1 raw: %.1f MB/s of message payload (median of 3)\n", median(mbps));
  }
  fs::remove(path);
  return 0;
}
