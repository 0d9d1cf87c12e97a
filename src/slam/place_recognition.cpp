#include "slam/place_recognition.hpp"

#include <algorithm>
#include <functional>
#include <map>
#include <set>

#include "geometry/se3.hpp"

namespace interpslam {

namespace {

// DetectRelocalizationCandidates and DetectLoopCandidates share this: the keyframes sharing words
// (but those in `exclude`, and those `admit` refuses when given) in the index, scored when they
// share enough, accumulated over covisible neighbours; only keyframes scoring >= minScore start a group.
std::vector<KeyFrame*> candidatesOf(const Map& map, const KeyframeDatabase& index, const BowVector& bow,
                                    const std::set<const KeyFrame*>& exclude, double minScore,
                                    const PlaceQueryOptions& options,
                                    const std::function<bool(const KeyFrame&)>& admit = {}) {
  std::vector<KeyFrame*> out;
  if (!map.vocabulary() || bow.empty()) return out;
  // keyframes sharing words with the frame, and how many
  std::map<KeyFrame*, int, ById> shared;
  int maxCommon = 0;
  for (const auto& [id, n] : index.sharedWords(bow)) {
    KeyFrame* kf = map.keyFrameById(id);
    if (!kf || kf->bad || exclude.count(kf) || (admit && !admit(*kf))) continue;
    shared[kf] = n;
    maxCommon = std::max(maxCommon, n);
  }
  if (shared.empty()) return out;
  const int minCommon = static_cast<int>(options.minCommonWordsRatio * maxCommon);
  std::map<KeyFrame*, double, ById> score;
  for (const auto& [kf, n] : shared)
    if (n > minCommon) score[kf] = Vocabulary::score(bow, kf->bow);
  if (score.empty()) return out;
  // accumulated over covisible neighbours that also scored; the best of each group represents it
  struct Group {
    KeyFrame* best;
    double accumulated;
  };
  std::vector<Group> groups;
  double bestAccumulated = 0;
  for (const auto& [kf, s] : score) {
    if (s < minScore) continue;
    double acc = s, bestScore = s;
    KeyFrame* best = kf;
    for (KeyFrame* n : kf->bestCovisibles(options.covisiblesPerCandidate)) {
      auto it = score.find(n);
      if (it == score.end()) continue;
      acc += it->second;
      if (it->second > bestScore) {
        bestScore = it->second;
        best = n;
      }
    }
    groups.push_back({best, acc});
    bestAccumulated = std::max(bestAccumulated, acc);
  }
  std::stable_sort(groups.begin(), groups.end(), [](const Group& a, const Group& b) {
    if (a.accumulated != b.accumulated) return a.accumulated > b.accumulated;
    return a.best->id < b.best->id;
  });
  std::set<KeyFrame*, ById> taken;
  for (const Group& g : groups)
    if (g.accumulated >= options.minAccumulatedRatio * bestAccumulated && taken.insert(g.best).second)
      out.push_back(g.best);
  return out;
}

}  // namespace

std::vector<KeyFrame*> relocalizationCandidatesOf(const Map& map, const BowVector& bow,
                                                  const PlaceQueryOptions& options) {
  return candidatesOf(map, map.placeIndex(), bow, {}, 0.0, options);
}

std::vector<KeyFrame*> loopCandidatesOf(const Map& map, const KeyFrame& kf, double minScore,
                                        const PlaceQueryOptions& options, double maxTurnDeg) {
  std::set<const KeyFrame*> exclude{&kf};
  for (const auto& [n, w] : kf.connections) exclude.insert(n);
  // the turn limit is checked for the keyframes that share words only (not the whole map)
  std::function<bool(const KeyFrame&)> withinTurn;
  if (maxTurnDeg < 180.0)
    withinTurn = [&kf, maxTurnDeg](const KeyFrame& k) {
      return rotationAngle(k.T_cw.R * kf.T_cw.R.transpose()) * 180.0 / M_PI <= maxTurnDeg;
    };
  return candidatesOf(map, map.placeIndex(), kf.bow, exclude, minScore, options, withinTurn);
}

std::vector<KeyFrame*> mergeCandidatesOf(const Map& map, const KeyFrame& kf, double minScore,
                                         const PlaceQueryOptions& options) {
  return candidatesOf(map, map.archiveIndex(), kf.bow, {}, minScore, options);
}

}  // namespace interpslam
