// Fréchet distances of planar polygonal curves and the paper's
// deviation-aware Fréchet metric f(A, B, t*) (paper Sec. V-D, docs/design.md section 5).
//
// Conventions (all functions):
// - A curve is a sequence of points in metres, visited in order.
// - Empty curve, NaN or infinite coordinate: std::invalid_argument whose
//   message names the curve ("A"/"B") and the point index.
// - A single-point curve is a valid (degenerate) curve: the point itself.
// - Duplicate consecutive points are dropped before the continuous
//   computations (they do not change the curve). The discrete distance is
//   computed on the points as given: repeating a point does not change it,
//   and the coupling's indices refer to the input.
// - t is the arc-length fraction of A in [0, 1]. A curve of zero length
//   (one point, or all points equal) uses its parameter fraction instead, on
//   which f is constant.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

namespace metrics {

struct Point {
  double x = 0.0;
  double y = 0.0;
};
using Curve = std::vector<Point>;

// --- continuous Fréchet (Alt & Godau) -------------------------------------

// Exact decision F(A, B) <= delta_m by free-space reachability, O(nm) time,
// O(m) memory. Negative delta_m: false.
bool frechet_at_most(const Curve& a, const Curve& b, double delta_m);

// F(A, B) by bisection over the exact decision between max(|A0-B0|,
// |An-Bm|) and the discrete distance, to a relative width of 1e-12 (the
// returned value is the upper end: the decision holds at it).
double frechet_distance(const Curve& a, const Curve& b);

// --- discrete Fréchet (Eiter & Mannila) ------------------------------------

struct DiscreteFrechet {
  double distance_m = 0.0;
  // Index pairs (i into A, j into B) of an optimal coupling, from (0, 0) to
  // (n-1, m-1), each step advancing i, j or both. Tie-break while tracing
  // back: diagonal, then A's predecessor, then B's.
  std::vector<std::pair<std::size_t, std::size_t>> coupling;
};

// Exact; O(nm) time and memory (the table is kept for the coupling).
DiscreteFrechet discrete_frechet(const Curve& a, const Curve& b);
// Exact; O(nm) time, O(m) memory.
double discrete_frechet_distance(const Curve& a, const Curve& b);

// --- the prefix function f(A, B, t) = min over t' of F(A[0,t], B[0,t']) ----

struct PrefixSample {
  double t = 0.0;    // arc-length fraction of A
  double f_m = 0.0;  // f(A, B, t)
};

namespace detail {
class FreeSpace;
}

// The continuous prefix function. Every evaluation comes from reachability
// passes: one O(nm) pass at delta gives X(delta), the rightmost reachable
// point in A's parameter, and f(t) <= delta iff t <= X(delta). f is
// non-decreasing, continuous and L_A-Lipschitz in t (L_A = A's length).
// Const calls count passes in a plain counter: do not share one object
// between threads.
class PrefixFrechet {
 public:
  PrefixFrechet(const Curve& a, const Curve& b);
  ~PrefixFrechet();
  PrefixFrechet(PrefixFrechet&&) noexcept;
  PrefixFrechet& operator=(PrefixFrechet&&) noexcept;

  // X(delta) as an arc-length fraction of A; nullopt when delta < f(0)
  // (the start pair is not in the free space).
  std::optional<double> reach(double delta_m) const;
  // f(t) for t in [0, 1] (std::invalid_argument outside), by bisection over
  // delta to an absolute width of 1e-10 * max(1, f(1)); returns the upper
  // end, a delta with X(delta) >= t.
  double operator()(double t) const;
  double at_start_m() const;  // f(0) = |A0 - B0|, exact
  double at_end_m() const;    // f(1) = min over t' of F(A, B[0,t'])
  double length_a_m() const;  // L_A
  // Upper bound of f(1) with X = 1 there (from the discrete prefix); the
  // top of every search over delta.
  double delta_top_m() const;

