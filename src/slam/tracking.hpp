#pragma once
// Tracking (ORB-SLAM2's Tracking, per frame on the caller's thread): ORB extraction, map
// initialization (RGB-D: from the first frame with enough depth; monocular: two-view H/F
// initialization, retried until it succeeds), then per frame the constant-velocity motion model
// with projection search, falling back to the reference keyframe (descriptor matching against its
// map points), pose-only optimization, tracking of the local map, and the keyframe decision.
// Tracking loss is a state: counted, reported, and recovered by relocalization against recent
// keyframes (or a reset when the map is too young to keep).
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "features/orb_extractor.hpp"
#include "io/settings.hpp"
#include "map/frame.hpp"
#include "map/map.hpp"

namespace interpslam {

class LocalMapping;

enum class TrackingState { NotInitialized, Ok, Lost };
const char* toString(TrackingState s);

// The points the motion model projects into a real frame tracked right after synthesized ones.
// Union: the synthesized frame's, plus the last real frame's that it lacks (with descriptors from a
// real image). LastReal: the last real frame's only; the synthesized frames give just the predicted
// pose. Measured (README "Monocular turns"): monocular turns lose their scale when a real frame is
// matched through the synthesized frame's points; RGB-D is more accurate with Union.
enum class AfterSynthesized { Union, LastReal };

// The thresholds of tracking. Tracking validates them when it is made.
struct TrackingOptions {
  std::uint64_t seed = 0;        // RANSAC (two-view initialization, PnP)
  int minInitKeypoints = 100;    // monocular: keypoints needed to try initialization
  int minRgbdInitPoints = 300;   // RGB-D: keypoints with depth needed to initialize (ORB-SLAM2: 500 total)
  int relocalizationKeyFrames = 12;  // most recent keyframes tried when lost
  bool syntheticKeyFrames = true;    // may synthesized frames become keyframes (Interpolation.allowKeyframes)
  // RGB-D: may a synthesized keyframe add map points unprojected from its own depth? No by default:
  // its keypoints lie on an interpolated image and its depth is warped, so such points are
  // invented geometry (measured: blurred spin 0.10 rad/frame, adaptive, 12 seeds 0.060 -> 0.041 m).
  // A synthesized keyframe still joins the covisibility graph and bundle adjustment, and local
  // mapping triangulates points between it and real keyframes, checked in both.
  bool syntheticKeyFramePoints = false;
  // unset: Union for RGB-D, LastReal for monocular
  std::optional<AfterSynthesized> afterSynthesized;
  // Descriptor ratio of the reference-keyframe fallback (ORB-SLAM2's TrackReferenceKeyFrame: 0.7)
  // and the looser one it retries with when fewer than 15 matches pass (equal: no retry)
  float referenceRatio = 0.7f;
  float referenceRetryRatio = 0.8f;
  // where the pose optimized from the last frame's keeps too few inliers, the reference fallback
  // estimates it from its matches alone (PnP RANSAC)
  bool referencePnP = true;
  // a frame that fails the motion model and the reference keyframe is tried against the
  // relocalization candidates at once, not declared lost
  bool relocalizeAtOnce = true;
  // Monocular: while the camera has moved less than monoTranslationRatio of the last keyframe's
  // median depth since it, the next keyframe waits monoRotationKeyFrameGap real frames (0: never;
  // ORB-SLAM2's minimum is 0 frames, but its busy mapper spaces keyframes in practice, and a
  // sequential run would otherwise make nearly every frame of a turn a keyframe, each triangulating
  // against the last with no baseline; README "Monocular scale").
  int monoRotationKeyFrameGap = 3;
  double monoTranslationRatio = 0.02;
  // RGB-D where the scene lies beyond ThDepth (walls 4-9 m away; README "Sustained fast rotation").
  // ORB-SLAM2 gives a new keyframe a point for every keypoint closer than ThDepth but, beyond it,
  // only until 100 keypoints are counted, and asks for a keyframe when fewer than 100 close points
  // are tracked. With far walls a fast turn then adds about 100 points a keyframe, and keyframes
  // stop once the reference keyframe's points are too young to count (seen by < 3 keyframes), so
  // the map falls behind the camera turning into unseen space (measured: sustained bursts of 0.10
  // rad/frame in a room twice as wide, every policy lost 15-30 frames into each burst). Here a new
  // keyframe also takes far points, nearest first, until it holds this many map points (0: ORB-SLAM2's
  // rule; where the frame tracks that many already, nothing changes)...
  int rgbdKeyFrameMinPoints = 300;
  // ... and a keyframe is needed when fewer than this many map points with a depth are tracked while
  // more than 70 keypoints with a depth are not: ORB-SLAM2's close-point rule at any depth (0: off).
  int rgbdMinTrackedWithDepth = 100;

