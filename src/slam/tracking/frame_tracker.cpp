#include "slam/tracking/frame_tracker.hpp"

#include <algorithm>
#include <unordered_set>

#include "features/orb_matcher.hpp"
#include "slam/tracking/frame_pose.hpp"
#include "util/error.hpp"

namespace interpslam {

void FrameTrackerOptions::validate() const {
  auto check = [](bool ok, const char* field, const char* range, double value) {
    requireOptionRange(ok, std::string("FrameTrackerOptions::") + field, range, value);
  };
  check(motionSearchRadius > 0, "motionSearchRadius", "positive", motionSearchRadius);
  check(motionMinMatches >= 0, "motionMinMatches", "at least 0", motionMinMatches);
  check(referenceRatio > 0 && referenceRatio <= 1, "referenceRatio", "in (0, 1]", referenceRatio);
  check(referenceRetryRatio > 0 && referenceRetryRatio <= 1, "referenceRetryRatio", "in (0, 1]",
        referenceRetryRatio);
  check(referenceMinMatches >= 0, "referenceMinMatches", "at least 0", referenceMinMatches);
  check(minInliers >= 0, "minInliers", "at least 0", minInliers);
}

FrameTracker::FrameTracker(const FrameTrackerOptions& options, const CameraRig& rig, const ScaleInfo& scale,
                           std::uint64_t seed)
    : options_(options), rig_(rig), scale_(scale), seed_(seed) {}

bool FrameTracker::trackWithMotionModel(Frame& current, const Frame& last, const Frame& lastReal,
                                        const SE3& velocity, FrameResult& r, const MapReadLock& lock) const {
  current.T_cw = velocity * (*last.T_cw);
  std::fill(current.points.begin(), current.points.end(), nullptr);
  std::fill(current.outlier.begin(), current.outlier.end(), 0);

  // the last frame's points, projected with the predicted pose. A real frame after synthesized
  // ones (FrameTrackerOptions::afterSynthesized): Union (RGB-D) also gets the last real frame's
  // points that the synthesized frame lacks, with descriptors from a real image; LastReal
  // (monocular) gets the last real frame's points only, the synthesized frames give just the
  // predicted pose
  ProjectedPoints c;
  std::unordered_set<const MapPoint*> seen;
  const bool afterSynth = !current.synthetic && last.synthetic && lastReal.T_cw && lastReal.size() > 0;
  const bool lastRealOnly = afterSynth && options_.afterSynthesized == AfterSynthesized::LastReal;
  if (afterSynth && !lastRealOnly)
    for (const MapPoint* mp : last.points) seen.insert(mp);
  for (const Frame* f : {lastRealOnly ? nullptr : &last, afterSynth ? &lastReal : nullptr}) {
    if (!f) continue;
    const bool extra = f == &lastReal;  // only points the synthesized frame did not have
    for (int i = 0; i < f->size(); ++i) {
      MapPoint* mp = f->points[i];
      if (!mp || mp->bad || f->outlier[i] || (extra && !seen.insert(mp).second)) continue;
      addProjectedPoint(c, mp, *current.T_cw, rig_, f->keysUn[i], f->descriptors.row(i));
    }
  }
  if (c.points.empty()) return false;
  ProjectionSearchOptions opt;
  opt.radius = options_.motionSearchRadius;
  opt.levelsBelow = 1;
  opt.levelsAbove = 1;
  opt.maxDistance = OrbMatcher::TH_HIGH;
  opt.nnRatio = 1.0f;
  opt.checkOrientation = true;
  std::vector<int> matches;
  int n =
      OrbMatcher::searchByProjection(c.query, current.grid, current.descriptors, scale_.scale, opt, matches);
  if (n < options_.motionMinMatches) {
    opt.radius *= 2;
    n = OrbMatcher::searchByProjection(c.query, current.grid, current.descriptors, scale_.scale, opt,
                                       matches);
  }
  if (n < options_.motionMinMatches) return false;
  for (std::size_t k = 0; k < matches.size(); ++k)
    if (matches[k] >= 0) current.points[matches[k]] = c.points[k];
  r.matches = n;
  int inliers = optimizeFramePose(current, lock);
  dropOutliers(current);
  return inliers >= options_.minInliers;
}

bool FrameTracker::trackReferenceKeyFrame(Frame& current, const Frame& last, const KeyFrame* ref,
                                          const Vocabulary* vocabulary, FrameResult& r,
                                          const MapReadLock& lock) const {
  // The reference keyframe's map points matched by descriptor, which needs no pose prior: with a
  // vocabulary through the direct index (ORB-SLAM2's SearchByBoW: the features under one node),
  // else against the whole frame (ratio and orientation tests). Where too few matches pass
  // (typically the first frame of a sudden turn, where the motion model has just failed) a looser
  // ratio is tried. The pose is optimized from the last frame's, as ORB-SLAM2 does; where that
  // leaves too few inliers (the frame turned too far from the last one) it is estimated from the
  // matches alone (PnP RANSAC, as relocalization does). Either must still pass the local map's
  // inlier count.
  if (!ref) return false;
  const int minMatches = options_.referenceMinMatches;
  std::vector<MapPoint*> mps;
  const bool byWords =
      options_.referenceByWords && vocabulary && !ref->bowFeatures.empty() && !current.descriptors.empty();
  FeatureVector features;
  std::vector<float> angles;
  if (byWords) {
    BowVector bow;
    vocabulary->transform(current.descriptors, bow, features, KeyFrame::kBowLevelsUp);
    angles = keypointAngles(current.keysUn);
  }
  auto match = [&](float ratio) {
    return byWords ? matchKeyFramePointsByWords(*ref, current, features, angles, ratio, mps, lock)
                   : matchKeyFramePoints(*ref, current, ratio, minMatches, mps, lock);
  };
  auto matches = match(options_.referenceRatio);
  if (static_cast<int>(matches.size()) < minMatches && options_.referenceRetryRatio > options_.referenceRatio) {
    matches = match(options_.referenceRetryRatio);
    r.referenceRetry = true;
  }
  r.referenceFallback = true;
  r.referenceByWords = byWords;
  r.matches = static_cast<int>(matches.size());
  if (static_cast<int>(matches.size()) < minMatches) return false;
  std::fill(current.points.begin(), current.points.end(), nullptr);
  std::fill(current.outlier.begin(), current.outlier.end(), 0);
  for (const auto& m : matches) current.points[m.trainIdx] = mps[m.queryIdx];
  current.T_cw = last.T_cw ? *last.T_cw : ref->T_cw;
  int inliers = optimizeFramePose(current, lock);
  if (inliers < options_.minInliers && options_.referencePnP) {
    inliers = poseFromMatches(current, matches, mps, seed_, lock);
    r.referencePnP = inliers >= options_.minInliers;
  }
  dropOutliers(current);
  return inliers >= options_.minInliers;
}

}  // namespace interpslam
