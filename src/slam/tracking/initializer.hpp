#pragma once
// Initializer: the first map. RGB-D: from the first frame with enough keypoints with depth (one
// keyframe, a point per keypoint with depth). Monocular: ORB-SLAM2's two-view initialization
// between a reference frame and a later one (homography or fundamental matrix, triangulation, a
// bundle adjustment of both keyframes, the map scaled to a median depth of 1), retried frame after
// frame until it succeeds. Both hand their keyframes to local mapping.
//
// Locking: each call takes Map::mutex() exclusive itself while it writes the map.
#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "map/map.hpp"
#include "slam/tracking/frame_result.hpp"

namespace interpslam {

class LocalMapping;

struct InitializerOptions {
  int minInitKeypoints = 100;   // monocular: keypoints needed to try initialization (ORB-SLAM2: 100)
  int minRgbdInitPoints = 300;  // RGB-D: keypoints with depth needed to initialize (ORB-SLAM2: 500 total)
  // Monocular: the window search between the reference frame and the current one (ORB-SLAM2's
  // SearchForInitialization: window 100 px, ratio 0.9), and the matches it needs, else the
  // reference frame is dropped (ORB-SLAM2: 100)...
  float searchWindow = 100.0f;
  float searchRatio = 0.9f;
  int minMatches = 100;
  // ... then the bundle adjustment of the two keyframes (ORB-SLAM2: 20 iterations), after which
  // the current keyframe must track this many points (ORB-SLAM2: 100), else the map is dropped.
  int bundleAdjustmentIterations = 20;
  int minTrackedPoints = 100;
  // Throws Error naming the option (InitializerOptions::<field>).
  void validate() const;
};

class Initializer {
 public:
  enum class Outcome {
    NotYet,       // no map (yet): the caller tries again with the next frame
    Initialized,  // a map: keyFrame is the current frame's keyframe (the reference keyframe)
    Failed,       // monocular: a map was made and dropped again; the caller resets the map
  };
  struct Result {
    Outcome outcome = Outcome::NotYet;
    KeyFrame* keyFrame = nullptr;
    double medianDepth = -1;  // of keyFrame's points when made
  };

  // rig: the tracking's camera (outlives this); seed: RANSAC of the two-view initialization (plus
  // the attempt number).
  Initializer(const InitializerOptions& options, const CameraRig& rig, std::uint64_t seed, Map& map,
              LocalMapping& mapper);
  ~Initializer();

  // current (with depth) gets the pose T_cw and a point per keypoint with depth.
  Result initializeRgbd(Frame& current, const SE3& T_cw);
  // The first call (and the first after a failed search) keeps current as the reference frame;
  // later ones match against it. r.matches: the matches found.
  Result initializeMonocular(Frame& current, FrameResult& r);
  // Forgets the monocular reference frame (tracking reset).
  void reset();

 private:
  Result createInitialMonocularMap(Frame& current, const std::vector<Eigen::Vector3d>& points,
                                   const std::vector<std::pair<int, int>>& matches,
                                   const std::vector<bool>& good, const SE3& T_cur_ref);

  InitializerOptions options_;
  const CameraRig& rig_;
  std::uint64_t seed_;
  Map& map_;
  LocalMapping& mapper_;
  // monocular: the reference frame, its keypoints' positions as last matched, attempts so far
  std::unique_ptr<Frame> initFrame_;
  std::vector<cv::Point2f> initPrevMatched_;
  int initAttempts_ = 0;
};

}  // namespace interpslam