  // Throws Error naming the option (TrackingOptions::<field>) for a value out of its range.
  void validate() const;
};

// What happened to one frame.
struct FrameResult {
  std::uint64_t frameId = 0;
  double timestamp = 0.0;
  bool synthetic = false;
  TrackingState state = TrackingState::NotInitialized;
  bool tracked = false;           // has a pose from this frame's tracking
  std::optional<SE3> T_cw;
  int keypoints = 0;
  int matches = 0;                // map point matches before the final optimization
  int inliers = 0;                // inliers after tracking the local map
  // Where the matches come from (the local-map step; 0 when it did not run):
  int localKeyFrames = 0;         // keyframes of the local map
  int inView = 0;                 // local-map points that project into the frame (matched or not)
  int inliersFromSynthesized = 0; // inliers whose point a synthesized keyframe made (or refers to)
  double inlierAgeMedian = -1;    // median age of the inliers' points (seconds since their keyframe), -1 none
  bool motionModelUsed = false;
  bool newKeyFrame = false;
  bool relocalized = false;
  bool referenceRetry = false;    // the reference-keyframe fallback retried with the looser ratio
  bool referencePnP = false;      // ... and its pose came from PnP on its matches
  bool rescued = false;           // failed both, tracked against the relocalization candidates at once
  bool initialized = false;       // the map was (re)initialized on this frame
  bool reset = false;             // the map was reset on this frame
  double extractMs = 0.0, trackMs = 0.0;
};

class Tracking {
 public:
  // rgbd: frames come with depth (else monocular).
  Tracking(const Settings& settings, bool rgbd, const TrackingOptions& options, Map& map,
           LocalMapping& mapper);
  ~Tracking();

  // image: CV_8UC1 or BGR; depth: CV_32F metres (RGB-D) or empty.
  FrameResult track(const cv::Mat& image, const cv::Mat& depth, double timestamp, bool synthetic);

  TrackingState state() const { return state_; }
  const CameraRig& rig() const { return rig_; }
  const ScaleInfo& scaleInfo() const { return scale_; }
  // The last frame's pose (if tracked) and the motion model's velocity T_cur_last (if any).
  std::optional<SE3> lastPose() const { return last_.T_cw; }
  std::optional<SE3> velocity() const { return velocity_; }
  // Replaces the motion model's velocity (per tracked step), e.g. scaled to the step of a
  // synthesized frame.
  void setVelocity(const std::optional<SE3>& v) { velocity_ = v; }

  // Poses of every frame that was tracked, relative to its reference keyframe (ORB-SLAM2 keeps
  // them so that later map refinements reach the trajectory); T_cw = T_c_ref * ref->T_cw.
  struct RelativePose {
    std::uint64_t frameId;
    double timestamp;
    bool synthetic;
    KeyFrame* reference;
    SE3 T_c_ref;
  };
  const std::vector<RelativePose>& relativePoses() const { return relative_; }

  // Median depth of the points of the keyframe made last, when it was made (ORB-SLAM2's
  // ComputeSceneMedianDepth; -1 before the first). In map units: for monocular a trace of the map's
  // scale over time that needs no ground truth (the scene's depth changes slowly in most sequences).
  double lastKeyFrameMedianDepth() const { return lastKeyFrameMedianDepth_; }
  const KeyFrame* lastKeyFrame() const { return lastKeyFrame_; }

  std::uint64_t resets() const { return resets_; }
  // Keyframes taken out again by restore() (made during an attempt that the caller threw away).
  std::uint64_t discardedKeyFrames() const { return discardedKeyFrames_; }

  // Tracking state between frames, so that a caller can try a frame (or a run of synthesized
  // frames and the frame) and go back when the attempt fails. Restoring takes the keyframes made
  // since the snapshot out of the map again (a synthesized frame's with syntheticKeyFrames, or a
  // real frame's whose pose the caller refused), with the points made since; older points only
  // lose those observations. What local mapping already did with them (bundle adjustment of
  // their neighbours) stays.
  struct Snapshot {
    Frame last, lastReal;
    std::optional<SE3> velocity, lastKnownPose;
    TrackingState state;
    KeyFrame *referenceKF, *lastKeyFrame;
    std::uint64_t lastKeyFrameClock, lastRelocFrameId, lastRelocClock, lostSince, clock;
    std::size_t relativeCount;
    int matchesInliers;
    std::uint64_t keyFramesCreated, pointsCreated;
  };
  Snapshot snapshot() const;
  void restore(const Snapshot& s);
  // While false, a failed frame does not reset the map (the caller may retry it).
  void setAllowReset(bool allow) { allowReset_ = allow; }
  // While true, a real frame that should become a keyframe does not make it at once: the caller
  // first decides whether it believes the frame's pose, then calls commitDeferredKeyFrame() (right
  // after that frame's track(), before any other) or restores a snapshot, which drops it.
  void setDeferRealKeyFrame(bool defer) { deferRealKeyFrame_ = defer; }
  // Makes the keyframe the last real frame deferred; false when there was none.
  bool commitDeferredKeyFrame();

