#include "free_space.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace metrics::detail {

namespace {

struct Interval {
  double lo, hi;
  bool empty() const { return !(lo <= hi); }
};
constexpr Interval kEmpty{1.0, 0.0};

// The parameters u in [0, 1] of segment p->q within delta of c. The end
// flags are decided by the same squared-distance test wherever a vertex
// pair meets, so lo == 0 iff |c - p| <= delta and hi == 1 iff |c - q| <=
// delta exactly; the corners of neighbouring cells then agree.
inline Interval free_interval(Point c, Point p, Point q, double d2) {
  const double wx = c.x - p.x, wy = c.y - p.y;
  const double vx = c.x - q.x, vy = c.y - q.y;
  const bool in_p = wx * wx + wy * wy <= d2;
  const bool in_q = vx * vx + vy * vy <= d2;
  const double dx = q.x - p.x, dy = q.y - p.y;
  const double len2 = dx * dx + dy * dy;
  if (len2 == 0.0) return in_p ? Interval{0.0, 1.0} : kEmpty;
  double lo = 1.0, hi = 0.0;
  const double cross = dx * wy - dy * wx;
  const double perp2 = cross * cross / len2;
  if (perp2 <= d2) {
    const double proj = (wx * dx + wy * dy) / len2;
    const double half = std::sqrt((d2 - perp2) / len2);
    lo = proj - half;
    hi = proj + half;
  }
  constexpr double kAbove0 = 0x1p-60, kBelow1 = 1.0 - 0x1p-53;
  if (in_p) {
    lo = 0.0;
    if (hi < 0.0) hi = 0.0;
  } else if (lo < kAbove0) {
    lo = kAbove0;
  }
  if (in_q) {
    hi = 1.0;
    if (lo > 1.0) lo = 1.0;
  } else if (hi > kBelow1) {
    hi = kBelow1;
  }
  return {lo, hi};
}

// Solutions s in [lo, hi] of alpha + beta s in [l, u].
inline void clip_linear(double alpha, double beta, double l, double u, double& lo, double& hi) {
  if (beta == 0.0) {
    if (alpha < l || alpha > u) { lo = 1.0; hi = 0.0; }
    return;
  }
  double s1 = (l - alpha) / beta, s2 = (u - alpha) / beta;
  if (s1 > s2) std::swap(s1, s2);
  lo = std::max(lo, s1);
  hi = std::min(hi, s2);
}

// Rightmost s in [0, 1] with dist(A(s), B[y0, 1]) <= delta for segment
// a0->a1 of A and b0->b1 of B: the line through A's segment against the
// capsule (two discs and a rectangle) around B's sub-segment. The reachable
// part of a cell is the free space above y0 (it is convex), so this is the
// cell's rightmost reachable point.
double rightmost_in_cell(Point a0, Point a1, Point b0, Point b1, double y0, double d2,
                         double delta) {
  const double bdx = b1.x - b0.x, bdy = b1.y - b0.y;
  const Point p0{b0.x + y0 * bdx, b0.y + y0 * bdy};
  double best = -1.0;
  const Interval i0 = free_interval(p0, a0, a1, d2);
  if (!i0.empty()) best = std::max(best, i0.hi);
  const Interval i1 = free_interval(b1, a0, a1, d2);
  if (!i1.empty()) best = std::max(best, i1.hi);
  const double blen2 = bdx * bdx + bdy * bdy;
  if (blen2 > 0.0) {
    const double adx = a1.x - a0.x, ady = a1.y - a0.y;
    const double wx = a0.x - b0.x, wy = a0.y - b0.y;
    const double blen = std::sqrt(blen2);
    double lo = 0.0, hi = 1.0;
    // projection parameter on B's line within [y0, 1]
    clip_linear((wx * bdx + wy * bdy) / blen2, (adx * bdx + ady * bdy) / blen2, y0, 1.0, lo, hi);
    // signed distance to B's line within [-delta, delta]
    clip_linear((bdx * wy - bdy * wx) / blen, (bdx * ady - bdy * adx) / blen, -delta, delta, lo,
                hi);
    if (lo <= hi) best = std::max(best, hi);
  }
  return std::min(best, 1.0);
}

}  // namespace

void validate(const Curve& c, const char* name) {
  if (c.empty()) throw std::invalid_argument(std::string("metrics: curve ") + name + " is empty");
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (!std::isfinite(c[i].x) || !std::isfinite(c[i].y)) {
      throw std::invalid_argument(std::string("metrics: curve ") + name + " point " +
                                  std::to_string(i) + " has a non-finite coordinate");
    }
  }
}

