#include "navstate.h"

#include <numbers>

namespace runner {

std::vector<float> make_state(const Observation& obs, learn::BetaVae& vae, const StateSpec& spec) {
  learn::MatF frame(vae.frame_size(), 1);
  learn::normalize_depth(obs.depth_m, spec.range_m, std::span<float>(frame.data(), size_t(frame.size())));
  const learn::MatF latent = vae.encode(frame);
  std::vector<float> s(latent.data(), latent.data() + latent.size());
  const float pi = float(std::numbers::pi);
  if (spec.goal_distance) s.push_back(float(obs.goal.distance_m) / spec.range_m);
  s.push_back(float(obs.goal.bearing_rad) / pi);
  const bool seen = spec.human_detection && obs.human.k_H == 1;
  s.push_back(seen ? 1.0f : 0.0f);
  s.push_back((seen ? float(obs.human.d_H_m) : -1.0f) / spec.range_m);
  s.push_back(seen ? float(obs.human.delta_alpha_H_rad) / pi : 0.0f);
  return s;
}

}  // namespace runner
