#include "dataset.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/binary.h"
#include "engine/graph.h"

namespace runner {
namespace fs = std::filesystem;

namespace {
constexpr std::string_view kMagic = "PNDSET01";
}  // namespace

void write_dataset(const fs::path& path, const Dataset& data) {
  common::BinaryWriter w;
  w.put_bytes(kMagic);
  w.put(data.width).put(data.height).put(uint64_t(data.frames.size()));
  const size_t pixels = size_t(data.width) * data.height;
  for (const DatasetFrame& f : data.frames) {
    if (f.depth_mm.size() != pixels) throw std::logic_error("dataset frame of the wrong size");
    w.put(f.episode).put(f.step);
    for (float v : {f.k_H, f.d_H_m, f.delta_alpha_H_rad, f.a0, f.a1}) w.put(v);
    w.put_array(f.depth_mm);
  }
  write_file_atomic(path, w.take());
}

Dataset read_dataset(const fs::path& path) {
  const std::string s = read_file(path);
  common::BinaryReader r(s, path.string());
  r.expect_magic(kMagic, "a pernav dataset (magic PNDSET01)");
  Dataset d;
  d.width = r.get<uint32_t>("width");
  d.height = r.get<uint32_t>("height");
  const uint64_t count = r.get<uint64_t>("frame count");
  if (d.width == 0 || d.height == 0 || d.width > 4096 || d.height > 4096) {
    r.fail("frame size " + std::to_string(d.width) + "x" + std::to_string(d.height) + " at byte offset 8 is not in [1, 4096]^2");
  }
  const size_t pixels = size_t(d.width) * d.height;
  const size_t frame_bytes = 2 * sizeof(uint32_t) + 5 * sizeof(float) + pixels * 2;
  if (count > r.remaining() / frame_bytes) r.too_many(count, frame_bytes, "frames");
  d.frames.resize(count);
  for (DatasetFrame& f : d.frames) {
    f.episode = r.get<uint32_t>("episode");
    f.step = r.get<uint32_t>("step");
    for (float* v : {&f.k_H, &f.d_H_m, &f.delta_alpha_H_rad, &f.a0, &f.a1}) *v = r.get<float>("frame value");
    f.depth_mm = r.get_vector<uint16_t>(pixels, "depth");
  }
  r.expect_end("the last frame");
  return d;
}

std::vector<uint16_t> depth_to_mm(const std::vector<float>& depth_m) {
  std::vector<uint16_t> mm(depth_m.size());
  for (size_t i = 0; i < depth_m.size(); ++i) {
    mm[i] = uint16_t(std::lround(std::clamp(depth_m[i], 0.0f, 65.0f) * 1000.0f));
  }
  return mm;
}

std::vector<float> mm_to_depth(const std::vector<uint16_t>& depth_mm) {
  std::vector<float> m(depth_mm.size());
  for (size_t i = 0; i < depth_mm.size(); ++i) m[i] = float(depth_mm[i]) * 0.001f;
  return m;
}

}  // namespace runner