Curve simplify(const Curve& c) {
  Curve out;
  out.reserve(c.size() + 1);
  for (const Point& p : c) {
    if (out.empty() || p.x != out.back().x || p.y != out.back().y) out.push_back(p);
  }
  if (out.size() == 1) out.push_back(out.front());
  return out;
}

Curve reversed(const Curve& c) { return Curve(c.rbegin(), c.rend()); }

FreeSpace::FreeSpace(Curve a, Curve b) : a_(std::move(a)), b_(std::move(b)) {
  cum_a_.resize(a_.size());
  cum_a_[0] = 0.0;
  for (std::size_t i = 1; i < a_.size(); ++i) {
    cum_a_[i] = cum_a_[i - 1] + std::hypot(a_[i].x - a_[i - 1].x, a_[i].y - a_[i - 1].y);
  }
  length_a_ = cum_a_.back();
}

double FreeSpace::param_to_t(double x) const {
  const std::size_t segments = a_.size() - 1;
  if (x <= 0.0) return 0.0;
  if (x >= static_cast<double>(segments)) return 1.0;
  if (length_a_ == 0.0) return x / static_cast<double>(segments);
  const std::size_t i = std::min(static_cast<std::size_t>(x), segments - 1);
  const double s = x - static_cast<double>(i);
  const double t = (cum_a_[i] + s * (cum_a_[i + 1] - cum_a_[i])) / length_a_;
  return std::clamp(t, 0.0, 1.0);
}

PassResult FreeSpace::pass(double delta, bool want_x) const {
  ++passes_;
  PassResult r;
  if (!(delta >= 0.0)) return r;
  const double d2 = delta * delta;
  const Point* a = a_.data();
  const Point* b = b_.data();
  const double sx = a[0].x - b[0].x, sy = a[0].y - b[0].y;
  if (sx * sx + sy * sy > d2) return r;
  r.start_free = true;

  const std::size_t ni = a_.size() - 1;  // cells along A
  const std::size_t mj = b_.size() - 1;  // cells along B
  std::vector<Interval> col_in(mj), col_out(mj);
  // Left edge of the diagram: reachable only along itself from (0, 0).
  std::size_t jlo = 0, jhi = 0;
  col_in[0] = free_interval(a[0], b[0], b[1], d2);
  for (std::size_t j = 1; j < mj && col_in[j - 1].hi == 1.0; ++j) {
    col_in[j] = free_interval(a[0], b[j], b[j + 1], d2);
    jhi = j;
  }
  Interval bottom = free_interval(b[0], a[0], a[1], d2);  // bottom edge of cell (0, 0)

  struct Entry {
    std::size_t j;
    double y0;
  };
  std::vector<Entry> entries;
  for (std::size_t i = 0; i < ni; ++i) {
    std::size_t new_lo = mj, new_hi = 0;
    bool any = false;
    entries.clear();
    Interval bot = (jlo == 0) ? bottom : kEmpty;
    for (std::size_t j = jlo; j < mj; ++j) {
      const Interval left = (j <= jhi) ? col_in[j] : kEmpty;
      const bool left_ok = !left.empty(), bot_ok = !bot.empty();
      if (!left_ok && !bot_ok) {
        if (j > jhi) break;
        col_out[j] = kEmpty;
        continue;
      }
      Interval right = free_interval(a[i + 1], b[j], b[j + 1], d2);
      if (!bot_ok) right.lo = std::max(right.lo, left.lo);
      col_out[j] = right;
      if (!right.empty()) {
        if (!any) new_lo = j;
        new_hi = j;
        any = true;
      }
      if (want_x) entries.push_back({j, bot_ok ? 0.0 : left.lo});
      if (j + 1 < mj) {
        Interval top = free_interval(b[j + 1], a[i], a[i + 1], d2);
        if (!left_ok) top.lo = std::max(top.lo, bot.lo);
        bot = top;
      }
    }
    if (!any) {
      // The reachable region ends inside this column.
      if (want_x) {
        double best = 0.0;
        for (const Entry& e : entries) {
          best = std::max(best, rightmost_in_cell(a[i], a[i + 1], b[e.j], b[e.j + 1], e.y0, d2,
                                                  delta));
        }
        r.x_param = static_cast<double>(i) + best;
      }
      return r;
    }
    if (i + 1 == ni) {
      r.end_reached = new_hi == mj - 1 && col_out[mj - 1].hi == 1.0;
      r.x_param = static_cast<double>(ni);
      return r;
    }
    bottom = (new_lo == 0 && col_out[0].lo == 0.0) ? free_interval(b[0], a[i + 1], a[i + 2], d2)
                                                  : kEmpty;
    std::swap(col_in, col_out);
    jlo = new_lo;
    jhi = new_hi;
  }
  return r;  // not reached: the last column returns above
}

}  // namespace metrics::detail
