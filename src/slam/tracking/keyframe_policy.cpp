#include "slam/tracking/keyframe_policy.hpp"

#include <algorithm>
#include <shared_mutex>
#include <utility>
#include <vector>

#include "slam/local_mapping.hpp"
#include "util/error.hpp"

namespace interpslam {

void KeyFramePolicyOptions::validate() const {
  auto check = [](bool ok, const char* field, const char* range, double value) {
    requireOptionRange(ok, std::string("KeyFramePolicyOptions::") + field, range, value);
  };
  check(monoRotationKeyFrameGap >= 0, "monoRotationKeyFrameGap", "at least 0", monoRotationKeyFrameGap);
  check(monoTranslationRatio >= 0, "monoTranslationRatio", "at least 0", monoTranslationRatio);
  check(rgbdKeyFrameMinPoints >= 0, "rgbdKeyFrameMinPoints", "at least 0", rgbdKeyFrameMinPoints);
  check(rgbdMinTrackedWithDepth >= 0, "rgbdMinTrackedWithDepth", "at least 0", rgbdMinTrackedWithDepth);
  check(trackedCloseMin >= 0, "trackedCloseMin", "at least 0", trackedCloseMin);
  check(untrackedCloseMin >= 0, "untrackedCloseMin", "at least 0", untrackedCloseMin);
  check(rgbdKeyFramePoints >= 0, "rgbdKeyFramePoints", "at least 0", rgbdKeyFramePoints);
  check(refRatioRgbd >= 0 && refRatioRgbd <= 1, "refRatioRgbd", "in [0, 1]", refRatioRgbd);
  check(refRatioMono >= 0 && refRatioMono <= 1, "refRatioMono", "in [0, 1]", refRatioMono);
  check(refRatioFirstKeyFrame >= 0 && refRatioFirstKeyFrame <= 1, "refRatioFirstKeyFrame", "in [0, 1]",
        refRatioFirstKeyFrame);
  check(refRatioLow >= 0 && refRatioLow <= 1, "refRatioLow", "in [0, 1]", refRatioLow);
  check(referenceMinObservations >= 1, "referenceMinObservations", "at least 1", referenceMinObservations);
  check(minInliers >= 0, "minInliers", "at least 0", minInliers);
  check(minFrames >= 0, "minFrames", "at least 0", minFrames);
  check(maxQueuedWhileBusy >= 0, "maxQueuedWhileBusy", "at least 0", maxQueuedWhileBusy);
}

KeyFramePolicy::KeyFramePolicy(const KeyFramePolicyOptions& options, const CameraRig& rig, int maxFrames,
                               Map& map, LocalMapping& mapper)
    : options_(options), rig_(rig), maxFrames_(maxFrames), map_(map), mapper_(mapper) {}

bool KeyFramePolicy::needed(const Frame& current, const BetweenFrames& s) const {
  if (mapper_.stopped()) return false;
  if (current.synthetic && !options_.syntheticKeyFrames) return false;
  const auto maxFrames = static_cast<std::uint64_t>(maxFrames_);
  int nKFs = 0, refMatches = 0;
  {
    // the keyframe count under the map lock too: local mapping culls keyframes on its thread
    // (found by ThreadSanitizer)
    std::shared_lock lock(map_.mutex());
    nKFs = static_cast<int>(map_.numKeyFrames());
    if (s.clock < s.lastRelocClock + maxFrames && nKFs > maxFrames_) return false;
    const int minObs = nKFs <= 2 ? 2 : options_.referenceMinObservations;
    refMatches = s.referenceKF ? s.referenceKF->trackedPoints(minObs) : 0;
  }
  const bool idle = mapper_.acceptsKeyFrames();
  int trackedClose = 0, nonTrackedClose = 0, trackedDepth = 0, nonTrackedDepth = 0;
  if (rig_.rgbd) {
    for (int i = 0; i < current.size(); ++i) {
      const float d = current.depth[i];
      if (d <= 0) continue;
      const bool tracked = current.points[i] && !current.outlier[i];
      (tracked ? trackedDepth : nonTrackedDepth)++;
      if (d < rig_.closeDepth) (tracked ? trackedClose : nonTrackedClose)++;
    }
  }
  // ORB-SLAM2's close-point rule, and the same at any depth (rgbdMinTrackedWithDepth)
  const bool needClose =
      rig_.rgbd &&
      ((trackedClose < options_.trackedCloseMin && nonTrackedClose > options_.untrackedCloseMin) ||
       (trackedDepth < options_.rgbdMinTrackedWithDepth && nonTrackedDepth > options_.untrackedCloseMin));
  double thRefRatio = rig_.rgbd ? options_.refRatioRgbd : options_.refRatioMono;
  if (nKFs < 2) thRefRatio = options_.refRatioFirstKeyFrame;
  const bool c1a = s.clock >= s.lastKeyFrameClock + maxFrames;
  int minFrames = options_.minFrames;
  if (!rig_.rgbd && options_.monoRotationKeyFrameGap > minFrames && s.lastKeyFrame && current.T_cw) {
    std::shared_lock lock(map_.mutex());
    const double median = s.lastKeyFrame->sceneMedianDepth();
    const double moved = (current.T_cw->inverse().t - s.lastKeyFrame->cameraCenter()).norm();
    if (median > 0 && moved < options_.monoTranslationRatio * median)
      minFrames = options_.monoRotationKeyFrameGap;
  }
  const bool c1b = s.clock >= s.lastKeyFrameClock + static_cast<std::uint64_t>(minFrames) && idle;
  const int inliers = s.matchesInliers;
  const bool c1c = rig_.rgbd && (inliers < refMatches * options_.refRatioLow || needClose);
  const bool c2 = (inliers < refMatches * thRefRatio || needClose) && inliers > options_.minInliers;
  if (!((c1a || c1b || c1c) && c2)) return false;
  if (idle) return true;
  mapper_.interruptBA();
  return rig_.rgbd && mapper_.queueSize() < static_cast<std::size_t>(options_.maxQueuedWhileBusy);
}

KeyFramePolicy::Made KeyFramePolicy::create(Frame& current, const MapWriteLock&) {
  KeyFrame* kf = map_.createKeyFrame(current);
  current.referenceKF = kf;
  if (rig_.rgbd && (!current.synthetic || options_.syntheticKeyFramePoints)) {
    std::vector<std::pair<float, int>> byDepth;
    for (int i = 0; i < current.size(); ++i)
      if (current.depth[i] > 0) byDepth.emplace_back(current.depth[i], i);
    std::sort(byDepth.begin(), byDepth.end());
    int nPoints = 0, nMapped = 0;
    for (const auto& [d, i] : byDepth) {
      MapPoint* mp = current.points[i];
      bool create = !mp || mp->bad || mp->observations.empty();
      if (create) {
        if (mp) {
          kf->points[i] = nullptr;
          current.points[i] = nullptr;
        }
        auto X = current.unproject(i);
        if (X) {
          MapPoint* np = map_.createMapPoint(*X, kf);
          np->addObservation(kf, i);
          kf->addPoint(np, i);
          np->computeDistinctiveDescriptor();
          np->updateNormalAndDepth();
          current.points[i] = np;
          current.outlier[i] = 0;
        }
      }
      ++nPoints;
      if (kf->points[i]) ++nMapped;
      // ORB-SLAM2: every point closer than ThDepth, beyond it until rgbdKeyFramePoints are counted;
      // and here until the keyframe holds rgbdKeyFrameMinPoints map points
      if (d > rig_.closeDepth && nPoints > options_.rgbdKeyFramePoints &&
          nMapped >= options_.rgbdKeyFrameMinPoints)
        break;
    }
  }
  const double medianDepth = kf->sceneMedianDepth();
  mapper_.insertKeyFrame(kf);
  return {kf, medianDepth};
}

}  // namespace interpslam
