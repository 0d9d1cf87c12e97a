#include "map/map.hpp"

namespace interpslam {

KeyFrame* Map::createKeyFrame(const Frame& frame) {
  keyFrameStore_.push_back(std::make_unique<KeyFrame>(nextKeyFrameId_++, frame));
  KeyFrame* kf = keyFrameStore_.back().get();
  keyFrames_.insert(kf);
  if (vocabulary_ && !kf->descriptors.empty()) {
    vocabulary_->transform(kf->descriptors, kf->bow, kf->bowFeatures, KeyFrame::kBowLevelsUp);
    placeIndex_.add(kf->id, kf->bow);
  }
  if (!origin_) {
    origin_ = kf;
    kf->origin = true;
  }
  return kf;
}

MapPoint* Map::createMapPoint(const Eigen::Vector3d& Xw, KeyFrame* reference) {
  mapPointStore_.push_back(std::make_unique<MapPoint>(nextPointId_++, Xw, reference));
  MapPoint* mp = mapPointStore_.back().get();
  mapPoints_.insert(mp);
  return mp;
}

void Map::purgeBad() {
  for (auto it = keyFrames_.begin(); it != keyFrames_.end();) {
    if ((*it)->bad) {
      placeIndex_.erase((*it)->id);
      it = keyFrames_.erase(it);
    } else {
      ++it;
    }
  }
  for (auto it = mapPoints_.begin(); it != mapPoints_.end();) it = (*it)->bad ? mapPoints_.erase(it) : std::next(it);
}

void Map::clear() {
  for (KeyFrame* kf : keyFrames_) kf->bad = true;
  for (MapPoint* mp : mapPoints_) mp->bad = true;
  keyFrames_.clear();
  mapPoints_.clear();
  placeIndex_.clear();
  origin_ = nullptr;
  ++epoch_;
}

void Map::archive() {
  purgeBad();
  Archived a;
  a.keyFrames.swap(keyFrames_);
  a.mapPoints.swap(mapPoints_);
  for (KeyFrame* kf : a.keyFrames)
    if (placeIndex_.contains(kf->id)) archiveIndex_.add(kf->id, kf->bow);
  placeIndex_.clear();
  archived_.push_back(std::move(a));
  origin_ = nullptr;
  ++epoch_;
}

int Map::archivedMapOf(const KeyFrame* kf) const {
  for (std::size_t i = 0; i < archived_.size(); ++i)
    if (archived_[i].keyFrames.count(const_cast<KeyFrame*>(kf))) return static_cast<int>(i);
  return -1;
}

void Map::mergeArchived(int which, const Similarity& W, KeyFrame* root, KeyFrame* attachTo) {
  Archived& a = archived_.at(static_cast<std::size_t>(which));
  const Similarity Winv = W.inverse();
  for (MapPoint* mp : a.mapPoints) {
    if (mp->bad) continue;
    mp->position = W * mp->position;
    mapPoints_.insert(mp);
  }
  for (KeyFrame* kf : a.keyFrames) {
    archiveIndex_.erase(kf->id);
    if (kf->bad) continue;
    kf->T_cw = (Similarity(kf->T_cw) * Winv).toSE3();
    kf->origin = false;
    keyFrames_.insert(kf);
    if (!kf->bow.empty()) placeIndex_.add(kf->id, kf->bow);
  }
  // the path from root up to the old root reversed, then root hangs from attachTo
  KeyFrame* below = nullptr;
  for (KeyFrame* k = root; k;) {
    KeyFrame* up = k->parent;
    if (up) up->children.erase(k);
    k->parent = below;
    if (below) below->children.insert(k);
    below = k;
    k = up;
  }
  root->parent = attachTo;
  attachTo->children.insert(root);
  // distances and normals follow the moved keyframes (and a Sim3's scale)
  for (MapPoint* mp : a.mapPoints)
    if (!mp->bad) mp->updateNormalAndDepth();
  a.keyFrames.clear();
  a.mapPoints.clear();
  ++epoch_;
}

}  // namespace interpslam
