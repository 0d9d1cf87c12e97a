#pragma once
// BetweenFrames: everything tracking carries from one frame to the next, in one struct, so that
// Tracking::snapshot() is a copy of it and Tracking::restore() an assignment (a member added here
// is restored with the rest). Not in it: per-frame scratch (the current frame, the local map),
// counters and reports (resets, discarded keyframes, the last keyframe's median depth, the
// relative poses, which restore() truncates), frame ids (never reused), the caller's switches
// (allowReset, deferRealKeyFrame), and the monocular initializer's reference frame.
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "map/frame.hpp"
#include "slam/tracking/frame_result.hpp"

namespace interpslam {

struct BetweenFrames {
  TrackingState tracking = TrackingState::NotInitialized;
  Frame last;      // the last frame (real or synthesized)
  Frame lastReal;  // the last real frame (last may be a synthesized frame after it)
  std::optional<SE3> velocity;       // the motion model, T_cur_last (per tracked step)
  // Rolling shutter: the last two tracked real frames' times and rotations R_cw (oldest first;
  // emptied when tracking is lost), and the angular rate between them (rad/s, camera frame: the
  // rotation vector of R_cur_prev per second) with which the next frames are corrected first
  std::vector<std::pair<double, Eigen::Matrix3d>> realRotations;
  std::optional<Eigen::Vector3d> angularRate;
  std::optional<SE3> lastKnownPose;  // T_cw of the last tracked frame (RGB-D re-initializes there)
  KeyFrame* referenceKF = nullptr;
  KeyFrame* lastKeyFrame = nullptr;
  // Real frames seen so far: the clock of ORB-SLAM2's frame-count rules (a keyframe at the latest
  // after one second of frames, no keyframe within a second of a relocalization, RGB-D
  // re-initialization after a second lost). Synthesized frames do not advance it: counted, they
  // made "a second" shorter by the number of frames synthesized per real frame.
  std::uint64_t clock = 0;
  std::uint64_t lastKeyFrameClock = 0;
  std::uint64_t lastRelocFrameId = 0, lastRelocClock = 0;
  std::uint64_t lostSince = 0;  // clock when tracking was lost
  int matchesInliers = 0;       // inliers of the last local-map step (the keyframe decision)
  // Map::corrections() that the poses above are expressed after (loop closing moves the map)
  std::size_t mapCorrections = 0;
};

}  // namespace interpslam
