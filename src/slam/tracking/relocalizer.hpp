#pragma once
// Relocalizer: the pose of a frame against keyframes it may see, without a pose prior (ORB-SLAM2's
// Relocalization, with descriptor matching against each candidate's points instead of the
// vocabulary): the frame after the track was lost, and, with relocalizeAtOnce, a frame that failed
// the motion model and the reference keyframe. It reads the map: the caller holds Map::mutex()
// shared.
#include <cstdint>

#include "map/map.hpp"
#include "slam/tracking/frame_result.hpp"

namespace interpslam {

struct RelocalizerOptions {
  // candidates tried: the reference keyframe, half as many of its best covisibles, then the most
  // recent keyframes
  int relocalizationKeyFrames = 12;
  // a frame that fails the motion model and the reference keyframe is tried against the
  // relocalization candidates at once, not declared lost
  bool relocalizeAtOnce = true;
  float ratio = 0.75f;  // descriptor ratio test (ORB-SLAM2: 0.75 in its vocabulary search)
  int minMatches = 15;  // ORB-SLAM2: 15
  int minInliers = 10;  // of the pose from PnP and optimization (ORB-SLAM2: 10 before its final checks)
  // Throws Error naming the option (RelocalizerOptions::<field>).
  void validate() const;
};

class Relocalizer {
 public:
  Relocalizer(const RelocalizerOptions& options, const Map& map, std::uint64_t seed);

  // Tries current against each candidate in turn; on the first that gives a pose, current keeps it
  // and its inlier associations, r.matches the inliers. Returns that keyframe (nullptr: none).
  KeyFrame* relocalize(Frame& current, KeyFrame* reference, FrameResult& r, const MapReadLock& lock) const;

  const RelocalizerOptions& options() const { return options_; }

 private:
  RelocalizerOptions options_;
  const Map& map_;
  std::uint64_t seed_;
};

}  // namespace interpslam
