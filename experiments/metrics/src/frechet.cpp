#include "metrics/frechet.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>
#include <string>

#include "free_space.h"

namespace metrics {

using detail::FreeSpace;
using detail::reversed;
using detail::simplify;
using detail::validate;

namespace {

double dist(Point p, Point q) { return std::hypot(p.x - q.x, p.y - q.y); }
double dist2(Point p, Point q) {
  const double dx = p.x - q.x, dy = p.y - q.y;
  return dx * dx + dy * dy;
}

// Eiter-Mannila over squared distances, rolling rows. Calls row(i, D_i) with
// D_i[j] = D(A[0..i], B[0..j])^2 for every i.
template <class RowFn>
void discrete_rows(const Curve& a, const Curve& b, RowFn&& row) {
  const std::size_t m = b.size();
  std::vector<double> prev(m), cur(m);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = 0; j < m; ++j) {
      const double d = dist2(a[i], b[j]);
      double reach;
      if (i == 0 && j == 0) reach = 0.0;
      else if (i == 0) reach = cur[j - 1];
      else if (j == 0) reach = prev[0];
      else reach = std::min({prev[j], prev[j - 1], cur[j - 1]});
      cur[j] = std::max(d, reach);
    }
    row(i, cur);
    std::swap(prev, cur);
  }
}

// Arc-length fraction of every vertex; parameter fraction for a zero-length curve.
std::vector<double> vertex_fractions(const Curve& a) {
  std::vector<double> t(a.size(), 0.0);
  for (std::size_t i = 1; i < a.size(); ++i) t[i] = t[i - 1] + dist(a[i], a[i - 1]);
  const double length = a.empty() ? 0.0 : t.back();
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (length > 0.0) t[i] = std::min(1.0, t[i] / length);
    else t[i] = a.size() > 1 ? static_cast<double>(i) / static_cast<double>(a.size() - 1) : 0.0;
  }
  return t;
}

double discrete_prefix_end(const Curve& a, const Curve& b) {
  double best = 0.0;
  discrete_rows(a, b, [&](std::size_t i, const std::vector<double>& d) {
    if (i + 1 == a.size()) best = *std::min_element(d.begin(), d.end());
  });
  return std::sqrt(best);
}

// The smallest delta >= guess at which pred holds, when it is known to
// hold at some delta above guess (round-off can put the exact bound an ulp
// off: grow until it holds).
template <class Pred>
double grow_until(double guess, Pred&& pred) {
  double d = guess;
  for (int k = 0; k < 200 && !pred(d); ++k) d = d * (1.0 + 1e-12) + 1e-300;
  return d;
}

}  // namespace

// --- continuous --------------------------------------------------------------

bool frechet_at_most(const Curve& a, const Curve& b, double delta_m) {
  validate(a, "A");
  validate(b, "B");
  if (std::isnan(delta_m)) throw std::invalid_argument("metrics: frechet_at_most: delta is NaN");
  FreeSpace space(simplify(a), simplify(b));
  return space.pass(delta_m, false).end_reached;
}

double frechet_distance(const Curve& a, const Curve& b) {
  validate(a, "A");
  validate(b, "B");
  FreeSpace space(simplify(a), simplify(b));
  const auto decide = [&](double d) { return space.pass(d, false).end_reached; };
  double lo = std::max(dist(a.front(), b.front()), dist(a.back(), b.back()));
  if (decide(lo)) return lo;
  // The end pairs are tested on squared distances; hypot's value can sit an
  // ulp below them. F is the end distance more often than not for a robot
  // against a demonstration, so try just above it before bisecting.
  const double lo_up = lo * (1.0 + 1e-13);
  if (decide(lo_up)) return lo_up;
  double hi = grow_until(discrete_frechet_distance(a, b), decide);
  // The discrete bound is often attained (a vertex pair is the bottleneck):
  // one pass just below it settles that case to the same precision.
  if (!decide(hi * (1.0 - 1e-12))) return hi;
  while (hi - lo > 1e-12 * hi) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (decide(mid) ? hi : lo) = mid;
  }
  return hi;
}

// --- discrete ----------------------------------------------------------------