 private:
  Frame makeFrame(const cv::Mat& image, const cv::Mat& depth, double timestamp, bool synthetic, double& extractMs);
  bool initializeRgbd(FrameResult& r);
  bool initializeMonocular(FrameResult& r);
  // points[k] (reference camera frame) of matches[k] = (reference keypoint, current keypoint), where good[k]
  bool createInitialMonocularMap(const std::vector<Eigen::Vector3d>& points,
                                 const std::vector<std::pair<int, int>>& matches, const std::vector<bool>& good,
                                 const SE3& T_cur_ref);
  void checkReplacedInLastFrame();
  bool trackWithMotionModel(FrameResult& r);
  bool trackReferenceKeyFrame(FrameResult& r);
  // lost: the track was lost before this frame (else: the frame failed both the motion model and
  // the reference keyframe, and is tried at once)
  bool relocalize(FrameResult& r, bool lost);
  bool trackLocalMap(FrameResult& r);
  void updateLocalMap();
  int searchLocalPoints(int& inView);
  int optimizeCurrentPose();  // returns inliers; marks outliers
  void dropOutliers();        // forgets the associations marked as outliers
  // PnP RANSAC on descriptor matches (keyframe point -> current keypoint), then the pose
  // optimization; the current frame keeps the PnP inliers. Returns the inliers (0: no pose).
  int poseFromMatches(const std::vector<cv::DMatch>& matches, const std::vector<MapPoint*>& mps);
  // Descriptor matches (ratio + orientation tests) of a keyframe's map points against the current
  // frame; points[m.queryIdx] is the map point of match m. Empty with fewer than 15 points.
  std::vector<cv::DMatch> matchKeyFramePoints(const KeyFrame* kf, float nnRatio, std::vector<MapPoint*>& points) const;
  bool needNewKeyFrame() const;
  void createNewKeyFrame();
  void reset();

  Settings settings_;
  TrackingOptions options_;
  Map& map_;
  LocalMapping& mapper_;
  OrbExtractor extractor_;
  OrbExtractor initExtractor_;  // monocular initialization uses twice the features (ORB-SLAM2)
  ScaleInfo scale_, initScale_;
  CameraRig rig_;

  TrackingState state_ = TrackingState::NotInitialized;
  std::uint64_t nextFrameId_ = 0;
  Frame current_, last_;
  Frame lastReal_;  // the last real frame (last_ may be a synthesized frame after it)
  std::optional<SE3> velocity_;
  KeyFrame* referenceKF_ = nullptr;
  KeyFrame* lastKeyFrame_ = nullptr;
  // Real frames seen so far: the clock of ORB-SLAM2's frame-count rules (a keyframe at the latest
  // after maxFrames_ = one second of frames, no keyframe within a second of a relocalization,
  // RGB-D re-initialization after a second lost). Synthesized frames do not advance it: counted,
  // they made "a second" shorter by the number of frames synthesized per real frame.
  std::uint64_t clock_ = 0;
  std::uint64_t lastKeyFrameClock_ = 0;
  std::uint64_t lastRelocFrameId_ = 0, lastRelocClock_ = 0;
  int matchesInliers_ = 0;
  std::vector<KeyFrame*> localKeyFrames_;
  std::vector<MapPoint*> localPoints_;
  std::vector<RelativePose> relative_;
  std::uint64_t resets_ = 0;
  std::uint64_t discardedKeyFrames_ = 0;
  double lastKeyFrameMedianDepth_ = -1.0;
  std::uint64_t lostSince_ = 0;  // clock_ when tracking was lost
  std::optional<SE3> lastKnownPose_;
  bool allowReset_ = true;
  bool deferRealKeyFrame_ = false, pendingKeyFrame_ = false;  // RGB-D re-initialization starts the new map here
  int maxFrames_ = 30, minFrames_ = 0;

  // monocular initialization state
  std::unique_ptr<Frame> initFrame_;
  std::vector<cv::Point2f> initPrevMatched_;
  int initAttempts_ = 0;
};

}  // namespace interpslam
