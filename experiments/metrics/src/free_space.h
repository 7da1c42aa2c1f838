// Private: the free-space reachability pass shared by the decision, the
// prefix function and the deviation search.
#pragma once

#include <cstddef>
#include <vector>

#include "metrics/frechet.h"

namespace metrics::detail {

// Throws std::invalid_argument naming `name` and the index.
void validate(const Curve& c, const char* name);
// Consecutive duplicates dropped; a single point is doubled into a
// zero-length segment so every curve has at least one segment.
Curve simplify(const Curve& c);
Curve reversed(const Curve& c);

struct PassResult {
  bool start_free = false;   // |A0 - B0| <= delta
  bool end_reached = false;  // (n-1, m-1) reachable: F(A, B) <= delta
  double x_param = -1.0;     // X(delta) in A's parameter [0, n-1]; -1 if !start_free
};

class FreeSpace {
 public:
  // a, b validated and simplified (at least two points each).
  FreeSpace(Curve a, Curve b);
  PassResult pass(double delta_m, bool want_x) const;
  double param_to_t(double x_param) const;  // arc-length fraction of A
  double length_a_m() const { return length_a_; }
  const Curve& a() const { return a_; }
  const Curve& b() const { return b_; }
  std::size_t passes() const { return passes_; }

 private:
  Curve a_, b_;
  std::vector<double> cum_a_;  // arc length at each vertex of A
  double length_a_ = 0.0;
  mutable std::size_t passes_ = 0;
};

}  // namespace metrics::detail