DiscreteFrechet discrete_frechet(const Curve& a, const Curve& b) {
  validate(a, "A");
  validate(b, "B");
  const std::size_t n = a.size(), m = b.size();
  std::vector<double> table(n * m);
  discrete_rows(a, b, [&](std::size_t i, const std::vector<double>& d) {
    std::copy(d.begin(), d.end(), table.begin() + static_cast<std::ptrdiff_t>(i * m));
  });
  const auto at = [&](std::size_t i, std::size_t j) { return table[i * m + j]; };
  DiscreteFrechet out;
  out.distance_m = std::sqrt(at(n - 1, m - 1));
  std::size_t i = n - 1, j = m - 1;
  out.coupling.emplace_back(i, j);
  while (i > 0 || j > 0) {
    if (i == 0) --j;
    else if (j == 0) --i;
    else {
      const double diag = at(i - 1, j - 1), up = at(i - 1, j), left = at(i, j - 1);
      if (diag <= up && diag <= left) { --i; --j; }
      else if (up <= left) --i;
      else --j;
    }
    out.coupling.emplace_back(i, j);
  }
  std::reverse(out.coupling.begin(), out.coupling.end());
  return out;
}

double discrete_frechet_distance(const Curve& a, const Curve& b) {
  validate(a, "A");
  validate(b, "B");
  double last = 0.0;
  discrete_rows(a, b, [&](std::size_t i, const std::vector<double>& d) {
    if (i + 1 == a.size()) last = d.back();
  });
  return std::sqrt(last);
}

// --- prefix functions ----------------------------------------------------------

PrefixFrechet::PrefixFrechet(const Curve& a, const Curve& b) {
  validate(a, "A");
  validate(b, "B");
  space_ = std::make_unique<FreeSpace>(simplify(a), simplify(b));
  // The pass tests the start pair on its squared distance; hypot can be an
  // ulp below that, and f(0) must be a delta at which the start is free.
  const double sx = a.front().x - b.front().x, sy = a.front().y - b.front().y;
  f0_ = dist(a.front(), b.front());
  while (sx * sx + sy * sy > f0_ * f0_) f0_ = std::nextafter(f0_, INFINITY);
  top_ = grow_until(std::max(f0_, discrete_prefix_end(a, b)), [&](double d) {
    return space_->pass(d, true).x_param >= static_cast<double>(space_->a().size() - 1);
  });
}
PrefixFrechet::~PrefixFrechet() = default;
PrefixFrechet::PrefixFrechet(PrefixFrechet&&) noexcept = default;
PrefixFrechet& PrefixFrechet::operator=(PrefixFrechet&&) noexcept = default;

std::optional<double> PrefixFrechet::reach(double delta_m) const {
  const detail::PassResult r = space_->pass(delta_m, true);
  if (!r.start_free) return std::nullopt;
  return space_->param_to_t(r.x_param);
}

double PrefixFrechet::operator()(double t) const {
  if (!(t >= 0.0 && t <= 1.0)) {
    throw std::invalid_argument("metrics: prefix function evaluated at t = " + std::to_string(t) +
                                ", outside [0, 1]");
  }
  if (*reach(f0_) >= t) return f0_;
  double lo = f0_, hi = top_;
  const double tol = 1e-10 * std::max(1.0, top_);
  while (hi - lo > tol) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (*reach(mid) >= t ? hi : lo) = mid;
  }
  return hi;
}

double PrefixFrechet::at_start_m() const { return f0_; }
double PrefixFrechet::at_end_m() const { return (*this)(1.0); }
double PrefixFrechet::length_a_m() const { return space_->length_a_m(); }
double PrefixFrechet::delta_top_m() const { return top_; }
std::size_t PrefixFrechet::passes() const { return space_->passes(); }

