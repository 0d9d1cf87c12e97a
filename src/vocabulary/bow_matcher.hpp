#pragma once
// Matching two feature sets through their direct indices (ORB-SLAM2's SearchByBoW): only features
// under the same vocabulary node (FeatureVector, Vocabulary::transform with levelsUp) are compared,
// so a keyframe is matched to a frame without a pose and without comparing every pair. Plain arrays
// (descriptors, keypoint angles), nothing of frames or keyframes; the SLAM side says which features
// of A may be matched (those with a map point).
#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "vocabulary/vocabulary.hpp"

namespace interpslam {

struct BowMatchOptions {
  int maxDistance = 50;     // ORB-SLAM2's TH_LOW
  float nnRatio = 0.75f;    // best < nnRatio x second best (ORB-SLAM2: 0.75 relocalization, 0.7 tracking)
  bool checkOrientation = true;  // needs the keypoint angles
};

// The keypoints' angles (degrees): the anglesA / anglesB of matchByWords for a frame or keyframe.
std::vector<float> keypointAngles(const std::vector<cv::KeyPoint>& keys);

// matches[a] = the feature of B matched to feature a of A, or -1; returns the number of matches.
// For each node present in both vectors, each usable feature of A takes the closest feature of B in
// that node that is not yet taken (Hamming distance <= maxDistance and < nnRatio x the second
// closest); then the rotation check (RotationHistogram) on the keypoint angles (degrees). usableA:
// one flag per feature of A (empty: all usable); usableB the same for B. Throws Error when a FeatureVector names a feature
// outside its descriptor matrix or a descriptor matrix is not N x 32 CV_8U.
int matchByWords(const FeatureVector& featuresA, const cv::Mat& descriptorsA, std::span<const float> anglesA,
                 std::span<const uint8_t> usableA, const FeatureVector& featuresB, const cv::Mat& descriptorsB,
                 std::span<const float> anglesB, const BowMatchOptions& options, std::vector<int>& matches,
                 std::span<const uint8_t> usableB = {});

}  // namespace interpslam
