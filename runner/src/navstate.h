// The controller's state (paper Sec. III-C): S-VAE = (l_t, d_G, delta-alpha_G,
// k_H, d_H, delta-alpha_H); VAE-NG drops d_G; human detection off (VAE-HU at
// evaluation) reads as "not seen". Distances are divided by the 6 m depth
// range and angles by pi, so every input is of order one; the "not seen"
// d_H of -1 m becomes -1/6.
#pragma once

#include <string>
#include <vector>

#include "learn/vae.h"
#include "rollout.h"

namespace runner {

struct StateSpec {
  bool goal_distance = true;    // false: VAE-NG
  bool human_detection = true;  // false: VAE-HU at evaluation
  float range_m = 6.0f;
  int latent = 32;
  int dim() const { return latent + (goal_distance ? 5 : 4); }
};

// Encodes the clean depth frame with the VAE's mean and appends the rest.
std::vector<float> make_state(const Observation& obs, learn::BetaVae& vae, const StateSpec& spec);

}  // namespace runner