std::vector<PrefixSample> PrefixFrechet::sample(double max_dt, double max_df_m) const {
  if (!(max_dt > 0.0) || !(max_df_m > 0.0)) {
    throw std::invalid_argument("metrics: PrefixFrechet::sample needs positive steps");
  }
  std::vector<PrefixSample> out{{0.0, f0_}};
  const double t0 = *reach(f0_);
  if (t0 >= 1.0) {
    out.push_back({1.0, f0_});
    return out;
  }
  const double f1 = at_end_m();
  const double flat = 1e-9 * std::max(1.0, top_);
  // Depth-first refinement between exact graph points, left to right.
  struct Span {
    double da, ta, db, tb;
    int depth;
  };
  std::vector<Span> stack{{f0_, t0, f1, 1.0, 0}};
  out.push_back({t0, f0_});
  while (!stack.empty()) {
    const Span s = stack.back();
    stack.pop_back();
    const bool wide = s.tb - s.ta > max_dt && s.db - s.da > flat;
    if (s.depth < 60 && (wide || s.db - s.da > max_df_m)) {
      const double mid = 0.5 * (s.da + s.db);
      const double tm = std::clamp(*reach(mid), s.ta, s.tb);
      stack.push_back({mid, tm, s.db, s.tb, s.depth + 1});
      stack.push_back({s.da, s.ta, mid, tm, s.depth + 1});
      continue;
    }
    out.push_back({s.tb, s.db});
  }
  return out;
}

DiscretePrefixFrechet::DiscretePrefixFrechet(const Curve& a, const Curve& b) {
  validate(a, "A");
  validate(b, "B");
  t_ = vertex_fractions(a);
  f_.resize(a.size());
  discrete_rows(a, b, [&](std::size_t i, const std::vector<double>& d) {
    f_[i] = std::sqrt(*std::min_element(d.begin(), d.end()));
  });
}

double DiscretePrefixFrechet::operator()(double t) const {
  if (!(t >= 0.0 && t <= 1.0)) {
    throw std::invalid_argument("metrics: discrete prefix function evaluated at t = " +
                                std::to_string(t) + ", outside [0, 1]");
  }
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  return f_[static_cast<std::size_t>(it - t_.begin()) - 1];
}

std::vector<PrefixSample> DiscretePrefixFrechet::sample() const {
  std::vector<PrefixSample> out;
  for (std::size_t i = 0; i < t_.size(); ++i) out.push_back({t_[i], f_[i]});
  return out;
}

// --- deviation point --------------------------------------------------------------

const char* to_string(Direction d) { return d == Direction::forward ? "forward" : "reversed"; }

Direction choose_direction(const Curve& a, const Curve& b) {
  validate(a, "A");
  validate(b, "B");
  return dist(a.back(), b.back()) < dist(a.front(), b.front()) ? Direction::reversed
                                                                : Direction::forward;
}

