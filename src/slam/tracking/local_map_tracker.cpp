#include "slam/tracking/local_map_tracker.hpp"

#include <algorithm>
#include <map>

#include "features/orb_matcher.hpp"
#include "slam/tracking/frame_pose.hpp"
#include "util/error.hpp"

namespace interpslam {

void LocalMapTrackerOptions::validate() const {
  auto check = [](bool ok, const char* field, const char* range, double value) {
    requireOptionRange(ok, std::string("LocalMapTrackerOptions::") + field, range, value);
  };
  check(maxKeyFrames >= 1, "maxKeyFrames", "at least 1", maxKeyFrames);
  check(covisiblesPerKeyFrame >= 0, "covisiblesPerKeyFrame", "at least 0", covisiblesPerKeyFrame);
  check(viewingCosLimit >= -1 && viewingCosLimit <= 1, "viewingCosLimit", "in [-1, 1]", viewingCosLimit);
  check(searchRadiusRgbd > 0, "searchRadiusRgbd", "positive", searchRadiusRgbd);
  check(searchRadiusMono > 0, "searchRadiusMono", "positive", searchRadiusMono);
  check(searchRadiusAfterRelocalization > 0, "searchRadiusAfterRelocalization", "positive",
        searchRadiusAfterRelocalization);
  check(frontalViewCos >= -1 && frontalViewCos <= 1, "frontalViewCos", "in [-1, 1]", frontalViewCos);
  check(radiusFactorFrontal > 0, "radiusFactorFrontal", "positive", radiusFactorFrontal);
  check(radiusFactorOblique > 0, "radiusFactorOblique", "positive", radiusFactorOblique);
  check(nnRatio > 0 && nnRatio <= 1, "nnRatio", "in (0, 1]", nnRatio);
  check(minInliers >= 0, "minInliers", "at least 0", minInliers);
  check(researchInlierRatio >= 0 && researchInlierRatio <= 1, "researchInlierRatio", "in [0, 1]",
        researchInlierRatio);
  check(minInliersAfterRelocalization >= 0, "minInliersAfterRelocalization", "at least 0",
        minInliersAfterRelocalization);
}

LocalMapTracker::LocalMapTracker(const LocalMapTrackerOptions& options, const CameraRig& rig,
                                 const ScaleInfo& scale)
    : options_(options), rig_(rig), scale_(scale) {}

void LocalMapTracker::reset() {
  keyFrames_.clear();
  points_.clear();
}

void LocalMapTracker::update(Frame& current, KeyFrame*& reference, const MapReadLock&) {
  // keyframes that see the current frame's points, weighted by how many
  std::map<KeyFrame*, int, ById> counter;
  for (int i = 0; i < current.size(); ++i) {
    MapPoint* mp = current.points[i];
    if (!mp) continue;
    if (mp->bad) {
      current.points[i] = nullptr;
      continue;
    }
    for (const auto& [kf, idx] : mp->observations) counter[kf]++;
  }
  keyFrames_.clear();
  KeyFrame* best = nullptr;
  int bestCount = 0;
  for (const auto& [kf, n] : counter) {
    if (kf->bad) continue;
    if (n > bestCount) {
      bestCount = n;
      best = kf;
    }
    keyFrames_.push_back(kf);
    kf->trackReferenceForFrame = current.id;
  }
  // neighbours, children, parent (up to maxKeyFrames keyframes)
  const std::size_t base = keyFrames_.size();
  const auto maxKeyFrames = static_cast<std::size_t>(options_.maxKeyFrames);
  for (std::size_t k = 0; k < base && keyFrames_.size() < maxKeyFrames; ++k) {
    KeyFrame* kf = keyFrames_[k];
    for (KeyFrame* n : kf->bestCovisibles(options_.covisiblesPerKeyFrame))
      if (!n->bad && n->trackReferenceForFrame != current.id) {
        n->trackReferenceForFrame = current.id;
        keyFrames_.push_back(n);
        break;
      }
    for (KeyFrame* c : kf->children)
      if (!c->bad && c->trackReferenceForFrame != current.id) {
        c->trackReferenceForFrame = current.id;
        keyFrames_.push_back(c);
        break;
      }
    KeyFrame* p = kf->parent;
    if (p && !p->bad && p->trackReferenceForFrame != current.id) {
      p->trackReferenceForFrame = current.id;
      keyFrames_.push_back(p);
    }
  }
  if (best) {
    reference = best;
    current.referenceKF = best;
  }
  points_.clear();
  for (KeyFrame* kf : keyFrames_)
    for (MapPoint* mp : kf->points)
      if (mp && !mp->bad && mp->trackReferenceForFrame != current.id) {
        mp->trackReferenceForFrame = current.id;
        points_.push_back(mp);
      }
}

namespace {

// Projection search of `points` (predicted positions, octaves, radius factors, descriptors) into a frame.
struct Candidates {
  std::vector<MapPoint*> points;
  ProjectionQuery query;
};

}  // namespace

int LocalMapTracker::search(Frame& current, bool justRelocalized, bool countVisible, int& inView,
                            const MapReadLock&) {
  // a synthesized frame is no observation: it leaves the points' visible/found counts (which
  // decide their culling) alone
  const int seen = current.synthetic || !countVisible ? 0 : 1;
  inView = 0;
  for (MapPoint* mp : current.points)
    if (mp && !mp->bad) {
      mp->visible += seen;
      mp->lastFrameSeen = current.id;
      mp->trackInView = false;
      ++inView;
    }
  Candidates c;
  for (MapPoint* mp : points_) {
    if (mp->lastFrameSeen == current.id || mp->bad) continue;
    if (current.isInFrustum(mp, options_.viewingCosLimit)) {
      mp->visible += seen;
      c.points.push_back(mp);
      c.query.positions.emplace_back(mp->trackProjX, mp->trackProjY);
      c.query.octaves.push_back(mp->trackScaleLevel);
      c.query.radiusFactors.push_back(mp->trackViewCos > options_.frontalViewCos
                                          ? options_.radiusFactorFrontal
                                          : options_.radiusFactorOblique);
      c.query.descriptors.push_back(mp->descriptor);
    }
  }
  inView += static_cast<int>(c.points.size());
  if (c.points.empty()) return 0;
  ProjectionSearchOptions opt;
  opt.radius = rig_.rgbd ? options_.searchRadiusRgbd : options_.searchRadiusMono;
  if (justRelocalized) opt.radius = options_.searchRadiusAfterRelocalization;
  opt.levelsBelow = 1;
  opt.levelsAbove = 0;
  opt.maxDistance = OrbMatcher::TH_HIGH;
  opt.nnRatio = options_.nnRatio;
  std::vector<uint8_t> available(current.size(), 1);
  for (int i = 0; i < current.size(); ++i)
    if (current.points[i] && !current.points[i]->observations.empty()) available[i] = 0;
  std::vector<int> matches;
  int n = OrbMatcher::searchByProjection(c.query, current.grid, current.descriptors, scale_.scale, opt,
                                         matches, available);
  for (std::size_t k = 0; k < matches.size(); ++k)
    if (matches[k] >= 0) current.points[matches[k]] = c.points[k];
  return n;
}

bool LocalMapTracker::track(Frame& current, KeyFrame*& reference, bool justRelocalized,
                            bool afterRelocalization, FrameResult& r, const MapReadLock& lock) {
  update(current, reference, lock);
  r.localKeyFrames = static_cast<int>(keyFrames_.size());
  int found = search(current, justRelocalized, true, r.inView, lock);
  r.matches += found;
  std::fill(current.outlier.begin(), current.outlier.end(), 0);
  optimizeFramePose(current, lock);
  // Most matches outliers (a blurred onset, a poor prediction): the ones dropped may have taken
  // keypoints from their right points, so search again around the optimized pose.
  const float ratio = options_.researchInlierRatio;
  if (ratio > 0) {
    int matched = 0, good = 0;
    for (int i = 0; i < current.size(); ++i) {
      const MapPoint* mp = current.points[i];
      if (!mp || mp->observations.empty()) continue;
      ++matched;
      if (!current.outlier[i]) ++good;
    }
    if (matched > 0 && good < ratio * matched) {
      // the dropped points are candidates of the second search again (the first marked them seen)
      for (int i = 0; i < current.size(); ++i)
        if (current.outlier[i] && current.points[i]) {
          current.points[i]->lastFrameSeen = UINT64_MAX;
          current.points[i] = nullptr;
        }
      std::fill(current.outlier.begin(), current.outlier.end(), 0);
      int inView = 0;
      search(current, justRelocalized, false, inView, lock);
      optimizeFramePose(current, lock);
      r.researched = true;
    }
  }
  int inliers = 0;
  r.inliersFromSynthesized = 0;
  std::vector<double> ages;
  for (int i = 0; i < current.size(); ++i) {
    MapPoint* mp = current.points[i];
    if (!mp) continue;
    if (!current.outlier[i]) {
      if (!current.synthetic) mp->found++;
      if (!mp->observations.empty()) {
        ++inliers;
        if (mp->reference) {
          if (mp->reference->synthetic) ++r.inliersFromSynthesized;
          ages.push_back(current.timestamp - mp->reference->timestamp);
        }
      }
    }
  }
  if (!ages.empty()) {
    std::nth_element(ages.begin(), ages.begin() + ages.size() / 2, ages.end());
    r.inlierAgeMedian = ages[ages.size() / 2];
  }
  r.inliers = inliers;
  if (afterRelocalization && inliers < options_.minInliersAfterRelocalization) return false;
  return inliers >= options_.minInliers;
}

}  // namespace interpslam
