// Pictures a person looks at: the floor plan with trajectories (SVG, as the
// paper's Fig. 5, our own writer) and depth frames (PNG, by libspng).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "world2d/scene.h"

namespace runner {

struct RgbImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // row-major, 3 bytes a pixel
  RgbImage(int w, int h) : width(w), height(h), rgb(size_t(w) * size_t(h) * 3, 0) {}
  void set(int x, int y, uint8_t r, uint8_t g, uint8_t b);
};

// A PNG file's bytes (8-bit RGB, compressed by libspng; decodes to exactly `image`).
std::string encode_png(const RgbImage& image);

// Depth frames side by side, `columns` per row, 2 px gaps; near is bright,
// far (max_range_m) dark, dropped pixels (0) magenta.
RgbImage depth_mosaic(const std::vector<std::vector<float>>& frames, int width, int height, float max_range_m,
                      int columns);

struct TrajectoryPlot {
  std::vector<world2d::Vec2> robot;  // blue
  std::vector<world2d::Vec2> human;  // red; one point: a static human
  std::vector<bool> human_in_view;   // per robot point: shade the robot's path red where true
  world2d::Vec2 start, goal;
  std::string label;
};

// The floor plan (rooms, walls, furniture with names) with trajectories.
std::string floorplan_svg(const world2d::Scene& scene, const std::vector<TrajectoryPlot>& plots,
                          const std::string& title, const std::vector<world2d::Vec2>& demonstration = {});

}  // namespace runner
