#pragma once
// Loop closing (ORB-SLAM2's LoopClosing): every real keyframe local mapping has processed is
// checked for a loop: place-index candidates that are not its covisible neighbours and score at
// least as well as its worst neighbour (slam/place_recognition), kept when consistent over
// `consistency` keyframes in a row (a candidate's covisibility group shares a keyframe with a group
// of the keyframe before). For each consistent candidate: bag-of-words matches of map points, a
// Sim3 in RANSAC (geometry/sim3_ransac; scale fixed to 1 for RGB-D), more matches by projection
// through it, the Sim3 optimized on both reprojections (optim/sim3_optimizer); the first with
// enough inliers, and enough matches with the candidate's whole neighbourhood, is the loop.
// Correction: the keyframe's neighbourhood moves by the loop's Sim3 (poses and points), the loop's
// points replace their duplicates there, the essential graph (spanning tree, loop edges, strong
// covisibility edges) spreads the correction over the map, and a global bundle adjustment (on its
// own thread when threaded) refines everything; keyframes and points made while it ran follow
// their parents / reference keyframes. Corrections happen with the FrameGate closed and local
// mapping idle (see map.hpp for the locking).
// Map merging (ORB-SLAM3's, for the maps a tracking reset set aside, Map::archive): a keyframe
// that finds no loop is looked up in the archive's place index by the same rules and checks; a
// consistent candidate whose Sim3 holds moves its whole archived map into the active one through
// that Sim3, and the junction is then corrected as a loop (fusion, essential graph, global BA).
// With `threaded` false (run --sequential) everything
// runs inline in runUntilIdle(), so that a run is bit-for-bit repeatable.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "map/map.hpp"
#include "slam/frame_gate.hpp"

namespace interpslam {

class LocalMapping;

struct LoopClosingOptions {
  bool enabled = true;  // false: run --no-loop, settings LoopClosing: 0
  // ORB-SLAM2's thresholds (LoopClosing.cc, Optimizer.cc), each named once:
  int minKeyFrames = 10;          // no detection while the map holds fewer keyframes ...
  int keyFramesAfterLoop = 10;    // ... or within this many keyframes of the last loop
  int consistency = 3;            // consistent candidate groups in a row
  float bowRatio = 0.75f;         // bag-of-words matching of a candidate
  int minBowMatches = 20;         // matches to try a candidate's Sim3
  int ransacMinInliers = 20;      // Sim3 RANSAC (300 iterations, probability 0.99)
  int ransacIterations = 300;
  float sim3SearchRadius = 7.5f;  // projection search through the RANSAC Sim3 (level-0 pixels)
  int minOptimizedInliers = 20;   // after the Sim3 optimization
  float loopSearchRadius = 10.0f; // the candidate's neighbourhood projected into the keyframe ...
  int minLoopMatches = 40;        // ... must give this many matches in all
  float fuseRadius = 4.0f;        // loop fusion (level-0 pixels)
  int essentialGraphMinWeight = 100;  // covisibility edges of the essential graph
  int essentialGraphIterations = 20;
  bool mergeArchivedMaps = true;  // look for the maps a tracking reset archived, merge them back
  bool globalBundleAdjustment = true;
  int globalBundleIterations = 10;
  // The global BA leaves out observations whose chi-square (pixels^2 / sigma^2 of the level) after
  // the correction exceeds this (5.5 pixels at level 0, five times the 95% bound), and those behind the camera (this
  // project's; ORB-SLAM2 keeps them all).
  double globalBundleMaxChi2 = 30.0;
  // A loop (not a merge) whose correction would turn the keyframe by more than this many degrees
  // is refused (this project's; ORB-SLAM2 has no such check): the drift of visual odometry between
  // two visits of a place is a few degrees, while the same facades seen in another place (repeated
  // buildings, a chain store) pass every appearance and geometry test with a correction of tens of
  // degrees or more (measured: 120 and 138 degrees, docs/measurements.md "Loop closing"). 180: no check.
  double maxCorrectionDeg = 30.0;
  // ... and before that, no keyframe is a loop candidate whose orientation in the map differs from
  // the keyframe's by more than this (ORB features match across 30-40 degrees of viewpoint at
  // most, plus the drift). 180: no limit.
  double maxCandidateTurnDeg = 60.0;
  std::uint64_t seed = 0;  // RANSAC
  // Throws Error naming the option (LoopClosingOptions::<field>).
  void validate() const;
};

struct LoopRecord {
  std::uint64_t keyFrameId = 0, loopKeyFrameId = 0;
  double timestamp = 0, loopTimestamp = 0;  // of the two keyframes
  int matches = 0;                          // map point matches that closed it
  double correctionMetres = 0;              // how far the keyframe moved (map units)
  double correctionDeg = 0;                 // and turned
  double scale = 1;                         // the Sim3's scale (1 for RGB-D)
  bool merge = false;                       // the loop keyframe was in an archived map, merged in
  std::size_t mergedKeyFrames = 0;          // then: how many keyframes that map brought
};

struct LoopClosingStats {
  std::uint64_t keyFramesChecked = 0;   // keyframes checked for a loop
  std::uint64_t candidates = 0;         // consistent candidates found
  std::uint64_t sim3Rejected = 0;       // detections whose candidates all failed the geometry
  std::uint64_t implausibleRejected = 0;  // candidates through the geometry refused for their correction (maxCorrectionDeg)
  std::vector<LoopRecord> loops;        // loops closed
  std::uint64_t globalBundleAdjustments = 0, globalBundleAborted = 0;
  double detectMs = 0, correctMs = 0, globalBundleMs = 0;
};

class LoopClosing {
 public:
  LoopClosing(Map& map, LocalMapping& mapper, FrameGate& gate, bool rgbd, bool threaded,
              const LoopClosingOptions& options);
  ~LoopClosing();
  LoopClosing(const LoopClosing&) = delete;
  LoopClosing& operator=(const LoopClosing&) = delete;

