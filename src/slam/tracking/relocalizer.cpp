#include "slam/tracking/relocalizer.hpp"

#include <set>
#include <unordered_set>

#include "features/orb_matcher.hpp"
#include "slam/place_recognition.hpp"
#include "slam/tracking/frame_pose.hpp"
#include "vocabulary/bow_matcher.hpp"
#include "util/error.hpp"

namespace interpslam {

void RelocalizerOptions::validate() const {
  auto check = [](bool ok, const char* field, const char* range, double value) {
    requireOptionRange(ok, std::string("RelocalizerOptions::") + field, range, value);
  };
  check(relocalizationKeyFrames >= 1, "relocalizationKeyFrames", "at least 1", relocalizationKeyFrames);
  check(ratio > 0 && ratio <= 1, "ratio", "in (0, 1]", ratio);
  check(minMatches >= 0, "minMatches", "at least 0", minMatches);
  check(minInliers >= 0, "minInliers", "at least 0", minInliers);
  check(placeRatio > 0 && placeRatio <= 1, "placeRatio", "in (0, 1]", placeRatio);
  check(placeMinInliers >= 0, "placeMinInliers", "at least 0", placeMinInliers);
  check(placeSearchRadius > 0, "placeSearchRadius", "above 0", placeSearchRadius);
}

Relocalizer::Relocalizer(const RelocalizerOptions& options, const Map& map, std::uint64_t seed)
    : options_(options), map_(map), seed_(seed) {}

KeyFrame* Relocalizer::relocalize(Frame& current, KeyFrame* reference, bool lost, FrameResult& r,
                                  const MapReadLock& lock) const {
  std::set<KeyFrame*, ById> tried;
  if (lost)
    if (KeyFrame* kf = byPlace(current, tried, r, lock)) return kf;
  if (KeyFrame* kf = byRecent(current, reference, tried, r, lock)) return kf;
  return lost ? nullptr : byPlace(current, tried, r, lock);
}

KeyFrame* Relocalizer::byRecent(Frame& current, KeyFrame* reference, std::set<KeyFrame*, ById>& tried,
                                FrameResult& r, const MapReadLock& lock) const {
  // Candidate keyframes: the most recent ones and the last reference keyframe's neighbours.
  std::vector<KeyFrame*> all = map_.keyFrames();
  std::vector<KeyFrame*> candidates;
  std::set<KeyFrame*, ById> seen;
  auto add = [&](KeyFrame* kf) {
    if (kf && !kf->bad && seen.insert(kf).second) candidates.push_back(kf);
  };
  if (reference) {
    add(reference);
    for (KeyFrame* kf : reference->bestCovisibles(options_.relocalizationKeyFrames / 2)) add(kf);
  }
  for (auto it = all.rbegin();
       it != all.rend() && static_cast<int>(candidates.size()) < options_.relocalizationKeyFrames; ++it)
    add(*it);

  for (KeyFrame* kf : candidates) {
    tried.insert(kf);
    std::vector<MapPoint*> mps;
    auto matches = matchKeyFramePoints(*kf, current, options_.ratio, options_.minMatches, mps, lock);
    if (static_cast<int>(matches.size()) < options_.minMatches) continue;
    const int good = poseFromMatches(current, matches, mps, seed_, lock);
    if (good < options_.minInliers) continue;
    dropOutliers(current);
    r.matches = good;
    return kf;
  }
  return nullptr;
}

namespace {

// ORB-SLAM2's SearchByProjection(Frame, KeyFrame, ...) of relocalization: the keyframe's points the
// frame has not matched, projected with the frame's pose, searched in a window. Adds the matches to
// the frame's associations and returns how many.
int searchKeyFramePoints(Frame& current, const KeyFrame& kf, float radius, int maxDistance) {
  std::unordered_set<const MapPoint*> have(current.points.begin(), current.points.end());
  ProjectedPoints c;
  for (int i = 0; i < kf.size(); ++i) {
    MapPoint* mp = kf.points[i];
    if (mp && !mp->bad && !have.count(mp))
      addProjectedPoint(c, mp, *current.T_cw, *current.rig, kf.keysUn[i], kf.descriptors.row(i));
  }
  if (c.points.empty()) return 0;
  ProjectionSearchOptions opt;
  opt.radius = radius;
  opt.levelsBelow = 1;
  opt.levelsAbove = 1;
  opt.maxDistance = maxDistance;
  opt.nnRatio = 1.0f;
  opt.checkOrientation = true;
  std::vector<uint8_t> available(current.size());
  for (int i = 0; i < current.size(); ++i) available[i] = current.points[i] == nullptr;
  std::vector<int> matches;
  const int n = OrbMatcher::searchByProjection(c.query, current.grid, current.descriptors, current.scale->scale,
                                               opt, matches, available);
  for (std::size_t k = 0; k < matches.size(); ++k)
    if (matches[k] >= 0) current.points[matches[k]] = c.points[k];
  return n;
}

}  // namespace

KeyFrame* Relocalizer::byPlace(Frame& current, const std::set<KeyFrame*, ById>& tried, FrameResult& r,
                               const MapReadLock& lock) const {
  const Vocabulary* voc = map_.vocabulary();
  if (!voc || current.descriptors.empty()) return nullptr;
  BowVector bow;
  FeatureVector features;
  voc->transform(current.descriptors, bow, features, KeyFrame::kBowLevelsUp);
  const std::vector<float> frameAngles = keypointAngles(current.keysUn);
  for (KeyFrame* kf : relocalizationCandidatesOf(map_, bow)) {
    if (tried.count(kf)) continue;
    ++r.placeCandidates;
    std::vector<MapPoint*> mps;
    const std::vector<cv::DMatch> matches =
        matchKeyFramePointsByWords(*kf, current, features, frameAngles, options_.placeRatio, mps, lock);
    if (static_cast<int>(matches.size()) < options_.minMatches) continue;
    int good = poseFromMatches(current, matches, mps, seed_, lock);
    if (good < options_.minInliers) continue;
    dropOutliers(current);
    if (good < options_.placeMinInliers &&
        good + searchKeyFramePoints(current, *kf, options_.placeSearchRadius, OrbMatcher::TH_HIGH) >=
            options_.placeMinInliers) {
      good = optimizeFramePose(current, lock);
      dropOutliers(current);
    }
    if (good < options_.placeMinInliers) continue;
    r.matches = good;
    r.placeRelocalized = true;
    return kf;
  }
  return nullptr;
}

}  // namespace interpslam
