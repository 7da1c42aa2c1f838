// On which side the robot passed a person or a fixed point (an obstacle), and
// how close it came: the passing preference a person recognises in a path.
// After Mavrogiannis and Knepper's topological view of social navigation: the
// angle swept by the vector from the other agent to the robot over the
// episode (its winding angle) says on which side they passed.
#pragma once

#include "metrics/social.h"

namespace metrics {

// The person (or point) on the robot's left or right while it passed, or not
// passed: it swept less than kPassedWinding_rad (the robot stopped short, or
// kept so far away that the person never moved across its view).
enum class PassingSide { left, right, not_passed };
const char* to_string(PassingSide side);

// A quarter turn: a robot passing 1 m beside a person sweeps 113 degrees from
// 1.5 m before to 1.5 m after them (2 atan 1.5), one 2 m beside them only 74;
// one that drives at a person and stops short sweeps none. Below this the
// episode says nothing about a side.
inline constexpr double kPassedWinding_rad = 1.5707963267948966;

struct Passing {
  // The signed angle swept by (robot - other) from the first sample to the
  // last, the sum of each step's increment wrapped to (-pi, pi]; counter-
  // clockwise is positive, which puts the other on the robot's left. A loop
  // round the person adds 2 pi.
  double winding_rad = 0.0;
  PassingSide side = PassingSide::not_passed;
  double closest_m = 0.0;    // smallest centre-to-centre distance
  double closest_t_s = 0.0;  // when it occurred (the first time, on ties)
};

// The winding of the robot round the human of the episode. Samples where the
// human is absent are skipped; throws std::invalid_argument if the episode
// has no human at all or fewer than two samples with one.
Passing passing_of_person(const EpisodeRecord& e);
// The same round a fixed point (an obstacle's centre); throws
// std::invalid_argument with fewer than two robot samples.
Passing passing_of_point(const EpisodeRecord& e, double x_m, double y_m);

}  // namespace metrics
