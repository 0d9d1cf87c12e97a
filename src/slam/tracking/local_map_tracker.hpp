#pragma once
// LocalMapTracker: the last phase of tracking a frame that has a pose (ORB-SLAM2's TrackLocalMap):
// the local map (the keyframes that see the frame's points, their best covisibles, children and
// parents, and their points), a projection search of its points, a final pose optimization and
// the inlier count that decides whether the frame is tracked. It reads the map and writes the
// points' tracking fields: the caller holds Map::mutex() shared (map.hpp).
#include <vector>

#include "map/map.hpp"
#include "slam/tracking/frame_result.hpp"

namespace interpslam {

struct LocalMapTrackerOptions {
  int maxKeyFrames = 80;           // of the local map (ORB-SLAM2: 80)
  int covisiblesPerKeyFrame = 10;  // best covisibles looked at per keyframe of the local map (ORB-SLAM2: 10)
  float viewingCosLimit = 0.5f;    // a point is searched within 60 degrees of its mean view (ORB-SLAM2: 0.5)
  // projection search radius in pixels at level 0: RGB-D, monocular, and for the frame right after
  // a relocalization (ORB-SLAM2: 3 with depth, 1 without, 5 after a relocalization), times
  // radiusFactorFrontal where the point is seen nearly head-on (view cosine above frontalViewCos),
  // else radiusFactorOblique
  float searchRadiusRgbd = 3.0f;
  float searchRadiusMono = 1.0f;
  float searchRadiusAfterRelocalization = 5.0f;
  float frontalViewCos = 0.998f;
  float radiusFactorFrontal = 2.5f;
  float radiusFactorOblique = 4.0f;
  float nnRatio = 0.8f;  // ORB-SLAM2: 0.8
  // inliers a frame needs to be tracked, and within a second of a relocalization (ORB-SLAM2: 30, 50)
  int minInliers = 30;
  int minInliersAfterRelocalization = 50;
  // Where fewer than this fraction of the matched map points are inliers of the pose optimized
  // from them, the outliers are dropped and the local map is searched again around that pose, and
  // the pose optimized once more (0: never; ORB-SLAM2 searches once).
  float researchInlierRatio = 0.4f;
  // Throws Error naming the option (LocalMapTrackerOptions::<field>).
  void validate() const;
};

class LocalMapTracker {
 public:
  // rig, scale: the tracking's camera and the pyramid of its frames (outlive this).
  LocalMapTracker(const LocalMapTrackerOptions& options, const CameraRig& rig, const ScaleInfo& scale);

  // current has a pose and associations. The keyframe that shares the most points with current
  // becomes reference (and current.referenceKF). justRelocalized: current comes right after a
  // relocalization (the wider search); afterRelocalization: within a second of one (more inliers
  // needed). r.inliers: the inliers that count. True when current is tracked.
  bool track(Frame& current, KeyFrame*& reference, bool justRelocalized, bool afterRelocalization,
             FrameResult& r, const MapReadLock& lock);
  // Forgets the local map (tracking reset).
  void reset();

 private:
  void update(Frame& current, KeyFrame*& reference, const MapReadLock& lock);
  // countVisible: the frame's view of the points counts for their culling statistics (the first
  // search of a real frame; not a second search of the same frame)
  int search(Frame& current, bool justRelocalized, bool countVisible, int& inView, const MapReadLock& lock);

  LocalMapTrackerOptions options_;
  const CameraRig& rig_;
  const ScaleInfo& scale_;
  // the local map of the frame being tracked
  std::vector<KeyFrame*> keyFrames_;
  std::vector<MapPoint*> points_;
};

}  // namespace interpslam
