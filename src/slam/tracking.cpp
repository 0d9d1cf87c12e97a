#include "slam/tracking.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <shared_mutex>

#include "geometry/rolling_shutter.hpp"
#include "slam/local_mapping.hpp"
#include "slam/tracking/frame_pose.hpp"
#include "util/error.hpp"

namespace interpslam {

void TrackingOptions::validate() const {
  requireOptionRange(youngMapKeyFrames >= 0, "TrackingOptions::youngMapKeyFrames", "at least 0",
                     youngMapKeyFrames);
  requireOptionRange(minEstimatedReadout >= 0 && minEstimatedReadout < 1, "TrackingOptions::minEstimatedReadout",
                     "in 0 .. 1 s", minEstimatedReadout);
  initializer.validate();
  frame.validate();
  relocalizer.validate();
  localMap.validate();
  keyFrames.validate();
}

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

OrbSettings doubled(OrbSettings s) {
  s.nFeatures *= 2;
  return s;
}

// Validated, with the defaults that depend on the sensor filled in.
TrackingOptions resolved(TrackingOptions o, bool rgbd) {
  o.validate();
  if (!o.frame.afterSynthesized)
    o.frame.afterSynthesized = rgbd ? AfterSynthesized::Union : AfterSynthesized::LastReal;
  return o;
}

// Takes the keyframes made since keyFramesCreated (not the origin) out of the map, with the points
// made since pointsCreated; older points only lose their observations. Returns how many.
std::uint64_t discardKeyFramesSince(Map& map, std::uint64_t keyFramesCreated, std::uint64_t pointsCreated,
                                    const MapWriteLock&) {
  std::uint64_t discarded = 0;
  for (KeyFrame* kf : map.keyFrames())
    if (kf->id >= keyFramesCreated && !kf->bad && !kf->origin) {
      for (int i = 0; i < kf->size(); ++i) {
        MapPoint* mp = kf->points[i];
        if (!mp || mp->bad) continue;
        if (mp->id >= pointsCreated) {
          mp->setBad();
        } else if (!mp->eraseObservation(kf, /*cullWhenFew=*/false)) {
          mp->computeDistinctiveDescriptor();
          mp->updateNormalAndDepth();
        }
        kf->points[i] = nullptr;
      }
      kf->setBad();
      map.eraseKeyFrame(kf);
      ++discarded;
    }
  return discarded;
}

}  // namespace

Tracking::Tracking(const Settings& settings, bool rgbd, const TrackingOptions& options, Map& map,
                   LocalMapping& mapper)
    : settings_(settings),
      options_(resolved(options, rgbd)),
      map_(map),
      mapper_(mapper),
      extractor_(settings.orb),
      initExtractor_(doubled(settings.orb)),
      scale_(ScaleInfo::fromExtractor(extractor_)),
      initScale_(ScaleInfo::fromExtractor(initExtractor_)),
      maxFrames_(std::max(1, static_cast<int>(std::lround(settings.fps)))),
      initializer_(options_.initializer, rig_, options_.seed, map, mapper),
      frameTracker_(options_.frame, rig_, scale_, options_.seed),
      relocalizer_(options_.relocalizer, map, options_.seed),
      localMapTracker_(options_.localMap, rig_, scale_),
      keyFramePolicy_(options_.keyFrames, rig_, maxFrames_, map, mapper) {
  rig_.camera = settings.camera;
  readoutTime_ = settings.readoutTime;
  rig_.bf = settings.bf;
  rig_.closeDepth = settings.closeDepthMetres();
  rig_.rgbd = rgbd;
  rig_.bounds = undistortedImageBounds(settings.camera);
}

Tracking::~Tracking() = default;

