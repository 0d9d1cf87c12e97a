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
#include <functional>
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
  std::uint64_t pairsRejected = 0;  // monocular pairs whose points disagreed with the keyframe's depth
  std::uint64_t pointsRejected = 0;  // triangulations of rotation-dominant pairs far from that depth
  std::uint64_t bundleAdjustments = 0;
  double totalMs = 0.0, bundleMs = 0.0;
};

// Monocular triangulation where the camera mostly rotates (docs/how-it-works.md "Monocular scale guards"). Measured on
// real handheld rotation (tum-fr1-rpy-a): with ORB-SLAM2's rules a keyframe pair whose baseline
// is small against the depth yields mostly matches whose parallax is inflated by pose, rolling
// shutter and keypoint errors (the ones that pass the 1.15-degree test), so its new points sit too
// near (a median 0.83 of the keyframe's tracked points' scale), and keyframe after keyframe the
// map collapses; and a pair of keyframes from parts of the map whose scales already disagree
// triangulates points tens of times too near at once.
struct MonocularTriangulationOptions {
  bool enabled = true;  // false: ORB-SLAM2's rules exactly
  // A pair is rotation-dominant when its baseline is below this fraction of the neighbour's median
  // depth (ORB-SLAM2 skips pairs below 0.01 and triangulates the rest alike)...
  double rotationPairRatio = 0.04;
  // ... and the rotation between the two keyframes (radians) exceeds this many times that ratio
  // (a driving camera's pairs, where the parallax comes from the translation, are left alone);
  double rotationDominance = 2.0;
  // ... and then a match is triangulated only with at least this parallax (ORB-SLAM2: 1.15 deg);
  double rotationPairMinParallaxDeg = 3.0;
  // ... and the other matches of such a pair (parallax above zero, every other check passed) become
  // points at the keyframe's median depth along its ray, a depth that does not shrink the map,
  // which bundle adjustment refines once later keyframes see them with parallax.
  bool depthPriorForLowParallax = true;
  // The points a rotation-dominant pair makes are all dropped when their median depth in the
  // keyframe is more than this factor from the keyframe's median depth (0: no check).
  double pairDepthConsistency = 3.0;
  // A match of such a pair that does pass the parallax test is dropped when its triangulated depth
  // in the keyframe is more than this factor from the keyframe's median depth (0: no check). With a
  // baseline below rotationPairRatio of the depth, 3 degrees of parallax put a true point nearer
  // than 0.8 x the median, so what passes is mostly a mismatch along the epipolar line: checked
  // against the depth images of tum-fr1-rpy-a, those points sat 7 to 250 times too near
  // (docs/measurements.md, "Monocular scale").
  double pointDepthConsistency = 3.0;
};

// The thresholds of local mapping, each named once; the defaults are ORB-SLAM2's (LocalMapping.cc)
// unless a comment says otherwise. LocalMapping validates them when it is made.
struct LocalMappingOptions {
  MonocularTriangulationOptions mono;
  // Local bundle adjustment: the information of a synthesized keyframe's observations relative to
  // a real one's (1: the same; 0.25: twice the pixel sigma). Its keypoints lie on an interpolated
  // image (a few pixels off where the flow is wrong), and the poses of the synthesized keyframes of
  // a burst are chained from the real frame before them. Measured (docs/how-it-works.md "Synthesized keyframes"):
  // 0.25 keeps a badly tracked real keyframe on tum-fr1-rpy-a from being held in place (adaptive
  // RGB-D 0.043 -> 0.026 m) but makes the blurred synthetic spin and monocular street-turns worse
  // (their synthesized keyframes carry the map through blur), so the default stays 1.
  double synthesizedObservationWeight = 1.0;

  // Recent points (MapPointCulling): a point made for one of the last keyframes is culled when it
  // was found in fewer than this fraction of the frames that should have seen it...
  float recentPointMinFoundRatio = 0.25f;
  // ... or when, this many keyframes after the one that made it, it has at most
  // recentPointMaxObservations{Rgbd,Mono} observations (an RGB-D observation counts twice)...
  int recentPointCheckAfter = 2;
  int recentPointMaxObservationsRgbd = 3;
  int recentPointMaxObservationsMono = 2;
  // ... and it leaves the recent points (is kept) this many keyframes after the one that made it.
  int recentPointKeepAfter = 3;

  // Triangulation (CreateNewMapPoints) and fusion (SearchInNeighbors): the best covisible
  // keyframes searched, RGB-D and monocular...
  int neighboursRgbd = 10;
  int neighboursMono = 20;
  // ... and, for fusion, the best covisible keyframes of each of those.
  int secondNeighbours = 5;
  // Monocular: a neighbour whose baseline is below this fraction of its median depth is skipped.
  double monoMinBaselineRatio = 0.01;
  // A match is triangulated only where the cosine of the parallax between its rays is below this
  // (about 1.15 degrees).
  double maxParallaxCos = 0.9998;
  // Monocular matches are refused within sqrt(this x the level's scale factor) pixels of the epipole.
  double epipoleExclusion = 100.0;
  // A new point's distance ratio between the two keyframes must agree with the ratio of the
  // keypoints' scales within this factor times the pyramid's scale factor.
  float scaleConsistencyFactor = 1.5f;
  // Monocular rotation-dominant pairs (mono.pairDepthConsistency): checked with at least this many points.
  int pairDepthCheckMinPoints = 5;
  // Fusion: search radius in pixels at level 0 (scaled by the level's scale factor).
  float fuseRadius = 3.0f;

  // Local bundle adjustment: iterations (per pass), and it runs only while the map holds more than
  // this many keyframes.
  int bundleAdjustmentIterations = 10;
  int bundleAdjustmentMinKeyFrames = 2;

  // Keyframe culling (KeyFrameCulling): a neighbour of the new keyframe is culled when more than
  // this fraction of its (close, for RGB-D) points are seen by at least redundantObservations other
  // keyframes at the same or a finer scale.
  double redundantFraction = 0.9;
  int redundantObservations = 3;

  // Throws Error naming the option (LocalMappingOptions::<field>) for a value out of its range.
  void validate() const;
};

class LocalMapping {
 public:
  LocalMapping(Map& map, bool rgbd, bool threaded, const LocalMappingOptions& options = {});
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
  // Called with every real keyframe once processed (loop closing's queue), on the mapping thread;
  // set before the first keyframe.
  void setKeyFrameSink(std::function<void(KeyFrame*)> sink) { keyFrameSink_ = std::move(sink); }

 private:
  void worker();
  void processKeyFrame(KeyFrame* kf);
  void processNewKeyFrame(KeyFrame* kf);
  void cullRecentPoints(KeyFrame* kf);
  void createNewMapPoints(KeyFrame* kf);
  void searchInNeighbors(KeyFrame* kf, const MapWriteLock& lock);
  void cullKeyFrames(KeyFrame* kf);

  Map& map_;
  LocalMappingOptions options_;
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
  std::function<void(KeyFrame*)> keyFrameSink_;
  std::thread thread_;
};

}  // namespace interpslam
