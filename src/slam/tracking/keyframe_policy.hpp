#pragma once
// KeyFramePolicy: whether a tracked frame becomes a keyframe (ORB-SLAM2's NeedNewKeyFrame, counted
// in real frames: BetweenFrames::clock) and making it (CreateNewKeyFrame: RGB-D keyframes get new
// points from their depth), handed to local mapping.
//
// Locking: needed() takes Map::mutex() shared itself for what it reads of the map; create() runs
// under the caller's exclusive lock (MapWriteLock).
#include <cstdint>

#include "map/map.hpp"
#include "slam/tracking/between_frames.hpp"

namespace interpslam {

class LocalMapping;

struct KeyFramePolicyOptions {
  bool syntheticKeyFrames = true;  // may synthesized frames become keyframes (Interpolation.allowKeyframes)
  // RGB-D: may a synthesized keyframe add map points unprojected from its own depth? No by default:
  // its keypoints lie on an interpolated image and its depth is warped, so such points are
  // invented geometry (measured: blurred spin 0.10 rad/frame, adaptive, 12 seeds 0.060 -> 0.041 m).
  // A synthesized keyframe still joins the covisibility graph and bundle adjustment, and local
  // mapping triangulates points between it and real keyframes, checked in both.
  bool syntheticKeyFramePoints = false;
  // Monocular: while the camera has moved less than monoTranslationRatio of the last keyframe's
  // median depth since it, the next keyframe waits monoRotationKeyFrameGap real frames (0: never;
  // ORB-SLAM2's minimum is 0 frames, but its busy mapper spaces keyframes in practice, and a
  // sequential run would otherwise make nearly every frame of a turn a keyframe, each triangulating
  // against the last with no baseline; docs/how-it-works.md "Monocular scale guards").
  int monoRotationKeyFrameGap = 3;
  double monoTranslationRatio = 0.02;
  // RGB-D where the scene lies beyond ThDepth (walls 4-9 m away; docs/how-it-works.md "RGB-D keyframes beyond ThDepth").
  // ORB-SLAM2 gives a new keyframe a point for every keypoint closer than ThDepth but, beyond it,
  // only until rgbdKeyFramePoints (100) keypoints are counted, and asks for a keyframe when fewer
  // than 100 close points are tracked. With far walls a fast turn then adds about 100 points a
  // keyframe, and keyframes stop once the reference keyframe's points are too young to count (seen
  // by < 3 keyframes), so the map falls behind the camera turning into unseen space (measured:
  // sustained bursts of 0.10 rad/frame in a room twice as wide, every policy lost 15-30 frames into
  // each burst). Here a new keyframe also takes far points, nearest first, until it holds this many
  // map points (0: ORB-SLAM2's rule; where the frame tracks that many already, nothing changes)...
  int rgbdKeyFrameMinPoints = 300;
  // ... and a keyframe is needed when fewer than this many map points with a depth are tracked while
  // more than untrackedCloseMin keypoints with a depth are not: ORB-SLAM2's close-point rule at any
  // depth (0: off).
  int rgbdMinTrackedWithDepth = 100;

  // ORB-SLAM2's rules. RGB-D: a keyframe is needed when fewer than trackedCloseMin close points are
  // tracked while more than untrackedCloseMin are not...
  int trackedCloseMin = 100;
  int untrackedCloseMin = 70;
  // ... and the points a new RGB-D keyframe takes beyond ThDepth are counted up to this many.
  int rgbdKeyFramePoints = 100;
  // A keyframe needs fewer tracked inliers than this fraction of the reference keyframe's points
  // (seen by 3 keyframes or more; 2 while the map holds 2 or fewer): RGB-D, monocular, and while
  // the map holds a single keyframe; RGB-D also asks for one below refRatioLow whatever the timing.
  double refRatioRgbd = 0.75;
  double refRatioMono = 0.9;
  double refRatioFirstKeyFrame = 0.4;
  double refRatioLow = 0.25;
  int referenceMinObservations = 3;
  // ... and more than this many inliers.
  int minInliers = 15;
  // Real frames a keyframe waits at least after the last one (ORB-SLAM2's mMinFrames).
  int minFrames = 0;
  // RGB-D, local mapping busy: a keyframe is still made while its queue holds fewer than this.
  int maxQueuedWhileBusy = 3;
  // Throws Error naming the option (KeyFramePolicyOptions::<field>).
  void validate() const;
};

class KeyFramePolicy {
 public:
  // rig: the tracking's camera (outlives this); maxFrames: real frames in a second (ORB-SLAM2's
  // mMaxFrames, the settings' fps).
  KeyFramePolicy(const KeyFramePolicyOptions& options, const CameraRig& rig, int maxFrames, Map& map,
                 LocalMapping& mapper);

  // Should the tracked frame current (outliers dropped) become a keyframe? s: the between-frame
  // state (clocks, reference and last keyframe, the local map's inliers). Where local mapping is
  // busy it asks it to interrupt its bundle adjustment (ORB-SLAM2). Takes Map::mutex() shared itself.
  bool needed(const Frame& current, const BetweenFrames& s) const;

  struct Made {
    KeyFrame* keyFrame;
    double medianDepth;  // of its points when made (KeyFrame::sceneMedianDepth)
  };
  // Makes current a keyframe (current.referenceKF: it) with, for RGB-D, new points from its depth,
  // and hands it to local mapping.
  Made create(Frame& current, const MapWriteLock& lock);

  int maxFrames() const { return maxFrames_; }

 private:
  KeyFramePolicyOptions options_;
  const CameraRig& rig_;
  int maxFrames_;
  Map& map_;
  LocalMapping& mapper_;
};

}  // namespace interpslam
