#pragma once
// ORB descriptor matching as ORB-SLAM2 does it, on plain arrays (positions, octaves, descriptors)
// so that it knows nothing of frames, keyframes or map points:
//  - FeatureGrid: keypoints binned in cells over the (undistorted) image for window queries;
//  - OrbMatcher::searchByProjection: predicted positions of points matched in a window scaled by
//    the predicted pyramid level;
//  - OrbMatcher::searchForInitialization: ORB-SLAM2's window search between two frames (monocular
//    initialization);
//  - OrbMatcher::matchBruteForce: all-against-all with ratio test;
//  - RotationHistogram: rotation consistency (30 bins, keep the three largest as ORB-SLAM2's
//    ComputeThreeMaxima).
// Distances are Hamming distances of 256-bit descriptors (descriptor_distance.hpp).
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

namespace interpslam {

class FeatureGrid {
 public:
  static constexpr int kDefaultCols = 64;  // ORB-SLAM2's FRAME_GRID_COLS / ROWS
  static constexpr int kDefaultRows = 48;

  FeatureGrid() = default;
  // keypoints: usually undistorted ones; bounds: usually undistortedImageBounds(camera). Keypoints
  // outside the bounds go to the nearest border cell, so every keypoint can be found.
  FeatureGrid(const std::vector<cv::KeyPoint>& keypoints, const cv::Rect2f& bounds, int cols = kDefaultCols,
              int rows = kDefaultRows);
  void build(const std::vector<cv::KeyPoint>& keypoints, const cv::Rect2f& bounds, int cols = kDefaultCols,
             int rows = kDefaultRows);

  // Indices of the keypoints with |x_i - x| <= r and |y_i - y| <= r (a square window, as ORB-SLAM2's
  // GetFeaturesInArea) and octave in [minLevel, maxLevel] (maxLevel < 0: no upper bound), in
  // increasing index order.
  std::vector<int> featuresInArea(float x, float y, float r, int minLevel = 0, int maxLevel = -1) const;
  // The same, into a caller-owned vector (cleared first) to avoid allocations in loops.
  void featuresInArea(float x, float y, float r, int minLevel, int maxLevel, std::vector<int>& out) const;

  int size() const { return static_cast<int>(pos_.size()); }
  const cv::Point2f& position(int i) const { return pos_[i]; }
  int octave(int i) const { return octave_[i]; }
  float angle(int i) const { return angle_[i]; }
  const cv::Rect2f& bounds() const { return bounds_; }

 private:
  cv::Rect2f bounds_;
  int cols_ = 0, rows_ = 0;
  float invCellW_ = 0.f, invCellH_ = 0.f;
  std::vector<int> cellStart_;  // cols_ * rows_ + 1 offsets into cellItems_ (row-major cells)
  std::vector<int> cellItems_;
  std::vector<cv::Point2f> pos_;
  std::vector<int> octave_;
  std::vector<float> angle_;
};

// Rotation consistency: matches vote with the difference of their keypoint angles; only those in
// the three most voted bins survive, and a second/third bin with fewer than 0.1 x the votes of the
// first is not kept either.
class RotationHistogram {
 public:
  static constexpr int kBins = 30;  // 12 degrees each

  // Bin of an angle difference (degrees, any range), centred: [-6, 6) -> 0.
  static int bin(float angleDiffDeg);
  void add(float angle1Deg, float angle2Deg, int id) { bins_[bin(angle1Deg - angle2Deg)].push_back(id); }
  void clear();
  // The (up to) three kept bins, most voted first; -1 where none.
  std::array<int, 3> topBins() const;
  // Ids (as given to add) outside the kept bins, in increasing order.
  std::vector<int> inconsistent() const;

 private:
  std::array<std::vector<int>, kBins> bins_;
};

// Points predicted in a frame (the caller projects them and picks their pyramid level).
struct ProjectionQuery {
  std::vector<cv::Point2f> positions;  // predicted (undistorted) pixel positions
  std::vector<int> octaves;            // predicted pyramid levels
  cv::Mat descriptors;                 // N x 32 CV_8U, row i for point i
  std::vector<float> radiusFactors;    // optional per point (ORB-SLAM2: by viewing angle); empty = 1
  std::vector<float> angles;           // optional keypoint angles (degrees) for the rotation check
};

struct ProjectionSearchOptions {
  float radius = 1.0f;  // window half-size in level-0 pixels, x scaleFactors[octave] x radiusFactor
  int levelsBelow = 1;  // candidate octaves [octave - levelsBelow, octave + levelsAbove]
  int levelsAbove = 0;  // ORB-SLAM2: local map search uses (1, 0), last-frame search (1, 1)
  int maxDistance = 100;
  // The best must beat nnRatio x the second best when both are at the same level (ORB-SLAM2); 1: off.
  float nnRatio = 0.8f;
  bool checkOrientation = false;  // needs query.angles
};

struct BruteForceOptions {
  int maxDistance = 50;  // TH_LOW
  float nnRatio = 0.8f;  // best < nnRatio x second best
  bool checkOrientation = true;
};

class OrbMatcher {
 public:
  static constexpr int TH_HIGH = 100;
  static constexpr int TH_LOW = 50;
  static constexpr int HISTO_LENGTH = RotationHistogram::kBins;

  // matches[i] = index of the frame keypoint matched to query point i, or -1; returns the count.
  // Each frame keypoint goes to at most one point (the closest; ties to the lower index).
  // scaleFactors: the extractor's per-level scale factors. available (optional, one per frame
  // keypoint): 0 marks keypoints that must not be matched (e.g. already associated).
  static int searchByProjection(const ProjectionQuery& query, const FeatureGrid& frameGrid,
                                const cv::Mat& frameDescriptors, std::span<const float> scaleFactors,
                                const ProjectionSearchOptions& options, std::vector<int>& matches,
                                std::span<const uint8_t> available = {});

  // ORB-SLAM2's SearchForInitialization: each level-0 keypoint of frame 1 is searched among the
  // frame-2 keypoints of the same octave in a square window of half-size windowSize around
  // prevMatched[i1]; accepted when the best distance is <= TH_LOW and < nnRatio x the second best;
  // a frame-2 keypoint keeps the closest frame-1 keypoint; then the rotation check. matches12[i1] =
  // i2 or -1; prevMatched[i1] becomes the matched position. Returns the number of matches.
  static int searchForInitialization(const std::vector<cv::KeyPoint>& keypoints1, const cv::Mat& descriptors1,
                                     const FeatureGrid& grid2, const cv::Mat& descriptors2,
                                     std::vector<cv::Point2f>& prevMatched, std::vector<int>& matches12,
                                     float windowSize = 100.f, float nnRatio = 0.9f,
                                     bool checkOrientation = true);

  // All frame-1 descriptors against all frame-2 descriptors: ratio test, one-to-one (a frame-2
  // keypoint keeps its closest), rotation check. Matches sorted by queryIdx.
  static std::vector<cv::DMatch> matchBruteForce(const std::vector<cv::KeyPoint>& keypoints1,
                                                 const cv::Mat& descriptors1,
                                                 const std::vector<cv::KeyPoint>& keypoints2,
                                                 const cv::Mat& descriptors2, const BruteForceOptions& options = {});
};

}  // namespace interpslam
