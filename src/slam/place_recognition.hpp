#pragma once
// Place recognition on the map's place index (Map::placeIndex, bag-of-words vectors of the
// keyframes): ORB-SLAM2's KeyFrameDatabase::DetectRelocalizationCandidates and DetectLoopCandidates. The caller holds
// Map::mutex() (shared at least) for the whole call and while it uses the keyframes returned.
#include <vector>

#include "map/map.hpp"
#include "vocabulary/vocabulary.hpp"

namespace interpslam {

struct PlaceQueryOptions {
  double minCommonWordsRatio = 0.8;  // candidates share >= this x the most words any keyframe shares
  int covisiblesPerCandidate = 10;   // a candidate's score is accumulated over its best covisibles
  double minAccumulatedRatio = 0.75; // groups kept with >= this x the best accumulated score
};

// Keyframes (good, in the active map) that may see the place a frame with this bag-of-words vector sees,
// best accumulated score first (ties by id): for every keyframe sharing enough words, the L1 score,
// accumulated over its covisible neighbours that share words too; each group kept is represented by
// its best-scoring keyframe. Empty without a vocabulary or when nothing shares a word.
std::vector<KeyFrame*> relocalizationCandidatesOf(const Map& map, const BowVector& bow,
                                                  const PlaceQueryOptions& options = {});

// Keyframes that may close a loop with kf (ORB-SLAM2's DetectLoopCandidates): as above for kf's
// vector, but never kf or a keyframe connected to it in the covisibility graph, and only keyframes
// scoring at least minScore (the lowest score of kf's connected keyframes) start a group; and
// none whose orientation (as the map has it) differs from kf's by more than maxTurnDeg (the same
// appearance seen in another place, heading elsewhere; 180: no limit).
std::vector<KeyFrame*> loopCandidatesOf(const Map& map, const KeyFrame& kf, double minScore,
                                        const PlaceQueryOptions& options = {}, double maxTurnDeg = 180.0);

// Keyframes of archived maps (Map::archive, Map::archiveIndex) that may see what kf sees, by the
// same rules as loopCandidatesOf (nothing to exclude: no archived keyframe is connected to kf).
std::vector<KeyFrame*> mergeCandidatesOf(const Map& map, const KeyFrame& kf, double minScore,
                                         const PlaceQueryOptions& options = {});

}  // namespace interpslam
