#pragma once
// Small statistics helpers for experiment tables.

#include <span>

namespace grasp::experiments {

double mean(std::span<const double> v) noexcept;  // 0 for empty
// Linear-interpolated percentile, q in [0, 1] (q = 0.95: the value 95% of samples are below).
double percentile(std::span<const double> v, double q);  // 0 for empty

// Wilson score interval of a success rate (successes of n trials) at z standard errors
// (1.96: 95 %); {0, 1} for n = 0. Unlike p +- z*sqrt(p(1-p)/n) it stays inside [0, 1] and does
// not collapse to a point at 0/10 or 10/10.
struct Interval {
  double lo = 0.0, hi = 1.0;
};
Interval wilson_interval(int successes, int n, double z = 1.96) noexcept;

}  // namespace grasp::experiments
