// The perception dataset (paper Sec. III-B "Training Data"): depth frames with
// the human's pose and presence and the robot's action, recorded by episode
// jobs and read by the VAE and predictor stages. A versioned binary file:
// magic "PNDSET01", u32 width, u32 height, u64 count, then per frame
// u32 episode, u32 step, f32 k_H, d_H_m, delta_alpha_H_rad, a0, a1 (the
// normalized action), then width*height u16 depth in millimetres.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace runner {

struct DatasetFrame {
  uint32_t episode = 0, step = 0;
  float k_H = 0, d_H_m = -1, delta_alpha_H_rad = 0;
  float a0 = 0, a1 = 0;
  std::vector<uint16_t> depth_mm;
};

struct Dataset {
  uint32_t width = 128, height = 80;
  std::vector<DatasetFrame> frames;
};

void write_dataset(const std::filesystem::path& path, const Dataset& data);
// Throws common::BinaryError naming the file and byte offset of what is wrong.
Dataset read_dataset(const std::filesystem::path& path);

std::vector<uint16_t> depth_to_mm(const std::vector<float>& depth_m);
std::vector<float> mm_to_depth(const std::vector<uint16_t>& depth_mm);

}  // namespace runner
