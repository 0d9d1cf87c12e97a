#pragma once
// SplitMix64: a tiny, well-mixed integer generator with a fixed algorithm. Unlike the standard
// distributions its output is the same with every compiler and library, so a seed gives the same
// ORB pattern, vocabulary and synthetic scene everywhere.
#include <cstdint>

namespace interpslam {

struct SplitMix64 {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1), exact (53-bit integer / 2^53).
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  // In [0, n) (the modulo bias is irrelevant for the n used here).
  std::uint64_t below(std::uint64_t n) { return next() % n; }
};

}  // namespace interpslam
