#include "map/map_point.hpp"

#include <algorithm>

#include "features/descriptor_distance.hpp"
#include "map/key_frame.hpp"

namespace interpslam {

MapPoint::MapPoint(std::uint64_t id_, const Eigen::Vector3d& Xw, KeyFrame* ref)
    : id(id_), firstKeyFrameId(ref ? ref->id : 0), position(Xw), reference(ref) {}

void MapPoint::addObservation(KeyFrame* kf, int index) {
  if (observations.count(kf)) return;
  observations[kf] = index;
  numObservations += hasRightCoordinate(kf->uRight[index]) ? 2 : 1;
}

bool MapPoint::eraseObservation(KeyFrame* kf, bool cullWhenFew) {
  auto it = observations.find(kf);
  if (it == observations.end()) return false;
  numObservations -= hasRightCoordinate(kf->uRight[it->second]) ? 2 : 1;
  observations.erase(it);
  if (reference == kf) reference = observations.empty() ? nullptr : observations.begin()->first;
  if (numObservations <= (cullWhenFew ? 2 : 0)) {
    setBad();
    return true;
  }
  return false;
}

bool MapPoint::isObservedBy(const KeyFrame* kf) const {
  return observations.count(const_cast<KeyFrame*>(kf)) > 0;
}

int MapPoint::indexIn(const KeyFrame* kf) const {
  auto it = observations.find(const_cast<KeyFrame*>(kf));
  return it == observations.end() ? -1 : it->second;
}

void MapPoint::computeDistinctiveDescriptor() {
  std::vector<const uint8_t*> descs;
  descs.reserve(observations.size());
  for (const auto& [kf, idx] : observations)
    if (!kf->bad) descs.push_back(kf->descriptors.ptr<uint8_t>(idx));
  if (descs.empty()) return;
  const std::size_t n = descs.size();
  std::vector<int> dist(n * n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) dist[i * n + j] = dist[j * n + i] = descriptorDistance(descs[i], descs[j]);
  int best = INT32_MAX;
  std::size_t bestIdx = 0;
  std::vector<int> row(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::copy(dist.begin() + i * n, dist.begin() + (i + 1) * n, row.begin());
    std::nth_element(row.begin(), row.begin() + (n - 1) / 2, row.end());
    int median = row[(n - 1) / 2];
    if (median < best) {
      best = median;
      bestIdx = i;
    }
  }
  descriptor = cv::Mat(1, 32, CV_8U);
  std::memcpy(descriptor.data, descs[bestIdx], 32);
}

void MapPoint::updateNormalAndDepth() {
  if (observations.empty() || !reference) return;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  int count = 0;
  for (const auto& [kf, idx] : observations) {
    Eigen::Vector3d d = position - kf->cameraCenter();
    double len = d.norm();
    if (len > 0) {
      n += d / len;
      ++count;
    }
  }
  if (count > 0) normal = n / count;
  int refIdx = indexIn(reference);
  if (refIdx < 0) return;
  const float dist = static_cast<float>((position - reference->cameraCenter()).norm());
  const int level = reference->keysUn[refIdx].octave;
  const ScaleInfo& s = *reference->scale;
  maxDistance = dist * s.scale[level];
  minDistance = maxDistance / s.scale[s.levels - 1];
}

int MapPoint::predictLevel(float distance, const KeyFrame& kf) const {
  return kf.scale->predictLevel(maxDistance, distance);
}

void MapPoint::setBad() {
  bad = true;
  auto obs = std::move(observations);
  observations.clear();
  numObservations = 0;
  for (const auto& [kf, idx] : obs)
    if (idx >= 0 && idx < kf->size() && kf->points[idx] == this) kf->erasePoint(idx);
}

void MapPoint::replaceWith(MapPoint* other) {
  if (other == this || other == nullptr) return;
  auto obs = std::move(observations);
  observations.clear();
  numObservations = 0;
  bad = true;
  replacedBy = other;
  for (const auto& [kf, idx] : obs) {
    if (!other->isObservedBy(kf)) {
      kf->points[idx] = other;
      other->addObservation(kf, idx);
    } else {
      kf->erasePoint(idx);
    }
  }
  other->found += found.load();
  other->visible += visible.load();
  other->computeDistinctiveDescriptor();
}

MapPoint* MapPoint::resolve() {
  MapPoint* p = this;
  for (int guard = 0; p && p->bad && guard < 64; ++guard) p = p->replacedBy;
  return (p && !p->bad) ? p : nullptr;
}

}  // namespace interpslam