Frame Tracking::makeFrame(const cv::Mat& image, const cv::Mat& depth, double timestamp, bool synthetic,
                          double& extractMs) {
  auto t0 = std::chrono::steady_clock::now();
  bool monoInit = !rig_.rgbd && state_.tracking == TrackingState::NotInitialized;
  OrbExtractor& ex = monoInit ? initExtractor_ : extractor_;
  OrbFeatures f = ex.extract(image, rig_.camera);
  // A rolling shutter (Camera.readoutTime): the keypoints are moved to where a global shutter at
  // the frame's time would have seen them, at the angular rate of the last two real frames (for a
  // synthesized frame too: its rows are exposed as the real images' it is made from). Nothing
  // without a rate (the first frames, after a loss).
  const RollingShutter shutter{readoutTime_};
  if (shutter.active() || options_.estimateReadout) {
    keyRows_.resize(f.keypoints.size());
    for (std::size_t i = 0; i < keyRows_.size(); ++i) keyRows_[i] = f.keypoints[i].pt.y;
    uncorrectedKeysUn_ = f.keypointsUn;
    imageRows_ = image.rows;
    if (shutter.active() && state_.angularRate && state_.tracking == TrackingState::Ok)
      correctRollingShutter(f.keypointsUn, keyRows_, image.rows, rig_.camera, shutter, *state_.angularRate);
  }
  extractMs = msSince(t0);
  return Frame(nextFrameId_++, timestamp, synthetic, std::move(f), rig_.rgbd ? depth : cv::Mat(),
               monoInit ? &initScale_ : &scale_, &rig_);
}

FrameResult Tracking::track(const cv::Mat& image, const cv::Mat& depth, double timestamp, bool synthetic) {
  FrameResult r;
  auto t0 = std::chrono::steady_clock::now();
  if (!synthetic) ++state_.clock;
  pendingKeyFrame_ = false;
  followMapCorrections();
  current_ = makeFrame(image, depth, timestamp, synthetic, r.extractMs);
  r.frameId = current_.id;
  r.timestamp = timestamp;
  r.synthetic = synthetic;
  r.keypoints = current_.size();

  if (state_.tracking == TrackingState::NotInitialized) {
    initialize(r);
  } else {
    if (locate(r)) {
      accept(r);
    } else {
      lose(r);
    }
    if (!synthetic) updateAngularRate();
    state_.last = current_;
    if (!synthetic) state_.lastReal = current_;
  }
  r.state = state_.tracking;
  r.trackMs = msSince(t0);
  return r;
}

void Tracking::refineRollingShutter(FrameResult& r, const MapReadLock& lock) {
  const RollingShutter shutter{readoutTime_};
  // the rate over the interval from the oldest remembered real frame (two back) to this one: a pose
  // error enters it divided by two intervals, not one (over one interval the correction fed back
  // into the next pose grows at a 25 ms readout at 30 Hz: docs/how-it-works.md "Rolling shutter")
  if (!shutter.active() || uncorrectedKeysUn_.size() != current_.keysUn.size()) return;
  const int inliers0 = r.inliers;
  for (int pass = 0; pass < 2; ++pass) {
    const std::optional<Eigen::Vector3d> omega = rateToCurrent();
    if (!omega) return;
    const std::vector<cv::KeyPoint> keptKeys = current_.keysUn;
    const std::vector<float> keptRight = current_.uRight;
    const std::vector<char> keptOutlier = current_.outlier;
    const SE3 keptPose = *current_.T_cw;
    current_.keysUn = uncorrectedKeysUn_;
    correctRollingShutter(current_.keysUn, keyRows_, imageRows_, rig_.camera, shutter, *omega);
    for (int i = 0; i < current_.size(); ++i)
      if (current_.depth[i] > 0) current_.uRight[i] = current_.keysUn[i].pt.x - static_cast<float>(rig_.bf) / current_.depth[i];
    const int inliers = optimizeFramePose(current_, lock);
    if (inliers < 0.9 * inliers0) {  // the correction did not hold: back to the pose before it
      current_.keysUn = keptKeys;
      current_.uRight = keptRight;
      current_.outlier = keptOutlier;
      current_.T_cw = keptPose;
      break;
    }
    r.inliers = inliers;
  }
  current_.grid.build(current_.keysUn, rig_.bounds);
}

std::optional<Eigen::Vector3d> Tracking::rateToCurrent() const {
  if (!current_.T_cw || state_.realRotations.empty()) return std::nullopt;
  const auto& [t0, R0] = state_.realRotations.front();
  const double dt = current_.timestamp - t0;
  if (!(dt > 0)) return std::nullopt;
  return logSO3(current_.T_cw->R * R0.transpose()) / dt;
}

