#pragma once
// Small statistics helpers for experiment tables.

#include <span>

namespace grasp::experiments {

double mean(std::span<const double> v) noexcept;  // 0 for empty
// Linear-interpolated percentile, q in [0, 1] (q = 0.95: the value 95% of samples are below).
double percentile(std::span<const double> v, double q);  // 0 for empty

}  // namespace grasp::experiments
