#pragma once
// A Frame is one image as tracking sees it: ORB features (raw and undistorted keypoints, descriptors),
// for RGB-D the depth of each keypoint and its virtual right coordinate u_r = u - bf / depth, the map
// point associated with each keypoint, and the estimated pose T_cw once tracked. A frame is either
// real (a dataset timestamp) or synthetic (an interpolated image, flagged, carrying its time).
// Frames are owned by the tracking thread; only keyframes and map points are shared (see map.hpp).
#include <cstdint>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "features/orb_extractor.hpp"
#include "features/orb_matcher.hpp"
#include "geometry/pinhole_camera.hpp"
#include "geometry/right_coordinate.hpp"
#include "geometry/se3.hpp"

namespace interpslam {

class MapPoint;
class KeyFrame;

// The pyramid of an extractor, shared by every frame it made.
struct ScaleInfo {
  int levels = 8;
  float scaleFactor = 1.2f;
  float logScaleFactor = 0.182f;
  std::vector<float> scale, invScale, sigma2, invSigma2;
  static ScaleInfo fromExtractor(const OrbExtractor& e);
  int predictLevel(float maxDistance, float distance) const;  // ORB-SLAM2's PredictScale
};

// The camera as tracking needs it: intrinsics, stereo baseline x fx (RGB-D: virtual), the close
// depth threshold in metres, and the bounds of the undistorted image.
struct CameraRig {
  PinholeCamera camera;
  double bf = 0.0;
  double closeDepth = 0.0;  // metres: bf * ThDepth / fx
  cv::Rect2f bounds;
  bool rgbd = false;
};

class Frame {
 public:
  Frame() = default;
  // depth: CV_32F metres of the whole image (RGB-D) or empty (monocular).
  Frame(std::uint64_t id, double timestamp, bool synthetic, OrbFeatures features, const cv::Mat& depth,
        const ScaleInfo* scale, const CameraRig* rig);

  std::uint64_t id = 0;
  double timestamp = 0.0;
  bool synthetic = false;
  const ScaleInfo* scale = nullptr;
  const CameraRig* rig = nullptr;

  std::vector<cv::KeyPoint> keys;    // raw
  std::vector<cv::KeyPoint> keysUn;  // undistorted
  cv::Mat descriptors;               // N x 32
  std::vector<float> uRight;         // kNoRightCoordinate where no depth
  std::vector<float> depth;          // -1 where no depth
  FeatureGrid grid;
  std::vector<MapPoint*> points;     // associated map point per keypoint (nullptr: none)
  std::vector<char> outlier;         // per keypoint, set by pose optimization

  std::optional<SE3> T_cw;           // set once tracked
  KeyFrame* referenceKF = nullptr;

  int size() const { return static_cast<int>(keysUn.size()); }
  Eigen::Vector3d cameraCenter() const { return T_cw->inverse().t; }
  // World point of keypoint i from its depth (requires a pose and depth > 0).
  std::optional<Eigen::Vector3d> unproject(int i) const;
  // ORB-SLAM2's isInFrustum: projects the point with the current pose; fills the point's tracking
  // fields (trackProj*, trackScaleLevel, trackViewCos, trackInView). False when not visible.
  bool isInFrustum(MapPoint* mp, float viewingCosLimit) const;
  int countTrackedPoints() const;  // points that are set, not outliers and not bad
};

}  // namespace interpslam
