#include "map/key_frame.hpp"

#include <algorithm>

namespace interpslam {

KeyFrame::KeyFrame(std::uint64_t id_, const Frame& f)
    : id(id_),
      frameId(f.id),
      timestamp(f.timestamp),
      synthetic(f.synthetic),
      scale(f.scale),
      rig(f.rig),
      keysUn(f.keysUn),
      descriptors(f.descriptors.clone()),
      uRight(f.uRight),
      depth(f.depth),
      grid(f.grid),
      T_cw(f.T_cw.value_or(SE3())),
      points(f.points) {}

std::optional<Eigen::Vector3d> KeyFrame::unproject(int i) const {
  if (depth[i] <= 0) return std::nullopt;
  return T_cw.inverse() * rig->camera.unproject({keysUn[i].pt.x, keysUn[i].pt.y}, depth[i]);
}

void KeyFrame::erasePoint(MapPoint* mp) {
  int idx = mp->indexIn(this);
  if (idx >= 0 && points[idx] == mp) points[idx] = nullptr;
}

int KeyFrame::trackedPoints(int minObs) const {
  int n = 0;
  for (MapPoint* mp : points)
    if (mp && !mp->bad && (minObs <= 0 || mp->numObservations >= minObs)) ++n;
  return n;
}

std::vector<MapPoint*> KeyFrame::goodPoints() const {
  std::vector<MapPoint*> out;
  for (MapPoint* mp : points)
    if (mp && !mp->bad) out.push_back(mp);
  return out;
}

std::vector<uint8_t> KeyFrame::goodPointMask() const {
  std::vector<uint8_t> mask(points.size(), 0);
  for (std::size_t i = 0; i < points.size(); ++i) mask[i] = points[i] && !points[i]->bad;
  return mask;
}

void KeyFrame::updateOrder() {
  std::vector<std::pair<int, KeyFrame*>> v;
  for (const auto& [kf, w] : connections) v.emplace_back(w, kf);
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second->id < b.second->id;
  });
  ordered.clear();
  orderedWeights.clear();
  for (const auto& [w, kf] : v) {
    ordered.push_back(kf);
    orderedWeights.push_back(w);
  }
}

void KeyFrame::addConnection(KeyFrame* kf, int w) {
  auto it = connections.find(kf);
  if (it != connections.end() && it->second == w) return;
  connections[kf] = w;
  updateOrder();
}

void KeyFrame::eraseConnection(KeyFrame* kf) {
  if (connections.erase(kf)) updateOrder();
}

void KeyFrame::updateConnections() {
  std::map<KeyFrame*, int, ById> counter;
  for (MapPoint* mp : points) {
    if (!mp || mp->bad) continue;
    for (const auto& [kf, idx] : mp->observations)
      if (kf != this && !kf->bad) counter[kf]++;
  }
  if (counter.empty()) return;
  constexpr int kThreshold = 15;
  int maxW = 0;
  KeyFrame* maxKF = nullptr;
  std::map<KeyFrame*, int, ById> kept;
  for (const auto& [kf, w] : counter) {
    if (w > maxW) {
      maxW = w;
      maxKF = kf;
    }
    if (w >= kThreshold) {
      kept[kf] = w;
      kf->addConnection(this, w);
    }
  }
  if (kept.empty()) {
    kept[maxKF] = maxW;
    maxKF->addConnection(this, maxW);
  }
  // neighbours that are no longer connected forget us
  for (const auto& [kf, w] : connections)
    if (!kept.count(kf)) kf->eraseConnection(this);
  connections = std::move(kept);
  updateOrder();
  if (!parent && !origin && !ordered.empty()) {
    parent = ordered.front();
    parent->children.insert(this);
  }
}

std::vector<KeyFrame*> KeyFrame::bestCovisibles(int n) const {
  if (static_cast<int>(ordered.size()) <= n) return ordered;
  return {ordered.begin(), ordered.begin() + n};
}

int KeyFrame::weight(KeyFrame* kf) const {
  auto it = connections.find(kf);
  return it == connections.end() ? 0 : it->second;
}

float KeyFrame::sceneMedianDepth() const {
  std::vector<float> depths;
  const Eigen::Vector3d r2 = T_cw.R.row(2).transpose();
  for (MapPoint* mp : points)
    if (mp && !mp->bad) depths.push_back(static_cast<float>(r2.dot(mp->position) + T_cw.t.z()));
  if (depths.empty()) return -1.0f;
  std::nth_element(depths.begin(), depths.begin() + (depths.size() - 1) / 2, depths.end());
  return depths[(depths.size() - 1) / 2];
}

void KeyFrame::setBad() {
  if (origin || bad) return;
  for (const auto& [kf, w] : connections) kf->eraseConnection(this);
  for (int i = 0; i < size(); ++i) {
    MapPoint* mp = points[i];
    if (mp && !mp->bad) mp->eraseObservation(this);
    points[i] = nullptr;
  }
  connections.clear();
  ordered.clear();
  orderedWeights.clear();
  // re-parent children: each child goes to its most covisible keyframe among the parent and the
  // children already re-parented (ORB-SLAM2's scheme), otherwise to our parent
  std::set<KeyFrame*, ById> candidates;
  if (parent) candidates.insert(parent);
  bool progress = true;
  while (!children.empty() && progress) {
    progress = false;
    KeyFrame *bestChild = nullptr, *bestParent = nullptr;
    int bestW = -1;
    for (KeyFrame* child : children) {
      if (child->bad) continue;
      for (KeyFrame* cand : candidates) {
        int w = child->weight(cand);
        if (w > bestW) {
          bestW = w;
          bestChild = child;
          bestParent = cand;
        }
      }
    }
    if (bestChild && bestW > 0) {
      bestChild->parent = bestParent;
      bestParent->children.insert(bestChild);
      candidates.insert(bestChild);
      children.erase(bestChild);
      progress = true;
    }
  }
  for (KeyFrame* child : children) {
    child->parent = parent;
    if (parent) parent->children.insert(child);
  }
  children.clear();
  if (parent) {
    parent->children.erase(this);
    T_cp = T_cw * parent->T_cw.inverse();
  }
  culled = parent != nullptr;
  bad = true;
}

}  // namespace interpslam
