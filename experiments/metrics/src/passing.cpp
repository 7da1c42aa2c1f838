#include "metrics/passing.h"

#include <cmath>
#include <stdexcept>

namespace metrics {

namespace {

constexpr double kPi = 3.14159265358979323846;

double wrapped(double a) {
  while (a > kPi) a -= 2 * kPi;
  while (a <= -kPi) a += 2 * kPi;
  return a;
}

// Accumulates the winding and the closest approach of (robot - other) sample by sample.
struct WindingSum {
  Passing p;
  bool started = false;
  double last_angle = 0.0;
  size_t samples = 0;

  void add(double t_s, double dx_m, double dy_m) {
    const double d = std::hypot(dx_m, dy_m);
    if (!started || d < p.closest_m) {
      p.closest_m = d;
      p.closest_t_s = t_s;
    }
    // At the other's centre the angle is undefined: the sample adds nothing.
    if (d > 0) {
      const double angle = std::atan2(dy_m, dx_m);
      if (started) p.winding_rad += wrapped(angle - last_angle);
      last_angle = angle;
      started = true;
    }
    ++samples;
  }

  Passing result() const {
    Passing out = p;
    out.side = out.winding_rad >= kPassedWinding_rad    ? PassingSide::left
               : out.winding_rad <= -kPassedWinding_rad ? PassingSide::right
                                                        : PassingSide::not_passed;
    return out;
  }
};

}  // namespace

const char* to_string(PassingSide side) {
  switch (side) {
    case PassingSide::left: return "left";
    case PassingSide::right: return "right";
    case PassingSide::not_passed: return "not_passed";
  }
  return "?";
}

Passing passing_of_person(const EpisodeRecord& e) {
  if (!e.human.empty() && e.human.size() != e.robot.size()) {
    throw std::invalid_argument("passing_of_person: " + std::to_string(e.human.size()) + " human samples for " +
                                std::to_string(e.robot.size()) + " robot samples");
  }
  WindingSum w;
  for (size_t i = 0; i < e.human.size(); ++i) {
    if (!e.human[i].present) continue;
    w.add(e.robot[i].t_s, e.robot[i].x_m - e.human[i].x_m, e.robot[i].y_m - e.human[i].y_m);
  }
  if (w.samples < 2) throw std::invalid_argument("passing_of_person: fewer than two samples with a human");
  return w.result();
}

Passing passing_of_point(const EpisodeRecord& e, double x_m, double y_m) {
  if (e.robot.size() < 2) throw std::invalid_argument("passing_of_point: fewer than two robot samples");
  WindingSum w;
  for (const RobotSample& r : e.robot) w.add(r.t_s, r.x_m - x_m, r.y_m - y_m);
  return w.result();
}

}  // namespace metrics
