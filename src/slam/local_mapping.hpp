#pragma once
// Local mapping (ORB-SLAM2's LocalMapping): for each new keyframe, adds its observations, culls
// recently created points that are not found often enough, triangulates new points with its
// covisible keyframes (epipolar search, parallax, reprojection and scale checks), fuses duplicate
// points in its neighbourhood, runs a local bundle adjustment, and culls redundant keyframes (90% of
// their points seen by 3 other keyframes at the same or a finer scale).
// Threaded (its own worker) by default; in sequential mode the caller runs runUntilIdle() after
// each frame so that a run is bit-for-bit repeatable.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <list>
#include <mutex>
#include <thread>
#include <vector>

#include "map/map.hpp"

namespace interpslam {

struct LocalMappingStats {
  std::uint64_t keyFramesProcessed = 0;
  std::uint64_t pointsTriangulated = 0;
  std::uint64_t pointsCulled = 0;
  std::uint64_t pointsFused = 0;
  std::uint64_t keyFramesCulled = 0;
  std::uint64_t bundleAdjustments = 0;
  double totalMs = 0.0, bundleMs = 0.0;
};

class LocalMapping {
 public:
  LocalMapping(Map& map, bool rgbd, bool threaded);
  ~LocalMapping();
  LocalMapping(const LocalMapping&) = delete;
  LocalMapping& operator=(const LocalMapping&) = delete;

  void insertKeyFrame(KeyFrame* kf);
  bool acceptsKeyFrames() const { return idle_.load(); }
  bool stopped() const { return false; }
  void interruptBA() { abortBA_ = true; }
  std::size_t queueSize() const;
  // Drops queued keyframes and recent points (tracking reset); waits for the current keyframe.
  void reset();
  // Sequential mode: processes every queued keyframe now. Threaded mode: waits until the queue is
  // empty and the worker idle.
  void runUntilIdle();
  // Processes what is queued, then stops the worker.
  void finish();
  LocalMappingStats stats() const;

 private:
  void worker();
  void processKeyFrame(KeyFrame* kf);
  void processNewKeyFrame(KeyFrame* kf);
  void cullRecentPoints(KeyFrame* kf);
  void createNewMapPoints(KeyFrame* kf);
  void searchInNeighbors(KeyFrame* kf);
  int fuse(KeyFrame* target, const std::vector<MapPoint*>& points, float th);
  void cullKeyFrames(KeyFrame* kf);

  Map& map_;
  bool rgbd_;
  bool threaded_;
  mutable std::mutex queueMutex_;
  std::condition_variable queueCv_, idleCv_;
  std::deque<KeyFrame*> queue_;
  std::atomic<bool> idle_{true};
  std::atomic<bool> abortBA_{false};
  bool busy_ = false;
  bool stop_ = false;
  std::list<MapPoint*> recentPoints_;
  mutable std::mutex statsMutex_;
  LocalMappingStats stats_;
  std::thread thread_;
};

}  // namespace interpslam
