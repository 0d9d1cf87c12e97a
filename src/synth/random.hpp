#pragma once
// A small deterministic random generator for the synthetic data (SplitMix64). Unlike the standard
// distributions its output is the same on every platform and library, so a seed always renders the
// same scene.
#include <cstdint>

namespace interpslam {

class SynthRandom {
 public:
  explicit SynthRandom(std::uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}

  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [lo, hi] (inclusive).
  int uniformInt(int lo, int hi) { return lo + static_cast<int>(next() % static_cast<std::uint64_t>(hi - lo + 1)); }
  bool chance(double p) { return uniform() < p; }

 private:
  std::uint64_t state_;
};

// Mixes two values into one seed (for per-texture, per-frame streams).
inline std::uint64_t mixSeed(std::uint64_t a, std::uint64_t b) {
  SynthRandom r(a ^ (b * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull));
  return r.next();
}

}  // namespace interpslam
