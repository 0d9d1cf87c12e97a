#pragma once
// A small deterministic random generator for the synthetic data (SplitMix64). Unlike the standard
// distributions its output is the same on every platform and library, so a seed always renders the
// same scene.
#include <cstdint>

#include "util/splitmix64.hpp"

namespace interpslam {

class SynthRandom {
 public:
  explicit SynthRandom(std::uint64_t seed) : rng_{seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull} {}

  std::uint64_t next() { return rng_.next(); }
  // Uniform in [0, 1).
  double uniform() { return rng_.uniform(); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [lo, hi] (inclusive).
  int uniformInt(int lo, int hi) { return lo + static_cast<int>(next() % static_cast<std::uint64_t>(hi - lo + 1)); }
  bool chance(double p) { return uniform() < p; }

 private:
  SplitMix64 rng_;
};

// Mixes two values into one seed (for per-texture, per-frame streams).
inline std::uint64_t mixSeed(std::uint64_t a, std::uint64_t b) {
  SynthRandom r(a ^ (b * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull));
  return r.next();
}

}  // namespace interpslam