  // A sampled curve of exact graph points (X(delta), delta) plus (0, f(0))
  // and (1, f(1)), sorted by t, refined until neighbours are at most max_dt
  // apart in t or max_df_m apart in f (whichever is met first ends a
  // refinement; jumps of X are flat parts of f and are kept as two points).
  std::vector<PrefixSample> sample(double max_dt = 0.005, double max_df_m = 0.005) const;

  // Number of reachability passes run so far (for benchmarks and tests).
  std::size_t passes() const;

 private:
  std::unique_ptr<detail::FreeSpace> space_;
  double f0_ = 0.0;
  double top_ = 0.0;
};

// The discrete prefix function: f_d(i) = min over j of D(A[0..i], B[0..j])
// for every vertex i of A, exact, from one Eiter-Mannila table. As a
// function of t it is the step function f_d(t) = f_d(i) with i the last
// vertex whose arc-length fraction t_i <= t (the discrete prefix A[0,t]).
class DiscretePrefixFrechet {
 public:
  DiscretePrefixFrechet(const Curve& a, const Curve& b);
  double operator()(double t) const;
  const std::vector<double>& vertex_t() const { return t_; }
  const std::vector<double>& vertex_f_m() const { return f_; }
  std::vector<PrefixSample> sample() const;  // one point per vertex of A

 private:
  std::vector<double> t_;
  std::vector<double> f_;
};

// --- the deviation point t* and the metric f(A, B, t*) ---------------------

enum class Direction { forward, reversed };
const char* to_string(Direction d);

// The paper writes C_phi(t) = cos(phi) f(t) + sin(phi) t, phi = 3 pi / 4,
// t* = argmin C. As printed this is (t - f(t)) / sqrt(2) and is minimized at
// t = 0 whenever the robot follows the demonstration, which contradicts the
// paper's Fig. 7c (t* near 100 % for followed demonstrations). The reading
// that matches its words ("where f starts to continuously increase") is the
// knee t* = argmax (t - f(t)), f in metres: phi = -pi/4, our default.
inline constexpr double kPhiKnee = -0.78539816339744830962;    // -pi/4
inline constexpr double kPhiPrinted = 2.35619449019234492885;  // 3 pi/4

struct DeviationOptions {
  double phi_rad = kPhiKnee;
  bool discrete = false;      // the Eiter-Mannila prefix instead of the continuous one
  bool allow_reverse = true;  // the reversed-curve rule below
};

struct DeviationResult {
  double t_star = 0.0;      // along A in the direction used (reversed: from A's end)
  double f_star_m = 0.0;    // f(A, B, t*), the deviation-aware Fréchet distance
  double cost = 0.0;        // C_phi(t*)
  Direction direction = Direction::forward;
  bool discrete = false;
  std::size_t passes = 0;   // reachability passes (continuous only)
  // False if the continuous search stopped at kMaxDeviationPasses before
  // meeting its tolerance (not seen on any test or benchmark curve); the
  // result is then the best graph point found.
  bool converged = true;
};
inline constexpr std::size_t kMaxDeviationPasses = 5000;

// Reversed-curve rule: if |A_end - B_end| < |A_start - B_start| (end points
// strictly closer than start points), the metric is applied to reversed A
// and reversed B; otherwise forward.
Direction choose_direction(const Curve& a, const Curve& b);

// t* minimizes C_phi over t in [0, 1]; ties (costs within 1e-12 * max(1, f(1)))
// go to the largest t. Continuous: a branch-and-bound over delta on the
// exact graph points (X(delta), delta) of f, using max_t (t - f) =
// max_delta (X(delta) - delta), f's monotonicity and its L_A-Lipschitz
// bound, until no bracket can beat the best point by more than
// 1e-10 * max(1, f(1)) or is narrower than that in delta. The returned
// (t*, f(t*)) is an exact graph point. Discrete: exact over A's vertices.
// A is the robot's trajectory, B the demonstration.
DeviationResult deviation_aware_frechet(const Curve& a, const Curve& b,
                                        const DeviationOptions& options = {});

}  // namespace metrics
