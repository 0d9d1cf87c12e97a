#pragma once
// Tracking (ORB-SLAM2's Tracking, per frame on the caller's thread): ORB extraction, then a state
// machine over the phases in slam/tracking/:
//   NotInitialized -> Initializer (RGB-D: the first frame with enough depth; monocular: two-view
//                     H/F initialization, retried until it succeeds) -> Ok
//   Ok             -> FrameTracker (the constant-velocity motion model with projection search,
//                     falling back to the reference keyframe: descriptor matching against its map
//                     points, pose-only optimization), and where both fail the Relocalizer at once
//   Lost           -> Relocalizer against recent keyframes (or a reset when the map is too young to
//                     keep, or RGB-D after a second lost: then a mature map is archived for loop
//                     closing to merge back when the camera sees it again)
// then LocalMapTracker (the local map, the inlier count that decides the frame) and KeyFramePolicy
// (the keyframe decision and making it). Tracking loss is a state: counted, reported, recovered.
//
// Call order for a caller that tries frames and may go back (InterpolatingTracker):
//   snap = snapshot(); setAllowReset(false); setDeferRealKeyFrame(true);
//   track(...) ...                      // an attempt (synthesized frames, then the real one)
//   restore(snap) and try again, or     // takes the attempt's keyframes out of the map
//   commitDeferredKeyFrame();           // right after the accepted real frame's track()
//   setAllowReset(true); setDeferRealKeyFrame(false);
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "features/orb_extractor.hpp"
#include "geometry/rolling_shutter.hpp"
#include "io/settings.hpp"
#include "map/frame.hpp"
#include "map/map.hpp"
#include "slam/tracking/between_frames.hpp"
#include "slam/tracking/frame_result.hpp"
#include "slam/tracking/frame_tracker.hpp"
#include "slam/tracking/initializer.hpp"
#include "slam/tracking/keyframe_policy.hpp"
#include "slam/tracking/local_map_tracker.hpp"
#include "slam/tracking/relocalizer.hpp"

namespace interpslam {

class LocalMapping;

// The thresholds of tracking: one struct per phase. Tracking validates them when it is made.
struct TrackingOptions {
  std::uint64_t seed = 0;  // RANSAC (two-view initialization, PnP)
  // A map of at most this many keyframes is reset when tracking is lost (ORB-SLAM2: 5).
  int youngMapKeyFrames = 5;
  InitializerOptions initializer;
  FrameTrackerOptions frame;
  RelocalizerOptions relocalizer;
  LocalMapTrackerOptions localMap;
  KeyFramePolicyOptions keyFrames;
  // Estimate the rolling shutter's readout while tracking, from the settings' Camera.readoutTime
  // (`run --readout-time auto`; geometry/rolling_shutter.hpp ReadoutEstimator)
  bool estimateReadout = false;
  // An estimated readout below this (seconds) is not corrected: the estimate's spread on a global
  // shutter (0-1.5 ms on the renders of docs/measurements.md "Rolling shutter"), whose correction
  // would only perturb the run
  double minEstimatedReadout = 0.003;
  // Throws Error naming the option (TrackingOptions::<field> or <Phase>Options::<field>).
  void validate() const;
};

class Tracking {
 public:
  // rgbd: frames come with depth (else monocular).
  Tracking(const Settings& settings, bool rgbd, const TrackingOptions& options, Map& map,
           LocalMapping& mapper);
  ~Tracking();

  // image: CV_8UC1 or BGR; depth: CV_32F metres (RGB-D) or empty.
  FrameResult track(const cv::Mat& image, const cv::Mat& depth, double timestamp, bool synthetic);

  TrackingState state() const { return state_.tracking; }
  // The rolling shutter's readout corrected for now (Camera.readoutTime, or the estimate so far)
  double readoutTime() const { return readoutTime_; }
  // With estimateReadout: each step of the estimate, as (timestamp of the frame that made it,
  // estimate s; corrected for when at least TrackingOptions::minEstimatedReadout)
  const std::vector<std::pair<double, double>>& readoutTrace() const { return readoutTrace_; }
  const CameraRig& rig() const { return rig_; }
  const ScaleInfo& scaleInfo() const { return scale_; }
  // The last frame's pose (if tracked) and the motion model's velocity T_cur_last (if any).
  std::optional<SE3> lastPose() const { return state_.last.T_cw; }
  std::optional<SE3> velocity() const { return state_.velocity; }
  // Replaces the motion model's velocity (per tracked step), e.g. scaled to the step of a
  // synthesized frame.
  void setVelocity(const std::optional<SE3>& v) { state_.velocity = v; }

  // Poses of every frame that was tracked, relative to its reference keyframe (ORB-SLAM2 keeps
  // them so that later map refinements reach the trajectory); T_cw = T_c_ref * ref->T_cw.
  struct RelativePose {
    std::uint64_t frameId;
    double timestamp;
    bool synthetic;
    KeyFrame* reference;
    SE3 T_c_ref;
  };
  const std::vector<RelativePose>& relativePoses() const { return relative_; }

  // Median depth of the points of the keyframe made last, when it was made (ORB-SLAM2's
  // ComputeSceneMedianDepth; -1 before the first). In map units: for monocular a trace of the map's
  // scale over time that needs no ground truth (the scene's depth changes slowly in most sequences).
  double lastKeyFrameMedianDepth() const { return lastKeyFrameMedianDepth_; }
  const KeyFrame* lastKeyFrame() const { return state_.lastKeyFrame; }

