#pragma once
// What tracking reports for one frame (FrameResult), and the state it is in (TrackingState).
#include <cstdint>
#include <optional>

#include "geometry/se3.hpp"

namespace interpslam {

enum class TrackingState { NotInitialized, Ok, Lost };
const char* toString(TrackingState s);

// What happened to one frame.
struct FrameResult {
  std::uint64_t frameId = 0;
  double timestamp = 0.0;
  bool synthetic = false;
  TrackingState state = TrackingState::NotInitialized;
  bool tracked = false;           // has a pose from this frame's tracking
  std::optional<SE3> T_cw;
  int keypoints = 0;
  int matches = 0;                // map point matches before the final optimization
  int inliers = 0;                // inliers after tracking the local map
  // Where the matches come from (the local-map step; 0 when it did not run):
  int localKeyFrames = 0;         // keyframes of the local map
  int inView = 0;                 // local-map points that project into the frame (matched or not)
  int inliersFromSynthesized = 0; // inliers whose point a synthesized keyframe made (or refers to)
  double inlierAgeMedian = -1;    // median age of the inliers' points (seconds since their keyframe), -1 none
  bool researched = false;        // few inliers: the local map was searched again around the pose (LocalMapTrackerOptions)
  bool motionModelUsed = false;
  bool newKeyFrame = false;
  bool relocalized = false;
  bool referenceFallback = false; // the reference-keyframe fallback ran (the motion model failed or had no velocity)
  bool referenceByWords = false;  // ... and matched through the vocabulary's direct index
  bool referenceRetry = false;    // the reference-keyframe fallback retried with the looser ratio
  bool referencePnP = false;      // ... and its pose came from PnP on its matches
  bool rescued = false;           // failed both, tracked against the relocalization candidates at once
  bool placeRelocalized = false;  // relocalized (or rescued) against a keyframe of the place index
  int placeCandidates = 0;        // place-index candidates tried
  bool initialized = false;       // the map was (re)initialized on this frame
  bool reset = false;             // the map was reset on this frame
  double extractMs = 0.0, trackMs = 0.0;
};

}  // namespace interpslam
