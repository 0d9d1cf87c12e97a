#pragma once
// System: the SLAM pipeline for one sequence. Tracking runs on the caller's thread; local mapping
// and loop closing (with its global bundle adjustment) run on their own threads, or inline with
// `sequential` (bit-for-bit repeatable): local mapping after every frame, loop closing after every
// real frame (FrameScope).
#include <memory>
#include <optional>
#include <vector>

#include "io/settings.hpp"
#include "io/trajectory.hpp"
#include "map/map.hpp"
#include "slam/frame_gate.hpp"
#include "slam/local_mapping.hpp"
#include "slam/loop_closing.hpp"
#include "slam/tracking.hpp"

namespace interpslam {

// The options of the whole pipeline, one tree: the sensor and the threading, then each stage's own
// struct. validate() checks every branch (System's constructor calls it).
struct SystemOptions {
  bool rgbd = true;         // frames come with depth (else monocular); tracking and local mapping follow it
  bool sequential = false;  // local mapping inline after every frame (bit-for-bit repeatable)
  TrackingOptions tracking;
  LocalMappingOptions mapping;
  LoopClosingOptions loop;  // needs a vocabulary (without one no loop is detected)
  // Place recognition (Map::setVocabulary): relocalization over the whole map; nullptr: none.
  std::shared_ptr<const Vocabulary> vocabulary;
  // Throws Error naming the option (<Struct>::<field>).
  void validate() const;
};

// Presets where this project departs from ORB-SLAM2, each back to ORB-SLAM2's rules exactly:
// The reference-keyframe fallback (run --fallback orbslam2): no retry with a looser ratio, no PnP,
// no relocalization of the failed frame at once.
void useOrbSlam2Fallback(TrackingOptions& o);
// No monocular scale guards (run --mono-guards no): MonocularTriangulationOptions::enabled and
// KeyFramePolicyOptions::monoRotationKeyFrameGap off.
void useOrbSlam2MonocularRules(SystemOptions& o);
// No RGB-D far points (run --far-points no): KeyFramePolicyOptions::rgbdKeyFrameMinPoints and
// rgbdMinTrackedWithDepth off.
void useOrbSlam2RgbdKeyFrameRules(SystemOptions& o);

class System {
 public:
  System(const Settings& settings, const SystemOptions& options);
  ~System();

  // One real frame with everything tracked for it (the interpolation layer's synthesized frames and
  // attempts): loop closing does not correct the map inside it; with `sequential` it runs when the
  // outermost scope ends. track() opens one itself; nest freely, on the tracking thread.
  class FrameScope {
   public:
    explicit FrameScope(System& system);
    ~FrameScope();
    FrameScope(const FrameScope&) = delete;
    FrameScope& operator=(const FrameScope&) = delete;

   private:
    System& system_;
  };

  // image: grey or BGR; depth: CV_32F metres (RGB-D) or empty. Synthetic frames are tracked like
  // real ones but never appear in trajectory().
  FrameResult track(const cv::Mat& image, const cv::Mat& depth, double timestamp, bool synthetic = false);
  // Tracking::commitDeferredKeyFrame(), then (sequential) local mapping as after track().
  bool commitDeferredKeyFrame();
  // Waits until local mapping has processed every keyframe so far (threaded: a caller that paces
  // itself, as a live camera gives local mapping its time; sequential: nothing to wait for). Loop
  // closing and a global bundle adjustment go on.
  void waitForLocalMapping() { mapper_->runUntilIdle(); }
  // Lets local mapping and loop closing finish their queues and a running global bundle adjustment
  // (call before reading the final trajectory, outside any FrameScope).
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
  LoopClosingStats loopStats() const { return loopCloser_->stats(); }
  // The map's corrections so far and their composition since a count (Map::correctionSince): a
  // caller that keeps poses between frames carries them through.
  std::size_t mapCorrections() const;
  Similarity correctionSince(std::size_t since) const;
  std::size_t numKeyFrames() const;
  std::size_t numMapPoints() const;

 private:
  SystemOptions options_;
  std::unique_ptr<Map> map_;
  std::unique_ptr<LocalMapping> mapper_;
  FrameGate gate_;
  std::unique_ptr<LoopClosing> loopCloser_;
  std::unique_ptr<Tracking> tracking_;
};

}  // namespace interpslam
