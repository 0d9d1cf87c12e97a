#pragma once
// The Map: every keyframe and map point, owned here for the whole run (culled ones are flagged bad
// and dropped from the active sets, never freed, so no pointer held by tracking dangles).
//
// Locking scheme (one lock for the whole map, written down here and nowhere else):
//  - Map::mutex() is a shared_mutex that guards all mutable state of the map, its keyframes
//    (pose, points, connections, tree, bad) and its map points (position, observations,
//    descriptor, normal, distances, bad).
//  - Tracking holds it shared while it reads the map for one frame (search by projection, local
//    map, pose optimization input) and exclusive while it writes (initialization, creating a
//    keyframe and its new RGB-D points).
//  - Local mapping holds it exclusive for each mutation step (insert keyframe, cull points,
//    triangulate/insert, fuse, cull keyframes) and for writing bundle adjustment results back;
//    the BA solve itself runs unlocked on copies, and the write-back skips what turned bad.
//  - MapPoint::visible/found are atomic. The track* fields of MapPoint/KeyFrame are touched only by
//    the tracking thread, the fuse/localBA fields only by local mapping.
//  - The place index (the keyframes' bag-of-words vectors in an inverted index, when a vocabulary
//    is set) is map state like the rest: written by createKeyFrame / eraseKeyFrame / purgeBad /
//    clear under the exclusive lock, queried under the shared one.
//  - Loop closing (slam/loop_closing) detects and computes a loop under the shared lock, and
//    corrects the map (poses, points, fusion, the essential graph; the result of a global bundle
//    adjustment) under the exclusive one, but only with the FrameGate closed (tracking between two
//    real frames, no attempt of the interpolation layer open, see slam/frame_gate.hpp) and local
//    mapping idle; it logs each correction (addCorrection) so that tracking can carry the poses of
//    its last frames into the corrected map. The global bundle adjustment solves unlocked on copies.
//  - Frames are private to tracking. With --sequential everything runs on one thread and the
//    locks are uncontended.
#include <memory>
#include <mutex>
#include <set>
#include <shared_mutex>
#include <vector>

#include "geometry/umeyama.hpp"
#include "map/key_frame.hpp"
#include "map/map_point.hpp"
#include "vocabulary/keyframe_database.hpp"
#include "vocabulary/vocabulary.hpp"

namespace interpslam {

// A function that needs Map::mutex() held by its caller takes the caller's lock, so that the
// signature says so: MapReadLock (held shared: reads) or MapWriteLock (held exclusive: writes).
using MapReadLock = std::shared_lock<std::shared_mutex>;
using MapWriteLock = std::unique_lock<std::shared_mutex>;

class Map {
 public:
  std::shared_mutex& mutex() const { return mutex_; }

  // The vocabulary of the place index (nullptr: none, keyframes get no bag-of-words vectors). Set
  // before the first keyframe.
  void setVocabulary(std::shared_ptr<const Vocabulary> vocabulary) { vocabulary_ = std::move(vocabulary); }
  const Vocabulary* vocabulary() const { return vocabulary_.get(); }
  // The keyframes in the map by bag-of-words vector (ids are KeyFrame::id; empty without a vocabulary).
  const KeyframeDatabase& placeIndex() const { return placeIndex_; }
  // The keyframe of an id (any keyframe ever created, bad ones too); nullptr for an unknown id.
  KeyFrame* keyFrameById(std::uint64_t id) const {
    return id < keyFrameStore_.size() ? keyFrameStore_[id].get() : nullptr;
  }

  // With a vocabulary, the keyframe gets its bag-of-words vectors (KeyFrame::bow, bowFeatures) and
  // joins the place index.
  KeyFrame* createKeyFrame(const Frame& frame);
  MapPoint* createMapPoint(const Eigen::Vector3d& Xw, KeyFrame* reference);
  void eraseKeyFrame(KeyFrame* kf) {
    keyFrames_.erase(kf);
    placeIndex_.erase(kf->id);
  }
  void eraseMapPoint(MapPoint* mp) { mapPoints_.erase(mp); }

