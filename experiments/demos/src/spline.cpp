// The drawn path (centripetal Catmull-Rom) and the human's timed spline.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "demos/demos.h"
#include "vec.h"

namespace demos {

namespace {

// 5-point Gauss-Legendre on [0, 1]: exact for polynomials to degree 9, and
// |r'| of a cubic is smooth enough that 32 intervals per segment give ~1e-12 m.
constexpr double kGaussX[5] = {0.046910077030668, 0.230765344947158, 0.5, 0.769234655052842,
                               0.953089922969332};
constexpr double kGaussW[5] = {0.118463442528095, 0.239314335249683, 0.284444444444444,
                               0.239314335249683, 0.118463442528095};

}  // namespace

PathSpline PathSpline::through(std::vector<Vec2> points) {
  if (points.size() < 2) {
    throw std::invalid_argument("a path needs at least 2 points, found " + std::to_string(points.size()));
  }
  for (size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(points[i].x) || !std::isfinite(points[i].y)) {
      throw std::invalid_argument("point " + std::to_string(i) + " is not finite");
    }
    if (i > 0 && norm(points[i] - points[i - 1]) < 1e-3) {
      throw std::invalid_argument("points " + std::to_string(i - 1) + " and " + std::to_string(i) +
                                  " are closer than 1 mm");
    }
  }
  PathSpline p;
  p.points_ = std::move(points);
  const auto& P = p.points_;
  const size_t n = P.size();
  // Reflected phantom points make the end tangents point along the first and
  // last chords, as a user drawing a path would expect.
  auto at = [&](long i) -> Vec2 {
    if (i < 0) return 2.0 * P[0] - P[1];
    if (i >= static_cast<long>(n)) return 2.0 * P[n - 1] - P[n - 2];
    return P[static_cast<size_t>(i)];
  };
  for (size_t i = 0; i + 1 < n; ++i) {
    const long k = static_cast<long>(i);
    const Vec2 p0 = at(k - 1), p1 = at(k), p2 = at(k + 1), p3 = at(k + 2);
    const double d0 = std::sqrt(norm(p1 - p0)), d1 = std::sqrt(norm(p2 - p1)), d2 = std::sqrt(norm(p3 - p2));
    // Tangents of the Barry-Goldman pyramid in knot units, scaled to u in [0, 1].
    const Vec2 m1 = d1 * ((1.0 / d0) * (p1 - p0) - (1.0 / (d0 + d1)) * (p2 - p0) + (1.0 / d1) * (p2 - p1));
    const Vec2 m2 = d1 * ((1.0 / d1) * (p2 - p1) - (1.0 / (d1 + d2)) * (p3 - p1) + (1.0 / d2) * (p3 - p2));
    Cubic c;
    c.a = 2.0 * p1 - 2.0 * p2 + m1 + m2;
    c.b = -3.0 * p1 + 3.0 * p2 - 2.0 * m1 - m2;
    c.c = m1;
    c.d = p1;
    p.coeff_.push_back(c);
  }
  // Arc-length tables, and a check that the tangent never vanishes.
  p.knot_s_.assign(1, 0.0);
  p.table_s_.clear();
  for (size_t i = 0; i < p.coeff_.size(); ++i) {
    double s = p.knot_s_.back();
    p.table_s_.push_back(s);
    for (int j = 0; j < kTableIntervals; ++j) {
      const double u0 = static_cast<double>(j) / kTableIntervals, u1 = static_cast<double>(j + 1) / kTableIntervals;
      s += p.interval_length(i, u0, u1);
      p.table_s_.push_back(s);
    }
    p.knot_s_.push_back(s);
    for (int j = 0; j <= 4 * kTableIntervals; ++j) {
      const double u = static_cast<double>(j) / (4 * kTableIntervals);
      if (norm(p.derivative(i, u)) < 1e-6) {
        throw std::invalid_argument("the path stops (zero tangent) between points " + std::to_string(i) +
                                    " and " + std::to_string(i + 1));
      }
    }
  }
  return p;
}

double PathSpline::interval_length(size_t segment, double u0, double u1) const {
  double sum = 0.0;
  for (int g = 0; g < 5; ++g) sum += kGaussW[g] * norm(derivative(segment, u0 + (u1 - u0) * kGaussX[g]));
  return sum * (u1 - u0);
}

Vec2 PathSpline::position(size_t i, double u) const {
  const Cubic& c = coeff_.at(i);
  return ((u * c.a + c.b) * u + c.c) * u + c.d;
}
Vec2 PathSpline::derivative(size_t i, double u) const {
  const Cubic& c = coeff_.at(i);
  return (3.0 * u * c.a + 2.0 * c.b) * u + c.c;
}
Vec2 PathSpline::second_derivative(size_t i, double u) const {
  const Cubic& c = coeff_.at(i);
  return 6.0 * u * c.a + 2.0 * c.b;
}

std::pair<size_t, double> PathSpline::locate(double s_m) const {
  if (coeff_.empty()) throw std::logic_error("PathSpline: empty");
  s_m = std::clamp(s_m, 0.0, length_m());
  // The segment: the last knot at or below s.
  size_t seg = static_cast<size_t>(std::upper_bound(knot_s_.begin(), knot_s_.end(), s_m) - knot_s_.begin());
  seg = seg == 0 ? 0 : seg - 1;
  if (seg >= coeff_.size()) return {coeff_.size() - 1, 1.0};
  const auto first = table_s_.begin() + static_cast<long>(seg) * (kTableIntervals + 1);
  const auto last = first + kTableIntervals + 1;
  long j = static_cast<long>(std::upper_bound(first, last, s_m) - first) - 1;
  j = std::clamp(j, 0L, static_cast<long>(kTableIntervals) - 1);
  const double s0 = *(first + j), s1 = *(first + j + 1);
  const double u0 = static_cast<double>(j) / kTableIntervals, u1 = static_cast<double>(j + 1) / kTableIntervals;
  double u = s1 > s0 ? u0 + (u1 - u0) * (s_m - s0) / (s1 - s0) : u0;
  // Newton on S(u) = s inside the interval; |r'| > 0 makes S strictly increasing.
  for (int it = 0; it < 8; ++it) {
    const double err = s0 + interval_length(seg, u0, u) - s_m;
    const double du = err / norm(derivative(seg, u));
    u = std::clamp(u - du, u0, u1);
    if (std::abs(err) < 1e-12) break;
  }
  return {seg, u};
}