namespace {

// Keeps the best (t, f) under "maximize gain = -C"; near-ties go to larger t.
struct Best {
  double ca, cb, tie;
  double gain = -std::numeric_limits<double>::infinity();
  double t = 0.0, f = 0.0;
  double gain_of(double t_, double f_) const { return -(ca * f_ + cb * t_); }
  void offer(double t_, double f_) {
    const double g = gain_of(t_, f_);
    if (g > gain + tie || (g >= gain - tie && t_ > t)) {
      gain = g;
      t = t_;
      f = f_;
    }
  }
};

DeviationResult knee_continuous(const Curve& a, const Curve& b, double phi) {
  const PrefixFrechet pf(a, b);
  const double ca = std::cos(phi), cb = std::sin(phi);
  const double top = pf.delta_top_m();
  const double scale = std::max(1.0, top);
  const double tol = 1e-10 * scale;
  Best best{ca, cb, 1e-12 * scale};
  const double L = pf.length_a_m();
  const double f0 = pf.at_start_m();
  const double t0 = *pf.reach(f0);
  best.offer(0.0, f0);
  best.offer(t0, f0);

  // A bracket between two graph points: f(ta) = da; f(tb) = db, except on
  // the top bracket (tb = 1) where only f(1) <= db is known.
  struct Bracket {
    double da, ta, db, tb;
    bool top;
    double bound;
  };
  const auto upper_bound = [&](const Bracket& k) {
    // f on [ta, tb] lies between max(da, db - L (tb - t)) and
    // min(db, da + L (t - ta)) (monotone, L-Lipschitz); the gain is linear
    // in (t, f), so its bound peaks at an end or at a kink.
    double cand[3] = {k.ta, k.tb, k.ta};
    if (L > 0.0) cand[2] = ca >= 0.0 ? (k.top ? k.ta : k.tb - (k.db - k.da) / L)
                                     : k.ta + (k.db - k.da) / L;
    double ub = -std::numeric_limits<double>::infinity();
    for (double t : cand) {
      t = std::clamp(t, k.ta, k.tb);
      double f;
      if (ca >= 0.0) f = std::max(k.da, k.top ? k.da : k.db - L * (k.tb - t));
      else f = std::min(k.db, k.da + L * (t - k.ta));
      ub = std::max(ub, best.gain_of(t, f));
    }
    return ub;
  };
  const auto cmp = [](const Bracket& x, const Bracket& y) { return x.bound < y.bound; };
  std::priority_queue<Bracket, std::vector<Bracket>, decltype(cmp)> open(cmp);
  if (t0 < 1.0) {
    Bracket k{f0, t0, top, 1.0, true, 0.0};
    k.bound = upper_bound(k);
    open.push(k);
  } else {
    best.offer(1.0, f0);
  }
  bool converged = true;
  while (!open.empty()) {
    if (pf.passes() >= kMaxDeviationPasses) {
      converged = false;
      break;
    }
    const Bracket k = open.top();
    open.pop();
    // A bracket that cannot beat the best by more than tol is done, except
    // the top one while it could still tie: ties go to the largest t, and
    // t = 1 ties the start in constructed cases (notes/frechet.md).
    const bool may_tie_at_end = k.top && best.t < 1.0 && k.bound >= best.gain - best.tie;
    if (k.bound <= best.gain + tol && !may_tie_at_end) continue;
    if (k.db - k.da <= tol) {
      if (k.top) best.offer(1.0, k.db);
      continue;
    }
    const double mid = 0.5 * (k.da + k.db);
    const double tm = std::clamp(*pf.reach(mid), k.ta, k.tb);
    if (tm >= 1.0) {
      Bracket low{k.da, k.ta, mid, 1.0, true, 0.0};
      low.bound = upper_bound(low);
      open.push(low);
      continue;
    }
    best.offer(tm, mid);
    Bracket low{k.da, k.ta, mid, tm, false, 0.0};
    Bracket high{mid, tm, k.db, k.tb, k.top, 0.0};
    low.bound = upper_bound(low);
    high.bound = upper_bound(high);
    open.push(low);
    open.push(high);
  }
  DeviationResult r;
  r.t_star = best.t;
  r.f_star_m = best.f;
  r.cost = ca * best.f + cb * best.t;
  r.passes = pf.passes();
  r.converged = converged;
  return r;
}

DeviationResult knee_discrete(const Curve& a, const Curve& b, double phi) {
  const DiscretePrefixFrechet pf(a, b);
  const double ca = std::cos(phi), cb = std::sin(phi);
  const auto& t = pf.vertex_t();
  const auto& f = pf.vertex_f_m();
  Best best{ca, cb, 1e-12 * std::max(1.0, f.back())};
  for (std::size_t i = 0; i < t.size(); ++i) best.offer(t[i], f[i]);
  DeviationResult r;
  r.t_star = best.t;
  r.f_star_m = best.f;
  r.cost = ca * best.f + cb * best.t;
  r.discrete = true;
  return r;
}

}  // namespace

DeviationResult deviation_aware_frechet(const Curve& a, const Curve& b,
                                        const DeviationOptions& options) {
  validate(a, "A");
  validate(b, "B");
  if (!std::isfinite(options.phi_rad)) {
    throw std::invalid_argument("metrics: deviation_aware_frechet: phi is not finite");
  }
  const Direction dir = options.allow_reverse ? choose_direction(a, b) : Direction::forward;
  const Curve ra = dir == Direction::reversed ? reversed(a) : a;
  const Curve rb = dir == Direction::reversed ? reversed(b) : b;
  DeviationResult r = options.discrete ? knee_discrete(ra, rb, options.phi_rad)
                                       : knee_continuous(ra, rb, options.phi_rad);
  r.direction = dir;
  return r;
}

}  // namespace metrics
