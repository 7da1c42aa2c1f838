#include "dataset.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "engine/graph.h"

namespace runner {
namespace fs = std::filesystem;

namespace {
constexpr char kMagic[8] = {'P', 'N', 'D', 'S', 'E', 'T', '0', '1'};

template <class T>
void put(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}
}  // namespace

void write_dataset(const fs::path& path, const Dataset& data) {
  std::string s(kMagic, 8);
  put(s, data.width);
  put(s, data.height);
  put(s, uint64_t(data.frames.size()));
  const size_t pixels = size_t(data.width) * data.height;
  for (const DatasetFrame& f : data.frames) {
    if (f.depth_mm.size() != pixels) throw std::logic_error("dataset frame of the wrong size");
    put(s, f.episode);
    put(s, f.step);
    for (float v : {f.k_H, f.d_H_m, f.delta_alpha_H_rad, f.a0, f.a1}) put(s, v);
    s.append(reinterpret_cast<const char*>(f.depth_mm.data()), pixels * 2);
  }
  write_file_atomic(path, s);
}

Dataset read_dataset(const fs::path& path) {
  const std::string s = read_file(path);
  size_t pos = 0;
  auto fail = [&](const std::string& what) {
    throw std::runtime_error(path.string() + ": byte " + std::to_string(pos) + ": " + what);
  };
  auto get = [&](auto& v) {
    if (s.size() - pos < sizeof v) fail("truncated");
    std::memcpy(&v, s.data() + pos, sizeof v);
    pos += sizeof v;
  };
  if (s.size() < 8 || std::memcmp(s.data(), kMagic, 8) != 0) fail("not a pernav dataset (magic PNDSET01)");
  pos = 8;
  Dataset d;
  uint64_t count = 0;
  get(d.width);
  get(d.height);
  get(count);
  const size_t pixels = size_t(d.width) * d.height;
  if (d.width == 0 || d.height == 0 || d.width > 4096 || d.height > 4096) fail("bad frame size");
  const size_t frame_bytes = 2 * sizeof(uint32_t) + 5 * sizeof(float) + pixels * 2;
  if (count > (s.size() - pos) / frame_bytes) fail("declares " + std::to_string(count) + " frames, holds fewer");
  d.frames.resize(count);
  for (DatasetFrame& f : d.frames) {
    get(f.episode);
    get(f.step);
    for (float* v : {&f.k_H, &f.d_H_m, &f.delta_alpha_H_rad, &f.a0, &f.a1}) get(*v);
    f.depth_mm.resize(pixels);
    std::memcpy(f.depth_mm.data(), s.data() + pos, pixels * 2);
    pos += pixels * 2;
  }
  if (pos != s.size()) fail("trailing bytes after the last frame");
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
