#include <stdexcept>
#include <string>

#include "raycast/raycast.h"

namespace raycast {

void apply_dropout(std::span<float> frame_m, double rate, common::Rng& rng) {
  if (!(rate >= 0.0 && rate <= 1.0))
    throw std::invalid_argument("apply_dropout: rate must be in [0, 1], is " +
                                std::to_string(rate));
  // One draw per pixel whatever the rate, so the stream's position after a
  // frame does not depend on the frame's content.
  for (float& d : frame_m)
    if (rng.bernoulli(rate)) d = 0.0f;
}

std::vector<float> with_dropout(std::span<const float> clean_m, double rate, common::Rng& rng) {
  std::vector<float> noisy(clean_m.begin(), clean_m.end());
  apply_dropout(noisy, rate, rng);
  return noisy;
}

}  // namespace raycast
