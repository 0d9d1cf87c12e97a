#pragma once
// Fusion of duplicated map points into a keyframe (ORB-SLAM2's ORBmatcher::Fuse): each point is
// projected with the keyframe's pose, matched to the closest keypoint descriptor in a radius at its
// predicted level; where that keypoint has no point the point gains the observation, where it has
// another one the two become one. Local mapping fuses a new keyframe with its neighbours (the point
// seen more often survives); loop closing fuses the loop's points into the keyframes around the
// current one (the loop's point survives: it is the older map). The caller holds Map::mutex()
// exclusive.
#include <vector>

#include "map/map.hpp"

namespace interpslam {

struct FuseOptions {
  float radius = 3.0f;  // pixels at level 0, times the predicted level's scale factor
  // a candidate keypoint must lie within the chi-square bound of the projection (5.99, 7.8 with a
  // right coordinate; ORB-SLAM2's Fuse of local mapping) — loop fusion, whose projection comes from
  // a corrected pose, only uses the radius
  bool reprojectionCheck = true;
  // true: where the keypoint has a point already, the fused point replaces it (loop fusion);
  // false: the one with more observations survives (local mapping)
  bool givenPointWins = false;
};

// Returns the number of points fused or added.
int fusePoints(Map& map, KeyFrame* target, const std::vector<MapPoint*>& points, const FuseOptions& options,
               const MapWriteLock& lock);

}  // namespace interpslam