void Tracking::feedReadoutEstimate(const MapReadLock&) {  // the caller's lock: map point positions
  const std::optional<Eigen::Vector3d> omega = rateToCurrent();
  if (!omega || keyRows_.size() != current_.keysUn.size()) return;
  std::vector<ReadoutEstimator::Observation> obs;
  obs.reserve(current_.points.size());
  for (int i = 0; i < current_.size(); ++i) {
    const MapPoint* mp = current_.points[i];
    if (!mp || current_.outlier[i] || mp->bad) continue;
    const cv::KeyPoint& k = current_.keysUn[i];
    obs.push_back({*current_.T_cw * mp->position, Eigen::Vector2d(k.pt.x, k.pt.y), keyRows_[i],
                   current_.scale->invSigma2[k.octave]});
  }
  readoutEstimator_.addFrame(obs, *omega, imageRows_, rig_.camera);
  // every 10 frames that carry information, a step of at most 10 ms towards what they say
  if (readoutEstimator_.frames() >= 10) {
    const double estimate = readoutEstimator_.estimate(readoutTime_, 1.0 / settings_.fps, 0.01);
    readoutEstimator_.clear();
    readoutTrace_.emplace_back(current_.timestamp, estimate);
    // once an estimate has reached the band, the correction goes on from there (the steps from a
    // smaller readout are smaller: the map made before carries part of the shear)
    readoutCorrecting_ = readoutCorrecting_ || estimate >= options_.minEstimatedReadout;
    readoutTime_ = readoutCorrecting_ ? estimate : 0.0;
  }
}

void Tracking::updateAngularRate() {
  std::vector<std::pair<double, Eigen::Matrix3d>>& h = state_.realRotations;
  if (state_.tracking != TrackingState::Ok || !current_.T_cw || !state_.lastReal.T_cw) h.clear();
  if (current_.T_cw && state_.tracking == TrackingState::Ok) h.emplace_back(current_.timestamp, current_.T_cw->R);
  if (h.size() > 2) h.erase(h.begin());
  state_.angularRate.reset();
  if (h.size() == 2 && h[1].first > h[0].first)
    state_.angularRate = logSO3(h[1].second * h[0].second.transpose()) / (h[1].first - h[0].first);
}

void Tracking::followMapCorrections() {
  MapReadLock lock(map_.mutex());
  if (map_.corrections() == state_.mapCorrections) return;
  const Similarity S = map_.correctionSince(state_.mapCorrections);
  state_.mapCorrections = map_.corrections();
  // world coordinates x' = S x: a pose T_cw becomes T_cw S^-1 (without the scale), a motion's
  // translation scales with the map
  const Similarity Sinv = S.inverse();
  auto move = [&](std::optional<SE3>& T) {
    if (T) T = (Similarity(*T) * Sinv).toSE3();
  };
  move(state_.last.T_cw);
  move(state_.lastReal.T_cw);
  move(state_.lastKnownPose);
  for (auto& [t, R] : state_.realRotations) R = R * Sinv.R;  // a rotation R_cw becomes R_cw R_S^-1
  if (state_.velocity) state_.velocity->t *= S.scale;
}

void Tracking::initialize(FrameResult& r) {
  const Initializer::Result init =
      rig_.rgbd ? initializer_.initializeRgbd(current_, state_.lastKnownPose.value_or(SE3()))
                : initializer_.initializeMonocular(current_, r);
  if (init.outcome == Initializer::Outcome::Failed) reset();
  if (init.outcome == Initializer::Outcome::Initialized) {
    lastKeyFrameMedianDepth_ = init.medianDepth;
    state_.lastKeyFrame = state_.referenceKF = init.keyFrame;
    state_.lastKeyFrameClock = state_.clock;
    state_.tracking = TrackingState::Ok;
    r.initialized = true;
    r.tracked = true;
    r.T_cw = current_.T_cw;
    r.inliers = current_.countTrackedPoints();
    recordRelativePose();
    state_.last = current_;
    if (!current_.synthetic) state_.lastReal = current_;
  } else if (!rig_.rgbd) {
    state_.last = current_;
  }
}

