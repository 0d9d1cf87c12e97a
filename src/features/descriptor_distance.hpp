#pragma once
// Hamming distance between two 256-bit ORB descriptors (32 bytes each).
#include <cstdint>
#include <cstring>

#include <opencv2/core.hpp>

namespace interpslam {

constexpr int kDescriptorBytes = 32;

inline int descriptorDistance(const uint8_t* a, const uint8_t* b) {
  uint64_t wa[4], wb[4];
  std::memcpy(wa, a, sizeof wa);  // unaligned-safe; compiles to plain loads
  std::memcpy(wb, b, sizeof wb);
  return __builtin_popcountll(wa[0] ^ wb[0]) + __builtin_popcountll(wa[1] ^ wb[1]) +
         __builtin_popcountll(wa[2] ^ wb[2]) + __builtin_popcountll(wa[3] ^ wb[3]);
}

// Row ia of A against row ib of B (both N x 32 CV_8U).
inline int descriptorDistance(const cv::Mat& A, int ia, const cv::Mat& B, int ib) {
  return descriptorDistance(A.ptr<uint8_t>(ia), B.ptr<uint8_t>(ib));
}

}  // namespace interpslam
