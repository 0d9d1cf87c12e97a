#include "slam/tracking/relocalizer.hpp"

#include <set>

#include "slam/tracking/frame_pose.hpp"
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
}

Relocalizer::Relocalizer(const RelocalizerOptions& options, const Map& map, std::uint64_t seed)
    : options_(options), map_(map), seed_(seed) {}

KeyFrame* Relocalizer::relocalize(Frame& current, KeyFrame* reference, FrameResult& r,
                                  const MapReadLock& lock) const {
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

}  // namespace interpslam
