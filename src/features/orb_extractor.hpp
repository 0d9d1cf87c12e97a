#pragma once
// ORB features as ORB-SLAM2 extracts them: a scale pyramid, FAST on ~30 px cells (iniThFAST, falling
// back to minThFAST in cells where nothing was found), a quadtree that spreads each level's share of
// nFeatures evenly over the image, intensity-centroid orientation and 256-bit steered BRIEF computed
// on a Gaussian-blurred (7x7, sigma 2) copy of each level.
//
// Keypoints come back level by level (octave in kp.octave), with coordinates in level-0 pixels,
// kp.size = 31 * scale, kp.angle in degrees [0, 360) and kp.response the FAST score. Descriptors are
// an N x 32 CV_8U matrix, row i describing keypoint i. The same image always gives the same output.
//
// An OrbExtractor reuses its pyramid and scratch buffers between calls, so one object must not be
// used from two threads at once (use one extractor per thread).
#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "geometry/pinhole_camera.hpp"
#include "io/settings.hpp"

namespace interpslam {

// One BRIEF test: bit = I(x1, y1) < I(x2, y2), offsets from the keypoint in the unrotated frame.
struct OrbTestPair {
  int8_t x1, y1, x2, y2;
};

// The 256 point-pair tests, generated once from a fixed seed with our own PRNG (no libm calls, no
// std distributions), so the pattern is bit-identical on every platform and vocabularies stay valid.
// All points lie in the disc of radius 15 (inside the 31x31 patch).
const std::array<OrbTestPair, 256>& orbPattern();

// Features of one image: raw keypoints, the same keypoints at undistorted coordinates (equal to the
// raw ones without distortion) and the descriptors.
struct OrbFeatures {
  std::vector<cv::KeyPoint> keypoints;
  std::vector<cv::KeyPoint> keypointsUn;
  cv::Mat descriptors;  // N x 32 CV_8U
};

class OrbExtractor {
 public:
  static constexpr int kPatchSize = 31;
  static constexpr int kHalfPatch = 15;
  static constexpr int kEdgeThreshold = 19;  // keypoints keep this far from a level's border
  static constexpr int kCellSize = 30;

  // Throws Error for nFeatures < 1, scaleFactor <= 1 (when nLevels > 1), nLevels < 1 or FAST
  // thresholds outside [1, 255].
  explicit OrbExtractor(const OrbSettings& settings = {});

  // image: CV_8UC1 (or CV_8UC3/CV_8UC4 BGR(A), converted to grey). Throws Error for an empty image
  // or another type. An image too small for the border gives no keypoints.
  void extract(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors);

  // extract() plus undistorted keypoints (PinholeCamera::undistortPoints).
  OrbFeatures extract(const cv::Mat& image, const PinholeCamera& camera);

  const OrbSettings& settings() const { return settings_; }
  int levels() const { return settings_.nLevels; }
  float scaleFactor() const { return static_cast<float>(settings_.scaleFactor); }
  const std::vector<float>& scaleFactors() const { return scale_; }         // scaleFactor^level
  const std::vector<float>& inverseScaleFactors() const { return invScale_; }
  const std::vector<float>& levelSigma2() const { return sigma2_; }         // scale^2
  const std::vector<float>& inverseLevelSigma2() const { return invSigma2_; }
  const std::vector<int>& featuresPerLevel() const { return featuresPerLevel_; }
  // The pyramid of the last extract() call (level 0 is the grey input).
  const std::vector<cv::Mat>& pyramid() const { return pyramid_; }

 private:
  struct QuadNode {
    float x0, y0, x1, y1;
    int begin, end;  // range in LevelWork::order
    int count() const { return end - begin; }
  };
  struct LevelWork {
    cv::Mat blurred;
    std::vector<QuadNode> nodes, next;
    std::vector<int> byCount;
    std::vector<uint8_t> removed;
    std::vector<cv::KeyPoint> candidates;
    std::vector<cv::KeyPoint> cellScratch;
    std::vector<uint8_t> cellOccupied;
    std::vector<int> order;
    std::vector<cv::KeyPoint> keypoints;  // level coordinates until the final copy
    std::vector<uint8_t> descriptors;     // keypoints.size() * 32
  };

  void buildPyramid(const cv::Mat& grey);
  void processLevel(int level);
  void detect(int level, LevelWork& w) const;
  void distribute(int level, LevelWork& w) const;

  OrbSettings settings_;
  std::vector<float> scale_, invScale_, sigma2_, invSigma2_;
  std::vector<int> featuresPerLevel_;
  std::vector<int> umax_;  // circular patch: |u| <= umax_[|v|]
  std::vector<cv::Mat> pyramid_;
  cv::Mat greyBuffer_;
  std::vector<LevelWork> work_;
};

// Keypoints with undistorted coordinates (everything else copied). Identity without distortion.
std::vector<cv::KeyPoint> undistortKeyPoints(const std::vector<cv::KeyPoint>& keypoints,
                                             const PinholeCamera& camera);

// Bounds of the undistorted image (ORB-SLAM2's ComputeImageBounds): the box around the undistorted
// image corners; the plain image rectangle without distortion. Use it to build a FeatureGrid.
cv::Rect2f undistortedImageBounds(const PinholeCamera& camera);

}  // namespace interpslam
