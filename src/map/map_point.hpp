#pragma once
// A MapPoint: a 3-D point with its observations (keyframe -> keypoint index), a representative
// descriptor (the medoid of the observations), the mean viewing direction, and the distance range
// over which it can be matched (from the scale pyramid). Mutable state is guarded by Map::mutex()
// (see map.hpp); visible/found are atomic so tracking can count under a shared lock.
#include <atomic>
#include <cstdint>
#include <map>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace interpslam {

class KeyFrame;
class Map;

// Orders keyframes and map points by id so that every container iterates the same way in every
// run (pointer order would make --sequential runs differ).
struct ById {
  template <class T>
  bool operator()(const T* a, const T* b) const {
    return a->id < b->id;
  }
};

class MapPoint {
 public:
  MapPoint(std::uint64_t id, const Eigen::Vector3d& Xw, KeyFrame* reference);

  const std::uint64_t id;
  const std::uint64_t firstKeyFrameId;

  // --- guarded by Map::mutex()
  Eigen::Vector3d position;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  float minDistance = 0, maxDistance = 0;
  cv::Mat descriptor;  // 1 x 32
  std::map<KeyFrame*, int, ById> observations;
  int numObservations = 0;  // stereo/RGB-D observations count twice (ORB-SLAM2's nObs)
  KeyFrame* reference;
  bool bad = false;
  MapPoint* replacedBy = nullptr;

  std::atomic<int> visible{1};
  std::atomic<int> found{1};

  // --- tracking-thread temporaries
  bool trackInView = false;
  float trackProjX = 0, trackProjY = 0, trackProjXR = 0, trackViewCos = 0;
  int trackScaleLevel = 0;
  std::uint64_t trackReferenceForFrame = UINT64_MAX;
  std::uint64_t lastFrameSeen = UINT64_MAX;
  // --- local-mapping temporaries
  std::uint64_t fuseCandidateForKF = UINT64_MAX;
  std::uint64_t localBAForKF = UINT64_MAX;

  void addObservation(KeyFrame* kf, int index);
  // Removes an observation; the point turns bad when it has 2 or fewer left (with cullWhenFew;
  // otherwise only when none is left). Returns true then.
  bool eraseObservation(KeyFrame* kf, bool cullWhenFew = true);
  bool isObservedBy(const KeyFrame* kf) const;
  int indexIn(const KeyFrame* kf) const;  // -1 when not observed
  void computeDistinctiveDescriptor();
  void updateNormalAndDepth();
  int predictLevel(float distance, const KeyFrame& kf) const;
  // Whether a camera this far away can match it: between 0.8 x its smallest and 1.2 x its largest
  // distance (the scale pyramid's range, ORB-SLAM2's isInFrustum, Fuse and SearchByProjection).
  bool inScaleRange(float distance) const {
    return !(distance < 0.8f * minDistance || distance > 1.2f * maxDistance);
  }
  float foundRatio() const { return static_cast<float>(found) / std::max(1, visible.load()); }
  // Marks bad and removes all observations from their keyframes.
  void setBad();
  // Moves all observations of this point to `other` and marks this one bad (fusion of duplicates).
  void replaceWith(MapPoint* other);
  // Follows replacedBy links to the surviving point (nullptr when bad and not replaced).
  MapPoint* resolve();
};

}  // namespace interpslam
