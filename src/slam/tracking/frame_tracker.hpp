#pragma once
// FrameTracker: the pose of a frame from the frame before it, the first phase of tracking while the
// track is good. The motion model (ORB-SLAM2's TrackWithMotionModel: the last frame's points
// projected with the predicted pose, then pose optimization) and, where it fails, the reference
// keyframe (TrackReferenceKeyFrame: the reference keyframe's points matched by descriptor). Either
// must then pass the local map's inlier count (LocalMapTracker). Both read the map: the caller
// holds Map::mutex() shared.
#include <cstdint>
#include <optional>

#include "map/map.hpp"
#include "slam/tracking/frame_result.hpp"

namespace interpslam {

// The points the motion model projects into a real frame tracked right after synthesized ones.
// Union: the synthesized frame's, plus the last real frame's that it lacks (with descriptors from a
// real image). LastReal: the last real frame's only; the synthesized frames give just the predicted
// pose. Measured (docs/how-it-works.md "Monocular turns"): monocular turns lose their scale when a real frame is
// matched through the synthesized frame's points; RGB-D is more accurate with Union.
enum class AfterSynthesized { Union, LastReal };

struct FrameTrackerOptions {
  // Motion model: the projection search radius in pixels at level 0 (ORB-SLAM2: 15 for monocular
  // and RGB-D, 7 for stereo), doubled once when fewer than motionMinMatches points match (20).
  float motionSearchRadius = 15.0f;
  int motionMinMatches = 20;
  // unset: Union for RGB-D, LastReal for monocular
  std::optional<AfterSynthesized> afterSynthesized;
  // Descriptor ratio of the reference-keyframe fallback (ORB-SLAM2's TrackReferenceKeyFrame: 0.7)
  // and the looser one it retries with when fewer than referenceMinMatches matches pass (equal: no
  // retry)
  float referenceRatio = 0.7f;
  float referenceRetryRatio = 0.8f;
  int referenceMinMatches = 15;  // ORB-SLAM2: 15
  // where the pose optimized from the last frame's keeps too few inliers, the reference fallback
  // estimates it from its matches alone (PnP RANSAC)
  bool referencePnP = true;
  // With a vocabulary, match the reference keyframe's points through its direct index (ORB-SLAM2's
  // SearchByBoW) instead of against every feature of the frame. Off: on blurred sudden jumps the
  // blurred descriptors fall under other vocabulary nodes, and matching by words tracks 4 of 12
  // jumps where the whole-frame search tracks 9 (e2e TheReferenceFallbackTracksMoreSuddenJumps);
  // useOrbSlam2Fallback turns it on.
  bool referenceByWords = false;
  // inliers of the pose optimization either way needs (ORB-SLAM2: 10)
  int minInliers = 10;
  // Throws Error naming the option (FrameTrackerOptions::<field>).
  void validate() const;
};

class FrameTracker {
 public:
  // rig, scale: the tracking's camera and the pyramid of its frames (outlive this).
  FrameTracker(const FrameTrackerOptions& options, const CameraRig& rig, const ScaleInfo& scale,
               std::uint64_t seed);

  // Predicts current's pose as velocity * last's (last must have a pose) and matches the points of
  // last (and, for a real frame after synthesized ones, of lastReal: FrameTrackerOptions::
  // afterSynthesized) by projection. True when the optimized pose keeps minInliers.
  bool trackWithMotionModel(Frame& current, const Frame& last, const Frame& lastReal, const SE3& velocity,
                            FrameResult& r, const MapReadLock& lock) const;
  // Matches the reference keyframe's points by descriptor (through the vocabulary's direct index
  // when one is given, the keyframe has its bag-of-words vectors and referenceByWords; retrying
  // with the looser ratio) and optimizes the pose from last's (or the keyframe's); with
  // referencePnP, PnP on the matches where that keeps too few inliers. False without a reference
  // keyframe.
  bool trackReferenceKeyFrame(Frame& current, const Frame& last, const KeyFrame* reference,
                              const Vocabulary* vocabulary, FrameResult& r, const MapReadLock& lock) const;

 private:
  FrameTrackerOptions options_;
  const CameraRig& rig_;
  const ScaleInfo& scale_;
  std::uint64_t seed_;
};

}  // namespace interpslam