bool Tracking::locate(FrameResult& r) {
  bool ok = false;
  std::shared_lock lock(map_.mutex());
  if (state_.tracking == TrackingState::Ok) {
    checkReplacedInLastFrames(lock);
    if (state_.velocity && current_.id > state_.lastRelocFrameId + 1) {
      r.motionModelUsed = true;
      ok = frameTracker_.trackWithMotionModel(current_, state_.last, state_.lastReal, *state_.velocity, r,
                                              lock);
      if (!ok)
        ok = frameTracker_.trackReferenceKeyFrame(current_, state_.last, state_.referenceKF, map_.vocabulary(), r,
                                                  lock);
    } else {
      ok = frameTracker_.trackReferenceKeyFrame(current_, state_.last, state_.referenceKF, map_.vocabulary(), r,
                                                lock);
    }
    // ORB-SLAM2 declares the frame lost here and relocalizes from the next one; the frame itself
    // is tried against the relocalization candidates at once (the reference keyframe may not be
    // the one that sees it best: after a sudden turn back, an older one does)
    if (!ok && options_.relocalizer.relocalizeAtOnce) {
      ok = relocalize(r, /*lost=*/false, lock);
      r.rescued = ok;
    }
  } else {
    ok = relocalize(r, /*lost=*/true, lock);
    r.relocalized = ok;
  }
  current_.referenceKF = state_.referenceKF;
  if (ok) {
    const bool justRelocalized = current_.id < state_.lastRelocFrameId + 2;
    const bool afterRelocalization =
        state_.clock < state_.lastRelocClock + static_cast<std::uint64_t>(maxFrames_);
    ok = localMapTracker_.track(current_, state_.referenceKF, justRelocalized, afterRelocalization, r, lock);
    if (ok) refineRollingShutter(r, lock);
    if (ok && options_.estimateReadout && !current_.synthetic) feedReadoutEstimate(lock);
    state_.matchesInliers = r.inliers;
  }
  return ok;
}

bool Tracking::relocalize(FrameResult& r, bool lost, const MapReadLock& lock) {
  KeyFrame* kf = relocalizer_.relocalize(current_, state_.referenceKF, lost, r, lock);
  if (!kf) return false;
  state_.referenceKF = kf;
  // ORB-SLAM2's rules after a relocalization (the motion model was lost with the track; a place
  // candidate may be anywhere in the map, so a rescued frame counts as relocalized too)
  if (lost || r.placeRelocalized) {
    state_.lastRelocFrameId = current_.id;
    state_.lastRelocClock = state_.clock;
  }
  return true;
}

void Tracking::accept(FrameResult& r) {
  state_.tracking = TrackingState::Ok;
  if (state_.last.T_cw) {
    state_.velocity = (*current_.T_cw) * state_.last.T_cw->inverse();
  } else {
    state_.velocity.reset();
  }
  // outliers of the pose optimization are dropped before a keyframe is made from the frame:
  // kept (as ORB-SLAM2 does) they pull the keyframe off in its first local BA
  dropOutliers(current_);
  if (keyFramePolicy_.needed(current_, state_)) {
    if (deferRealKeyFrame_ && !current_.synthetic) {
      pendingKeyFrame_ = true;
    } else {
      std::unique_lock lock(map_.mutex());
      makeKeyFrame(lock);
      r.newKeyFrame = true;
    }
  }
  r.tracked = true;
  r.T_cw = current_.T_cw;
  state_.lastKnownPose = current_.T_cw;
  recordRelativePose();
}

