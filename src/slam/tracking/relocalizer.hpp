#pragma once
// Relocalizer: the pose of a frame against keyframes it may see, without a pose prior: the frame
// after the track was lost, and, with relocalizeAtOnce, a frame that failed the motion model and the
// reference keyframe. Two kinds of candidates:
//  - recent: the reference keyframe, its covisibles and the most recent keyframes, matched by
//    descriptor against each candidate's points (ratio test over the whole frame);
//  - place: ORB-SLAM2's Relocalization over the whole map, where the map has a vocabulary: the
//    place index's candidates (slam/place_recognition), matched through the vocabulary's direct
//    index (vocabulary/bow_matcher), PnP RANSAC, pose optimization, a projection search of the
//    candidate's other points where too few inliers remain, and placeMinInliers to accept (the
//    recent keyframes accept minInliers: they are where the camera just was, these may be anywhere).
// A lost track tries place first (the camera may be anywhere), a frame that has just failed tries
// recent first (it most likely is near). It reads the map: the caller holds Map::mutex() shared.
#include <cstdint>
#include <set>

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
  // place candidates: the ratio of the bag-of-words matching and the inliers a pose needs
  // (ORB-SLAM2: 0.75 and 50), and the projection search that adds the candidate's other points
  float placeRatio = 0.75f;
  int placeMinInliers = 50;
  float placeSearchRadius = 10.0f;  // level-0 pixels (ORB-SLAM2: 10)
  // Throws Error naming the option (RelocalizerOptions::<field>).
  void validate() const;
};

class Relocalizer {
 public:
  Relocalizer(const RelocalizerOptions& options, const Map& map, std::uint64_t seed);

  // Tries current against each candidate in turn; on the first that gives a pose, current keeps it
  // and its inlier associations, r.matches the inliers (r.placeRelocalized when a place candidate
  // gave it; r.placeCandidates counts those tried). lost: the track was lost before this frame.
  // Returns that keyframe (nullptr: none).
  KeyFrame* relocalize(Frame& current, KeyFrame* reference, bool lost, FrameResult& r,
                       const MapReadLock& lock) const;

  const RelocalizerOptions& options() const { return options_; }

 private:
  KeyFrame* byRecent(Frame& current, KeyFrame* reference, std::set<KeyFrame*, ById>& tried, FrameResult& r,
                     const MapReadLock& lock) const;
  KeyFrame* byPlace(Frame& current, const std::set<KeyFrame*, ById>& tried, FrameResult& r,
                    const MapReadLock& lock) const;

  RelocalizerOptions options_;
  const Map& map_;
  std::uint64_t seed_;
};

}  // namespace interpslam
