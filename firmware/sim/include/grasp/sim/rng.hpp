#pragma once
// Seeded randomness for the simulator. Everything random in a run (scenario layout,
// lighting, sensor noise, detector errors) is drawn from an Rng derived from the one
// scenario seed, so a run is reproducible bit for bit. We use our own generator and
// our own distributions instead of <random>'s: std::normal_distribution and friends
// are implementation-defined, so the same seed could give a different scene on another
// standard library.

#include <cmath>
#include <cstdint>

namespace grasp::sim {

// SplitMix64 (Steele, Lea, Flood 2014): tiny, fast, passes BigCrush; good enough for
// scene layout and per-pixel noise.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) noexcept : state_(seed) {}

  std::uint64_t next_u64() noexcept {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }

  // Uniform in [0, 1) with 53 random bits.
  double uniform() noexcept { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }

  // Uniform integer in [0, n) (n > 0); the modulo bias is below 2^-40 for our n.
  std::uint64_t below(std::uint64_t n) noexcept { return n == 0 ? 0 : next_u64() % n; }

  bool chance(double p) noexcept { return uniform() < p; }

  // Standard normal by Box-Muller (one value per call; simple and portable).
  double normal() noexcept {
    double u1 = uniform();
    if (u1 < 1e-300) u1 = 1e-300;
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  double normal(double mean, double sigma) noexcept { return mean + sigma * normal(); }

  // Poisson by inversion (Knuth); lambda is small (false positives per frame).
  int poisson(double lambda) noexcept {
    if (lambda <= 0.0) return 0;
    const double limit = std::exp(-lambda);
    double p = 1.0;
    int k = 0;
    do {
      ++k;
      p *= uniform();
    } while (p > limit && k < 64);
    return k - 1;
  }

  // An independent stream for a sub-component, so adding draws in one component does
  // not shift every other component's numbers.
  [[nodiscard]] Rng fork(std::uint64_t salt) const noexcept {
    Rng r(state_ ^ (salt * 0xD1B54A32D192ED03ULL + 0x8CB92BA72F3D8DD7ULL));
    r.next_u64();
    return r;
  }

 private:
  std::uint64_t state_;
};

}  // namespace grasp::sim
