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
}

}  // namespace interpslam
