#pragma once
// A KeyFrame: a frame kept in the map. It keeps the frame's features (immutable after creation),
// its pose, the map points it observes, its covisibility links (weight = shared map points, kept
// when >= 15, or the strongest one) and its place in the spanning tree. Mutable state is guarded
// by Map::mutex() (see map.hpp).
#include <cstdint>
#include <map>
#include <set>
#include <vector>

#include "map/frame.hpp"
#include "map/map_point.hpp"
#include "vocabulary/vocabulary.hpp"

namespace interpslam {

class KeyFrame {
 public:
  KeyFrame(std::uint64_t id, const Frame& frame);

  const std::uint64_t id;
  const std::uint64_t frameId;
  const double timestamp;
  const bool synthetic;
  const ScaleInfo* const scale;
  const CameraRig* const rig;

  // features (immutable)
  const std::vector<cv::KeyPoint> keysUn;
  const cv::Mat descriptors;
  const std::vector<float> uRight, depth;
  const FeatureGrid grid;
  // bag-of-words vectors of the descriptors (empty without a vocabulary): written once by
  // Map::createKeyFrame before the keyframe is published, read-only after. The direct index groups
  // the features by their node kBowLevelsUp above the leaves (ORB-SLAM2: 4 of 6; here of 5).
  static constexpr int kBowLevelsUp = 3;
  BowVector bow;
  FeatureVector bowFeatures;

  // --- guarded by Map::mutex()
  SE3 T_cw;
  std::vector<MapPoint*> points;  // per keypoint
  std::map<KeyFrame*, int, ById> connections;
  std::vector<KeyFrame*> ordered;       // connections by weight, descending
  std::vector<int> orderedWeights;
  KeyFrame* parent = nullptr;
  std::set<KeyFrame*, ById> children;
  std::set<KeyFrame*, ById> loopEdges;  // keyframes a loop closure joined this one to (never culled)
  bool bad = false;
  bool origin = false;
  bool culled = false;  // removed by keyframe culling (setBad); the trajectory follows T_cp to the parent
  SE3 T_cp;  // pose relative to the parent, frozen when the keyframe turns bad (for the trajectory)  // the first keyframe of the map: never culled, root of the spanning tree

  // --- local-mapping temporaries
  std::uint64_t localBAForKF = UINT64_MAX, fixedBAForKF = UINT64_MAX;
  // --- tracking temporaries
  std::uint64_t trackReferenceForFrame = UINT64_MAX;

  int size() const { return static_cast<int>(keysUn.size()); }
  Eigen::Vector3d cameraCenter() const { return T_cw.inverse().t; }
  std::optional<Eigen::Vector3d> unproject(int i) const;

  void addPoint(MapPoint* mp, int index) { points[index] = mp; }
  void erasePoint(int index) { points[index] = nullptr; }
  void erasePoint(MapPoint* mp);
  // Points with at least minObservations observations (RGB-D ones count twice, as ORB-SLAM2; 0: all).
  int trackedPoints(int minObservations) const;
  std::vector<MapPoint*> goodPoints() const;
  // One flag per keypoint: 1 where it has a point that is not bad (the `usable` of bag-of-words matching).
  std::vector<uint8_t> goodPointMask() const;

  // Recomputes covisibility from the map points and links this keyframe into its neighbours; on the
  // first call it also picks its spanning-tree parent (the strongest neighbour).
  void updateConnections();
  void addConnection(KeyFrame* kf, int weight);
  void eraseConnection(KeyFrame* kf);
  std::vector<KeyFrame*> bestCovisibles(int n) const;
  int weight(KeyFrame* kf) const;
  // Median depth of its points in its camera (q = 2: median), ORB-SLAM2's ComputeSceneMedianDepth.
  float sceneMedianDepth() const;
  // Removes the keyframe from the map's graph: connections, observations, and re-parents its
  // children in the spanning tree. Does nothing for the map's origin.
  void setBad();

 private:
  void updateOrder();
};

}  // namespace interpslam