void Tracking::lose(FrameResult& r) {
  if (state_.tracking == TrackingState::Ok) state_.lostSince = state_.clock;
  state_.tracking = TrackingState::Lost;
  state_.velocity.reset();
  current_.T_cw.reset();
  bool youngMap = false;
  {
    std::shared_lock lock(map_.mutex());  // local mapping culls keyframes on its thread
    youngMap = map_.numKeyFrames() <= static_cast<std::size_t>(options_.youngMapKeyFrames);
  }
  const bool rgbdGiveUp =
      rig_.rgbd && state_.clock >= state_.lostSince + static_cast<std::uint64_t>(maxFrames_);
  if (allowReset_ && (youngMap || rgbdGiveUp)) {
    // a mature map is kept aside for loop closing to find again and merge (Map::archive): only
    // with a vocabulary, which finding it takes
    reset(/*archive=*/!youngMap && map_.vocabulary() != nullptr);
    r.reset = true;
  }
}

void Tracking::recordRelativePose() {
  // the reference keyframe's pose is read under the map lock: local BA on the mapping thread
  // writes it (found by ThreadSanitizer: a torn read gives the frame a wrong trajectory entry)
  std::shared_lock lock(map_.mutex());
  relative_.push_back({current_.id, current_.timestamp, current_.synthetic, state_.referenceKF,
                       *current_.T_cw * state_.referenceKF->T_cw.inverse()});
}

void Tracking::makeKeyFrame(const MapWriteLock& lock) {
  const KeyFramePolicy::Made made = keyFramePolicy_.create(current_, lock);
  state_.referenceKF = made.keyFrame;
  lastKeyFrameMedianDepth_ = made.medianDepth;
  state_.lastKeyFrame = made.keyFrame;
  state_.lastKeyFrameClock = state_.clock;
}

void Tracking::checkReplacedInLastFrames(const MapReadLock&) {
  resolveReplacedPoints(state_.last);
  resolveReplacedPoints(state_.lastReal);
}

Tracking::Snapshot Tracking::snapshot() const {
  // the map's counters under its lock: local mapping creates points (triangulation) on its thread
  // (found by ThreadSanitizer)
  std::shared_lock lock(map_.mutex());
  return {state_, relative_.size(), map_.keyFramesCreated(), map_.pointsCreated()};
}

bool Tracking::commitDeferredKeyFrame() {
  if (!pendingKeyFrame_) return false;
  pendingKeyFrame_ = false;
  {
    std::unique_lock lock(map_.mutex());
    makeKeyFrame(lock);
  }
  // the frame's trajectory entry refers to its own keyframe, as when the keyframe is made at once
  // (accept()): recorded against the old reference it would follow that one's corrections instead
  if (!relative_.empty() && relative_.back().frameId == current_.id) {
    relative_.pop_back();
    recordRelativePose();
  }
  // the next frame's projection search sees the keyframe's new points
  state_.last = state_.lastReal = current_;
  return true;
}

void Tracking::restore(const Snapshot& s) {
  pendingKeyFrame_ = false;
  if (map_.keyFramesCreated() > s.keyFramesCreated) {
    mapper_.runUntilIdle();  // nothing of the attempt may still be in local mapping's hands
    std::unique_lock lock(map_.mutex());
    discardedKeyFrames_ += discardKeyFramesSince(map_, s.keyFramesCreated, s.pointsCreated, lock);
  }
  state_ = s.state;
  relative_.resize(std::min(relative_.size(), s.relativeCount));
  // points of the last frames may have been replaced or culled since the snapshot; read under the
  // map lock: local mapping is idle here only when the attempt made keyframes (runUntilIdle above),
  // otherwise it may be fusing points on its thread
  std::shared_lock lock(map_.mutex());
  checkReplacedInLastFrames(lock);
}

void Tracking::reset(bool archive) {
  mapper_.reset();
  std::unique_lock lock(map_.mutex());
  if (archive) {
    map_.archive();
    ++archived_;
  } else {
    map_.clear();
  }
  ++resets_;
  state_.tracking = TrackingState::NotInitialized;
  state_.velocity.reset();
  state_.angularRate.reset();
  state_.realRotations.clear();
  state_.referenceKF = state_.lastKeyFrame = nullptr;
  localMapTracker_.reset();
  initializer_.reset();
  std::fill(current_.points.begin(), current_.points.end(), nullptr);
  std::fill(state_.last.points.begin(), state_.last.points.end(), nullptr);
  std::fill(state_.lastReal.points.begin(), state_.lastReal.points.end(), nullptr);
}

}  // namespace interpslam