  // Queues a keyframe (local mapping's sink; any thread).
  void insertKeyFrame(KeyFrame* kf);
  // Sequential: processes the queue now (detection, correction, global BA). Threaded: waits until
  // the queue is empty, nothing is being processed and no global BA is running. Call it from the
  // tracking thread outside any frame (the gate open).
  void runUntilIdle();
  // Processes what is queued, waits for the global BA, stops the threads.
  void finish();
  LoopClosingStats stats() const;

 private:
  struct Loop;
  struct ConsistentGroup {
    std::set<KeyFrame*, ById> group;
    int consistency = 0;
  };
  void worker();
  void process(KeyFrame* kf);
  bool detect(KeyFrame* kf, std::vector<KeyFrame*>& consistent, const MapReadLock& lock);
  bool detectMerge(KeyFrame* kf, std::vector<KeyFrame*>& consistent, const MapReadLock& lock);
  // ORB-SLAM2's consistency rule over the groups of the keyframes before (updated).
  bool consistentCandidates(const std::vector<KeyFrame*>& candidates, std::vector<ConsistentGroup>& groups,
                            std::vector<KeyFrame*>& consistent) const;
  // merging: the candidates are in an archived map (any correction is plausible)
  bool computeSim3(KeyFrame* kf, const std::vector<KeyFrame*>& candidates, Loop& loop, bool merging,
                   const MapReadLock& lock);
  // merge: loop.loopKF is in an archived map, which moves into the active map first.
  void correct(KeyFrame* kf, Loop& loop, bool merge);
  void startGlobalBundleAdjustment(std::uint64_t loopIndex);
  void globalBundleAdjustment(std::uint64_t loopIndex);

  Map& map_;
  LocalMapping& mapper_;
  FrameGate& gate_;
  bool rgbd_;
  bool threaded_;
  LoopClosingOptions options_;

  mutable std::mutex queueMutex_;
  std::condition_variable queueCv_, idleCv_;
  std::deque<KeyFrame*> queue_;
  bool busy_ = false, stop_ = false;
  std::thread thread_;

  // detection state (loop-closing thread only)
  std::vector<ConsistentGroup> groups_, mergeGroups_;
  std::uint64_t lastLoopKeyFrameId_ = 0;
  bool anyLoop_ = false;

  // the global bundle adjustment (its own thread when threaded)
  std::thread gbaThread_;
  std::atomic<bool> gbaAbort_{false};
  std::atomic<bool> gbaRunning_{false};
  std::atomic<std::uint64_t> loopsClosed_{0};  // the GBA of an older loop is dropped

  mutable std::mutex statsMutex_;
  LoopClosingStats stats_;
};

}  // namespace interpslam