  std::vector<KeyFrame*> keyFrames() const { return {keyFrames_.begin(), keyFrames_.end()}; }
  std::vector<MapPoint*> mapPoints() const { return {mapPoints_.begin(), mapPoints_.end()}; }
  std::size_t numKeyFrames() const { return keyFrames_.size(); }
  std::size_t numMapPoints() const { return mapPoints_.size(); }
  std::uint64_t keyFramesCreated() const { return nextKeyFrameId_; }
  std::uint64_t pointsCreated() const { return nextPointId_; }
  KeyFrame* origin() const { return origin_; }

  // Loop closing's corrections of the map, in order: each the similarity that takes world
  // coordinates near the keyframe where it was made from before the correction to after it (a loop
  // closure, a global bundle adjustment). Tracking and the interpolation layer carry the poses they
  // keep between frames through them (correctionSince). Under mutex() like the rest.
  void addCorrection(const Similarity& S) { corrections_.push_back(S); }
  std::size_t corrections() const { return corrections_.size(); }
  // The corrections from index `since` on, composed (identity when none).
  Similarity correctionSince(std::size_t since) const {
    Similarity S;
    for (std::size_t i = since; i < corrections_.size(); ++i) S = corrections_[i] * S;
    return S;
  }

  // Drops keyframes and points flagged bad from the active sets.
  void purgeBad();
  // Forgets the active map (tracking reset); objects stay allocated until the Map dies.
  void clear();

  // Whether kf is in the active map (not culled, reset or archived).
  bool isActive(const KeyFrame* kf) const { return keyFrames_.count(const_cast<KeyFrame*>(kf)) > 0; }
  // Sets the active map aside instead of forgetting it (a tracking reset that gives up on a mature
  // map): its keyframes and points stay good, in their own world, but leave the active sets, and
  // their bag-of-words vectors move to the archive's place index, where loop closing looks for them
  // to merge the map back in (mergeArchived). The next keyframe starts a new active map.
  void archive();
  // The archive's place index (ids are KeyFrame::id), and which archived map holds a keyframe (-1:
  // none). A map merged back in is empty in the archive.
  const KeyframeDatabase& archiveIndex() const { return archiveIndex_; }
  int archivedMapOf(const KeyFrame* kf) const;
  std::size_t archivedMaps() const { return archived_.size(); }
  std::size_t archivedKeyFrames() const { return archiveIndex_.size(); }
  // Moves archived map `which` into the active map: W (its world -> the active world; a Sim3 for
  // monocular) applied to its keyframes' poses and its points; its keyframes join the place index.
  // Its spanning tree is re-rooted at `root` (one of its keyframes), which becomes a child of
  // `attachTo` (an active keyframe); its first keyframe is no longer an origin (the active map's
  // stays the one fixed).
  void mergeArchived(int which, const Similarity& W, KeyFrame* root, KeyFrame* attachTo);
  // Counts clear(), archive() and mergeArchived(): work on a copy of the map's keyframes (the
  // global bundle adjustment) that began in another epoch is stale.
  std::uint64_t epoch() const { return epoch_; }

 private:
  mutable std::shared_mutex mutex_;
  std::vector<std::unique_ptr<KeyFrame>> keyFrameStore_;
  std::vector<std::unique_ptr<MapPoint>> mapPointStore_;
  std::set<KeyFrame*, ById> keyFrames_;
  std::set<MapPoint*, ById> mapPoints_;
  std::uint64_t nextKeyFrameId_ = 0, nextPointId_ = 0;
  KeyFrame* origin_ = nullptr;
  std::shared_ptr<const Vocabulary> vocabulary_;
  KeyframeDatabase placeIndex_;
  std::vector<Similarity> corrections_;
  struct Archived {
    std::set<KeyFrame*, ById> keyFrames;
    std::set<MapPoint*, ById> mapPoints;
  };
  std::vector<Archived> archived_;
  KeyframeDatabase archiveIndex_;
  std::uint64_t epoch_ = 0;
};

}  // namespace interpslam
