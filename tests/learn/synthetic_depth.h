// Synthetic depth frames for the VAE tests: a pinhole camera 0.45 m above a
// floor, looking along +x, sees random boxes (footprint and height) and a
// back wall. Ray-box intersection in 2D per column, then per row the first
// surface whose height covers the ray, else the floor, else the 6 m range.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "common/rng.h"
#include "learn/nn.h"

namespace learn_test {

struct Box {
  float x0, y0, x1, y1, height_m;
};

inline std::vector<Box> random_scene(common::Rng& rng) {
  std::vector<Box> boxes;
  const int n = 1 + int(rng.below(4));
  for (int k = 0; k < n; ++k) {
    const float cx = float(rng.uniform(1.0, 5.5)), cy = float(rng.uniform(-2.5, 2.5));
    const float hx = float(rng.uniform(0.2, 0.7)), hy = float(rng.uniform(0.2, 0.9));
    boxes.push_back({cx - hx, cy - hy, cx + hx, cy + hy, float(rng.uniform(0.3, 1.8))});
  }
  if (rng.bernoulli(0.7)) {  // a back wall across the view
    const float wx = float(rng.uniform(3.0, 7.0));
    boxes.push_back({wx, -10.0f, wx + 0.2f, 10.0f, 2.5f});
  }
  return boxes;
}

// Returns width*height normalized depths (depth / 6 m), row-major, top row first.
inline std::vector<float> render(const std::vector<Box>& boxes, int width = 128, int height = 80) {
  const float range_m = 6.0f, camera_z = 0.45f;
  const float tan_h = std::tan(87.0f * 3.14159265f / 360.0f);
  const float tan_v = tan_h * float(height) / float(width);
  std::vector<float> out(size_t(width) * size_t(height));
  struct Hit {
    float depth, top;
  };
  for (int u = 0; u < width; ++u) {
    const float dir_y = ((float(u) + 0.5f) / float(width) * 2.0f - 1.0f) * tan_h;  // per unit of depth
    std::vector<Hit> hits;
    for (const Box& b : boxes) {
      // Slab test on the ray (d, d * dir_y), d = depth along the optical axis.
      float t0 = 0.0f, t1 = std::numeric_limits<float>::infinity();
      t0 = std::max(t0, b.x0);
      t1 = std::min(t1, b.x1);
      if (std::abs(dir_y) < 1e-9f) {
        if (0.0f < b.y0 || 0.0f > b.y1) continue;
      } else {
        float a = b.y0 / dir_y, c = b.y1 / dir_y;
        if (a > c) std::swap(a, c);
        t0 = std::max(t0, a);
        t1 = std::min(t1, c);
      }
      if (t0 <= t1) hits.push_back({t0, b.height_m});
    }
    std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.depth < b.depth; });
    for (int v = 0; v < height; ++v) {
      const float slope = (1.0f - (float(v) + 0.5f) / float(height) * 2.0f) * tan_v;  // up is positive
      float depth = slope < 0 ? camera_z / -slope : std::numeric_limits<float>::infinity();
      for (const Hit& h : hits) {
        if (h.depth >= depth) break;
        const float z = camera_z + h.depth * slope;
        if (z >= 0.0f && z <= h.top) {
          depth = h.depth;
          break;
        }
      }
      out[size_t(v) * size_t(width) + size_t(u)] = std::min(depth, range_m) / range_m;
    }
  }
  return out;
}

inline learn::MatF random_frames(int count, common::Rng& rng, int width = 128, int height = 80) {
  learn::MatF frames(width * height, count);
  for (int k = 0; k < count; ++k) {
    const std::vector<float> f = render(random_scene(rng), width, height);
    std::copy(f.begin(), f.end(), frames.col(k).data());
  }
  return frames;
}

}  // namespace learn_test
