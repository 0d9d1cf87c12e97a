#pragma once
// Hand-built frames, keyframes and map points for unit tests of the map and slam layers: a grid of
// keypoints with distinct descriptors, no image.
#include <utility>
#include <vector>

#include "map/map.hpp"

namespace interpslam::test {

class HandBuiltMap {
 public:
  // rgbd: keypoints get a depth of 2 m (an RGB-D observation counts twice in MapPoint::numObservations).
  explicit HandBuiltMap(bool rgbd = false);
  HandBuiltMap(const HandBuiltMap&) = delete;
  HandBuiltMap& operator=(const HandBuiltMap&) = delete;

  // A frame of n keypoints on a grid (n <= 300), at pose T_cw.
  Frame frame(int n = 100, const SE3& T_cw = SE3()) const;
  KeyFrame* keyFrame(int n = 100, const SE3& T_cw = SE3()) { return map.createKeyFrame(frame(n, T_cw)); }
  // A point seen by each (keyframe, keypoint index) given.
  MapPoint* point(const std::vector<std::pair<KeyFrame*, int>>& seenBy);
  // `count` points, the k-th seen by keypoint firstA + k of a and firstB + k of b.
  std::vector<MapPoint*> shared(KeyFrame* a, int firstA, KeyFrame* b, int firstB, int count);

  Map map;
  ScaleInfo scale;
  CameraRig rig;
  bool rgbd;

 private:
  mutable std::uint64_t nextFrameId_ = 0;
};

}  // namespace interpslam::test
