// The PNG writer (libspng) keeps every pixel: a picture decodes to exactly
// the RGB bytes it was made of, as the earlier uncompressed writer's did
// (scripts/png-pixels-equal.py compares whole run folders of both).
#include <gtest/gtest.h>
#include <spng.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "images.h"

namespace {

std::vector<uint8_t> decode_rgb(const std::string& png, uint32_t& width, uint32_t& height) {
  std::unique_ptr<spng_ctx, void (*)(spng_ctx*)> ctx(spng_ctx_new(0), spng_ctx_free);
  EXPECT_EQ(spng_set_png_buffer(ctx.get(), png.data(), png.size()), 0);
  spng_ihdr ihdr{};
  EXPECT_EQ(spng_get_ihdr(ctx.get(), &ihdr), 0);
  EXPECT_EQ(ihdr.bit_depth, 8);
  EXPECT_EQ(ihdr.color_type, SPNG_COLOR_TYPE_TRUECOLOR);
  width = ihdr.width, height = ihdr.height;
  size_t size = 0;
  EXPECT_EQ(spng_decoded_image_size(ctx.get(), SPNG_FMT_RGB8, &size), 0);
  std::vector<uint8_t> rgb(size);
  EXPECT_EQ(spng_decode_image(ctx.get(), rgb.data(), rgb.size(), SPNG_FMT_RGB8, 0), 0);
  return rgb;
}

TEST(RunnerPng, DecodesToTheSamePixels) {
  // A depth mosaic (smooth ramps, dropped magenta pixels, white gaps) and
  // one pixel: what the stages write, and the smallest picture.
  std::vector<std::vector<float>> frames(3, std::vector<float>(64 * 48));
  for (size_t f = 0; f < frames.size(); ++f) {
    for (size_t i = 0; i < frames[f].size(); ++i) frames[f][i] = (i * 7 + f * 13) % 17 == 0 ? 0.0f : float(i % 61) * 0.1f;
  }
  runner::RgbImage one(1, 1);
  one.set(0, 0, 1, 2, 3);
  for (const runner::RgbImage& img : {runner::depth_mosaic(frames, 64, 48, 6.0f, 2), one}) {
    uint32_t w = 0, h = 0;
    const std::vector<uint8_t> rgb = decode_rgb(runner::encode_png(img), w, h);
    EXPECT_EQ(int(w), img.width);
    EXPECT_EQ(int(h), img.height);
    EXPECT_EQ(rgb, img.rgb);
  }
}

}  // namespace