  std::uint64_t resets() const { return resets_; }
  // Of those, the resets that archived the map instead of dropping it (Map::archive).
  std::uint64_t mapsArchived() const { return archived_; }
  // Keyframes taken out again by restore() (made during an attempt that the caller threw away).
  std::uint64_t discardedKeyFrames() const { return discardedKeyFrames_; }

  // Tracking state between frames, so that a caller can try a frame (or a run of synthesized
  // frames and the frame) and go back when the attempt fails: the between-frame state (a copy),
  // and where the relative poses and the map's keyframes and points stood. Restoring takes the
  // keyframes made since the snapshot out of the map again (a synthesized frame's with
  // syntheticKeyFrames, or a real frame's whose pose the caller refused), with the points made
  // since; older points only lose those observations. What local mapping already did with them
  // (bundle adjustment of their neighbours) stays.
  struct Snapshot {
    BetweenFrames state;
    std::size_t relativeCount;
    std::uint64_t keyFramesCreated, pointsCreated;
  };
  Snapshot snapshot() const;
  void restore(const Snapshot& s);
  // While false, a failed frame does not reset the map (the caller may retry it).
  void setAllowReset(bool allow) { allowReset_ = allow; }
  // While true, a real frame that should become a keyframe does not make it at once: the caller
  // first decides whether it believes the frame's pose, then calls commitDeferredKeyFrame() (right
  // after that frame's track(), before any other) or restores a snapshot, which drops it.
  void setDeferRealKeyFrame(bool defer) { deferRealKeyFrame_ = defer; }
  // Makes the keyframe the last real frame deferred; false when there was none.
  bool commitDeferredKeyFrame();

 private:
  Frame makeFrame(const cv::Mat& image, const cv::Mat& depth, double timestamp, bool synthetic, double& extractMs);
  // The phases of track(): the first map; the pose from the last frame or the keyframes, then the
  // local map (true: tracked); what a tracked and a failed frame leave.
  void initialize(FrameResult& r);
  bool locate(FrameResult& r);
  void accept(FrameResult& r);
  void lose(FrameResult& r);
  // lost: the track was lost before this frame (else: the frame failed both the motion model and
  // the reference keyframe, and is tried at once)
  bool relocalize(FrameResult& r, bool lost, const MapReadLock& lock);
  // Makes the current frame a keyframe (KeyFramePolicy::create) and keeps it as the reference.
  void makeKeyFrame(const MapWriteLock& lock);
  // Appends the current frame's pose relative to its reference keyframe (takes the map lock shared).
  void recordRelativePose();
  // Points of the last frames that local mapping replaced (fused) since: their survivors.
  void checkReplacedInLastFrames(const MapReadLock& lock);
  // archive: set the map aside (Map::archive) instead of dropping it.
  void reset(bool archive = false);
  // Carries the poses kept between frames through the map's corrections since the last frame
  // (loop closing, Map::correctionSince).
  void followMapCorrections();
  // After a real frame: state_.realRotations and state_.angularRate from it and the last real frame.
  void updateAngularRate();
  // The angular rate (rad/s) from the oldest remembered real frame (two back) to the current
  // frame at its pose; none without a pose or a remembered frame.
  std::optional<Eigen::Vector3d> rateToCurrent() const;
  // Rolling shutter, after the current frame's pose is found: its keypoints corrected again at
  // rateToCurrent(), the pose optimized again (twice at most); kept unless the inliers fall below
  // 90 % of the first pose's.
  void refineRollingShutter(FrameResult& r, const MapReadLock& lock);

  Settings settings_;
  TrackingOptions options_;
  Map& map_;
  LocalMapping& mapper_;
  OrbExtractor extractor_;
  OrbExtractor initExtractor_;  // monocular initialization uses twice the features (ORB-SLAM2)
  ScaleInfo scale_, initScale_;
  CameraRig rig_;
  int maxFrames_ = 30;  // real frames in a second (the settings' fps): ORB-SLAM2's mMaxFrames

  // the phases (their thresholds: options_)
  Initializer initializer_;
  FrameTracker frameTracker_;
  Relocalizer relocalizer_;
  LocalMapTracker localMapTracker_;
  KeyFramePolicy keyFramePolicy_;

  BetweenFrames state_;  // carried from frame to frame; snapshot() copies it, restore() assigns it
  Frame current_;        // the frame being tracked
  // Rolling shutter: the current frame's undistorted keypoints before the correction and their sensor rows
  std::vector<cv::KeyPoint> uncorrectedKeysUn_;
  std::vector<float> keyRows_;
  int imageRows_ = 0;
  double readoutTime_ = 0.0;  // the readout corrected for (settings, or the estimate so far)
  ReadoutEstimator readoutEstimator_;
  std::vector<std::pair<double, double>> readoutTrace_;
  bool readoutCorrecting_ = false;  // an estimate has reached TrackingOptions::minEstimatedReadout
  void feedReadoutEstimate(const MapReadLock& lock);  // a real frame's inliers, with estimateReadout
  std::uint64_t nextFrameId_ = 0;
  std::vector<RelativePose> relative_;
  std::uint64_t resets_ = 0, archived_ = 0;
  std::uint64_t discardedKeyFrames_ = 0;
  double lastKeyFrameMedianDepth_ = -1.0;
  bool allowReset_ = true;
  bool deferRealKeyFrame_ = false, pendingKeyFrame_ = false;
};

}  // namespace interpslam
