#pragma once
// Bundle adjustment of map keyframes and points through optim/bundle_adjuster: gathers the
// problem from the map, solves it, writes poses and points back and removes the observations
// that ended as outliers. Locking: with alreadyLocked=false the gather takes Map::mutex() shared,
// the solve runs unlocked, and the write-back takes it exclusive and skips what turned bad.
#include <atomic>
#include <vector>

#include "map/map.hpp"

namespace interpslam {

struct MapBundleStats {
  int keyFrames = 0, fixedKeyFrames = 0, points = 0, observations = 0, outliers = 0;
};

// Optimizes `local` keyframes and every good point they observe; `fixed` keyframes (and, with
// fixOrigin, the map's origin among the local ones) constrain it without moving. Keyframes that
// observe the points but are in neither list are added as fixed (ORB-SLAM2's local BA).
// synthesizedWeight scales the information of observations in synthesized keyframes (1: like real
// ones; 1/4: their keypoints count as half as precise).
MapBundleStats bundleAdjustKeyFrames(Map& map, const std::vector<KeyFrame*>& local,
                                     const std::vector<KeyFrame*>& fixed, int iterations, bool alreadyLocked,
                                     bool fixOrigin, bool twoPasses = false, double synthesizedWeight = 1.0);

}  // namespace interpslam