Vec2 PathSpline::position_at(double s_m) const {
  const auto [i, u] = locate(s_m);
  return position(i, u);
}
double PathSpline::heading_at(double s_m) const {
  const auto [i, u] = locate(s_m);
  const Vec2 d = derivative(i, u);
  return std::atan2(d.y, d.x);
}
double PathSpline::curvature_at(double s_m) const {
  const auto [i, u] = locate(s_m);
  const Vec2 d = derivative(i, u), dd = second_derivative(i, u);
  const double n = norm(d);
  return cross(d, dd) / (n * n * n);
}

std::vector<Vec2> PathSpline::sampled(double step_m) const {
  const double L = length_m();
  const int n = std::max(1, static_cast<int>(std::ceil(L / step_m)));
  std::vector<Vec2> out;
  out.reserve(static_cast<size_t>(n) + 1);
  for (int k = 0; k <= n; ++k) out.push_back(position_at(L * k / n));
  return out;
}

// ---- HumanSpline --------------------------------------------------------------

HumanSpline HumanSpline::through(std::vector<TimedPoint> points) {
  if (points.size() < 2) {
    throw std::invalid_argument("a human trajectory needs at least 2 points, found " + std::to_string(points.size()));
  }
  for (size_t i = 0; i < points.size(); ++i) {
    const TimedPoint& p = points[i];
    if (!std::isfinite(p.t_s) || !std::isfinite(p.x) || !std::isfinite(p.y)) {
      throw std::invalid_argument("point " + std::to_string(i) + " is not finite");
    }
    if (i == 0 && p.t_s < 0.0) throw std::invalid_argument("point 0: time is negative");
    if (i > 0 && !(p.t_s > points[i - 1].t_s)) {
      throw std::invalid_argument("point " + std::to_string(i) + ": time does not increase");
    }
  }
  HumanSpline h;
  h.points_ = std::move(points);
  const auto& P = h.points_;
  const size_t n = P.size();
  h.tangent_.assign(n, Vec2{0.0, 0.0});
  for (size_t i = 1; i + 1 < n; ++i) {
    const Vec2 a{P[i].x - P[i - 1].x, P[i].y - P[i - 1].y};
    const Vec2 b{P[i + 1].x - P[i].x, P[i + 1].y - P[i].y};
    if (norm(a) < 1e-9 || norm(b) < 1e-9) continue;  // next to a pause: stand still
    const double ha = P[i].t_s - P[i - 1].t_s, hb = P[i + 1].t_s - P[i].t_s;
    h.tangent_[i] = (1.0 / (ha + hb)) * ((hb / ha) * a + (ha / hb) * b);
  }
  return h;
}

Vec2 HumanSpline::position_at(double t_s) const {
  const auto& P = points_;
  if (t_s <= P.front().t_s) return {P.front().x, P.front().y};
  if (t_s >= P.back().t_s) return {P.back().x, P.back().y};
  const size_t i = static_cast<size_t>(
      std::upper_bound(P.begin(), P.end(), t_s, [](double t, const TimedPoint& p) { return t < p.t_s; }) -
      P.begin()) - 1;
  const double h = P[i + 1].t_s - P[i].t_s, u = (t_s - P[i].t_s) / h;
  const double u2 = u * u, u3 = u2 * u;
  const Vec2 p0{P[i].x, P[i].y}, p1{P[i + 1].x, P[i + 1].y};
  return (2 * u3 - 3 * u2 + 1) * p0 + (h * (u3 - 2 * u2 + u)) * tangent_[i] + (-2 * u3 + 3 * u2) * p1 +
         (h * (u3 - u2)) * tangent_[i + 1];
}

Vec2 HumanSpline::velocity_at(double t_s) const {
  const auto& P = points_;
  if (t_s <= P.front().t_s || t_s >= P.back().t_s) return {0.0, 0.0};
  const size_t i = static_cast<size_t>(
      std::upper_bound(P.begin(), P.end(), t_s, [](double t, const TimedPoint& p) { return t < p.t_s; }) -
      P.begin()) - 1;
  const double h = P[i + 1].t_s - P[i].t_s, u = (t_s - P[i].t_s) / h;
  const double u2 = u * u;
  const Vec2 p0{P[i].x, P[i].y}, p1{P[i + 1].x, P[i + 1].y};
  return ((6 * u2 - 6 * u) / h) * p0 + (3 * u2 - 4 * u + 1) * tangent_[i] + ((-6 * u2 + 6 * u) / h) * p1 +
         (3 * u2 - 2 * u) * tangent_[i + 1];
}

world2d::HumanTrajectory HumanSpline::sampled() const {
  world2d::HumanTrajectory out;
  const int n = static_cast<int>(std::ceil(end_s() / kHumanSampleDt_s - 1e-9));
  for (int k = 0; k <= n; ++k) {
    const double t = std::min(k * kHumanSampleDt_s, end_s());
    if (!out.points.empty() && t <= out.points.back().t_s) continue;
    const Vec2 p = position_at(t);
    out.points.push_back({t, p.x, p.y});
  }
  return out;
}

}  // namespace demos
