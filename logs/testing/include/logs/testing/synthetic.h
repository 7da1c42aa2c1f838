// Synthetic but realistic episode content for the logs tests and benchmark:
// a depth image of a room (floor, a back wall, a piece of furniture, the
// human) as seen from a robot that moves: smooth surfaces with sharp edges,
// neither noise nor a constant.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "logs/episode.h"

namespace logs_test {

inline logs::episode::DepthFrame depth_frame(int k, uint32_t width = 128, uint32_t height = 80) {
  logs::episode::DepthFrame f;
  f.width = width;
  f.height = height;
  f.depth_mm.resize(size_t(width) * height);
  const double hfov = 87.0 * M_PI / 180.0;
  const double fx = (width / 2.0) / std::tan(hfov / 2);
  const double cam_h = 0.45;
  const double wall_m = 5.0 - 0.02 * k;                  // the robot drives towards the back wall
  const double box_left = 30 + 0.2 * k, box_right = box_left + 28;  // furniture drifts in view
  const double human_u = 90 - 0.5 * k;
  for (uint32_t v = 0; v < height; ++v) {
    for (uint32_t u = 0; u < width; ++u) {
      const double x = (u + 0.5 - width / 2.0) / fx, y = (v + 0.5 - height / 2.0) / fx;
      // Wall slanted by 15 degrees: depth varies smoothly across the image.
      double z = wall_m / (1.0 + 0.27 * x);
      if (y > 0) z = std::min(z, cam_h / y);  // floor
      if (u >= box_left && u < box_right && y > -0.1) z = std::min(z, 2.2 + 0.3 * x);
      if (std::abs(u - human_u) < 6 + 0.1 * std::abs(y) && y > -0.35) z = std::min(z, 1.6 + 0.05 * std::abs(u - human_u));
      const double mm = std::clamp(z, 0.0, 6.0) * 1000.0;
      f.depth_mm[size_t(v) * width + u] = static_cast<uint16_t>(std::lround(mm));
    }
  }
  return f;
}

inline std::vector<logs::episode::Block> room() {
  using logs::episode::Block;
  return {
      Block{"wall_south", "wall", {{0, -0.1}, {6, -0.1}, {6, 0}, {0, 0}}, 2.5},
      Block{"wall_north", "wall", {{0, 5}, {6, 5}, {6, 5.1}, {0, 5.1}}, 2.5},
      Block{"wall_west", "wall", {{-0.1, 0}, {0, 0}, {0, 5}, {-0.1, 5}}, 2.5},
      Block{"wall_east", "wall", {{6, 0}, {6.1, 0}, {6.1, 5}, {6, 5}}, 2.5},
      Block{"couch", "furniture", {{1, 4}, {3, 4}, {3, 4.8}, {1, 4.8}}, 0.8},
      Block{"table", "furniture", {{3.5, 1.5}, {4.5, 1.7}, {4.3, 2.6}, {3.3, 2.4}}, 0.75},
      Block{"armchair", "furniture", {{5, 3}, {5.7, 3.2}, {5.6, 3.9}, {4.9, 3.7}, {4.8, 3.3}}, 0.9},
  };
}

}  // namespace logs_test
