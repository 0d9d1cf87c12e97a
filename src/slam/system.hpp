#pragma once
// System: the SLAM pipeline for one sequence. Tracking runs on the caller's thread; local mapping
// runs on its own thread, or inline after every frame with `sequential` (bit-for-bit repeatable).
#include <memory>
#include <optional>
#include <vector>

#include "io/settings.hpp"
#include "io/trajectory.hpp"
#include "map/map.hpp"
#include "slam/local_mapping.hpp"
#include "slam/tracking.hpp"

namespace interpslam {

struct SystemOptions {
  bool rgbd = true;
  bool sequential = false;
  std::uint64_t seed = 0;
  bool syntheticKeyFrames = true;  // Interpolation.allowKeyframes
  float referenceRetryRatio = TrackingOptions{}.referenceRetryRatio;  // see TrackingOptions
  bool referencePnP = TrackingOptions{}.referencePnP;
  bool relocalizeAtOnce = TrackingOptions{}.relocalizeAtOnce;
  // unset: Union for RGB-D, LastReal for monocular (see AfterSynthesized)
  std::optional<AfterSynthesized> afterSynthesized;
  // Monocular scale guards (MonocularTriangulationOptions, TrackingOptions::monoRotationKeyFrameGap);
  // false: ORB-SLAM2's rules exactly
  bool monocularScaleGuards = true;
  // RGB-D keyframes beyond ThDepth (TrackingOptions::rgbdKeyFrameMinPoints, rgbdMinTrackedWithDepth);
  // false: ORB-SLAM2's rules exactly
  bool rgbdFarPoints = true;
  // LocalMappingOptions::synthesizedObservationWeight
  double synthesizedObservationWeight = LocalMappingOptions{}.synthesizedObservationWeight;
};

class System {
 public:
  System(const Settings& settings, const SystemOptions& options);
  ~System();

  // image: grey or BGR; depth: CV_32F metres (RGB-D) or empty. Synthetic frames are tracked like
  // real ones but never appear in trajectory().
  FrameResult track(const cv::Mat& image, const cv::Mat& depth, double timestamp, bool synthetic = false);
  // Tracking::commitDeferredKeyFrame(), then (sequential) local mapping as after track().
  bool commitDeferredKeyFrame();
  // Lets local mapping finish its queue (call before reading the final trajectory).
  void finish();

  // T_wc of every tracked real frame, from its reference keyframe's final pose.
  Trajectory trajectory() const;
  // T_wc of every keyframe still in the map (real frames only), sorted by time.
  Trajectory keyFrameTrajectory() const;
  // Every keyframe still in the map (synthesized ones too), sorted by time, with the median depth
  // of its points now (after local bundle adjustment): a scale trace that needs no ground truth.
  struct KeyFrameDepth {
    double timestamp;
    bool synthetic;
    double medianDepth;  // -1: no points
  };
  std::vector<KeyFrameDepth> keyFrameMedianDepths() const;
  // Scale check of a monocular map against measured depth (e.g. the depth images of an RGB-D
  // dataset that runs monocular): the median over the last keyframe's points of their depth in
  // that keyframe divided by the measured depth at the keypoint (depthMetres: CV_32F, the image the
  // keyframe was made from, in raw pixel coordinates). Map units per metre: constant when the map
  // keeps its scale. Unset with fewer than minSamples points that have a measured depth.
  std::optional<double> lastKeyFrameDepthScale(const cv::Mat& depthMetres, int minSamples = 20) const;

  const Map& map() const { return *map_; }
  const Tracking& tracking() const { return *tracking_; }
  Tracking& tracking() { return *tracking_; }
  LocalMappingStats mappingStats() const { return mapper_->stats(); }
  std::size_t numKeyFrames() const;
  std::size_t numMapPoints() const;

 private:
  SystemOptions options_;
  std::unique_ptr<Map> map_;
  std::unique_ptr<LocalMapping> mapper_;
  std::unique_ptr<Tracking> tracking_;
};

}  // namespace interpslam
