#include "vocabulary/bow_matcher.hpp"

#include <climits>
#include <string>

#include "features/descriptor_distance.hpp"
#include "features/orb_matcher.hpp"
#include "util/error.hpp"

namespace interpslam {

std::vector<float> keypointAngles(const std::vector<cv::KeyPoint>& keys) {
  std::vector<float> angles(keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) angles[i] = keys[i].angle;
  return angles;
}

namespace {

void checkDescriptors(const cv::Mat& d, const char* what) {
  if (!d.empty() && (d.type() != CV_8U || d.cols != kDescriptorBytes))
    throw Error(std::string("matchByWords: ") + what + " must be N x 32 CV_8U");
}

void checkIndices(const FeatureVector& fv, const cv::Mat& d, const char* what) {
  for (const auto& [node, ids] : fv)
    for (unsigned i : ids)
      if (i >= static_cast<unsigned>(d.rows))
        throw Error(std::string("matchByWords: ") + what + " names feature " + std::to_string(i) + " of " +
                    std::to_string(d.rows));
}

}  // namespace

int matchByWords(const FeatureVector& featuresA, const cv::Mat& descriptorsA, std::span<const float> anglesA,
                 std::span<const uint8_t> usableA, const FeatureVector& featuresB, const cv::Mat& descriptorsB,
                 std::span<const float> anglesB, const BowMatchOptions& options, std::vector<int>& matches,
                 std::span<const uint8_t> usableB) {
  checkDescriptors(descriptorsA, "descriptors of A");
  checkDescriptors(descriptorsB, "descriptors of B");
  checkIndices(featuresA, descriptorsA, "the feature vector of A");
  checkIndices(featuresB, descriptorsB, "the feature vector of B");
  const bool rotation = options.checkOrientation && anglesA.size() == static_cast<std::size_t>(descriptorsA.rows) &&
                        anglesB.size() == static_cast<std::size_t>(descriptorsB.rows);
  matches.assign(static_cast<std::size_t>(descriptorsA.rows), -1);
  std::vector<uint8_t> taken(static_cast<std::size_t>(descriptorsB.rows), 0);
  // features of B that may not be matched count as taken
  for (std::size_t ib = 0; ib < usableB.size() && ib < taken.size(); ++ib) taken[ib] = usableB[ib] ? 0 : 1;
  RotationHistogram hist;
  int n = 0;
  // both maps are sorted by node: walk them together
  auto a = featuresA.begin(), b = featuresB.begin();
  while (a != featuresA.end() && b != featuresB.end()) {
    if (a->first < b->first) {
      a = featuresA.lower_bound(b->first);
      continue;
    }
    if (b->first < a->first) {
      b = featuresB.lower_bound(a->first);
      continue;
    }
    for (unsigned ia : a->second) {
      if (!usableA.empty() && (ia >= usableA.size() || !usableA[ia])) continue;
      const uint8_t* da = descriptorsA.ptr<uint8_t>(static_cast<int>(ia));
      int best = INT_MAX, second = INT_MAX, bestIdx = -1;
      for (unsigned ib : b->second) {
        if (taken[ib]) continue;
        const int d = descriptorDistance(da, descriptorsB.ptr<uint8_t>(static_cast<int>(ib)));
        if (d < best) {
          second = best;
          best = d;
          bestIdx = static_cast<int>(ib);
        } else if (d < second) {
          second = d;
        }
      }
      if (bestIdx < 0 || best > options.maxDistance) continue;
      if (second != INT_MAX && !(static_cast<float>(best) < options.nnRatio * static_cast<float>(second))) continue;
      matches[ia] = bestIdx;
      taken[bestIdx] = 1;
      ++n;
      if (rotation) hist.add(anglesA[ia], anglesB[bestIdx], static_cast<int>(ia));
    }
    ++a;
    ++b;
  }
  if (rotation)
    for (int ia : hist.inconsistent()) {
      matches[ia] = -1;
      --n;
    }
  return n;
}

}  // namespace interpslam
