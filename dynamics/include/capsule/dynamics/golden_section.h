// Golden-section search for the minimum of a unimodal function of one variable.
#pragma once

#include <climits>
#include <cmath>

namespace capsule::dynamics {

// When the search stops and which side it keeps when the two inner values are equal.
struct GoldenSectionRule {
  int max_steps = INT_MAX;   // bracket shrinkings at the most
  double min_width = 0;      // stop once hi - lo is at most this
  bool tie_keeps_lower = true;  // f(x1) == f(x2): keep [lo, x2] (true) or [x1, hi]
};

// The final bracket [lo, hi] and its two inner points x1 < x2 with their values.
struct GoldenSectionBracket {
  double lo = 0, hi = 0;
  double x1 = 0, x2 = 0;
  double f1 = 0, f2 = 0;
  double Middle() const { return (lo + hi) / 2; }
  double BetterInner() const { return f1 < f2 ? x1 : x2; }  // a tie: x2
};

// Shrinks [lo, hi] by the golden ratio per step (one evaluation of f a step after the
// first two), keeping the side of the smaller inner value, until `rule` says stop.
template <class F>
GoldenSectionBracket GoldenSection(F&& f, double lo, double hi, const GoldenSectionRule& rule) {
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  GoldenSectionBracket b;
  b.lo = lo;
  b.hi = hi;
  b.x1 = hi - g * (hi - lo);
  b.x2 = lo + g * (hi - lo);
  b.f1 = f(b.x1);
  b.f2 = f(b.x2);
  for (int step = 0; step < rule.max_steps && b.hi - b.lo > rule.min_width; ++step) {
    if (rule.tie_keeps_lower ? b.f1 <= b.f2 : b.f1 < b.f2) {
      b.hi = b.x2;
      b.x2 = b.x1;
      b.f2 = b.f1;
      b.x1 = b.hi - g * (b.hi - b.lo);
      b.f1 = f(b.x1);
    } else {
      b.lo = b.x1;
      b.x1 = b.x2;
      b.f1 = b.f2;
      b.x2 = b.lo + g * (b.hi - b.lo);
      b.f2 = f(b.x2);
    }
  }
  return b;
}

}  // namespace capsule::dynamics
