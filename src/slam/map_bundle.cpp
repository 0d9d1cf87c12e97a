#include "slam/map_bundle.hpp"

#include <mutex>
#include <shared_mutex>
#include <unordered_map>

#include "optim/bundle_adjuster.hpp"

namespace interpslam {

MapBundleStats bundleAdjustKeyFrames(Map& map, const std::vector<KeyFrame*>& local,
                                     const std::vector<KeyFrame*>& fixed, int iterations, bool alreadyLocked,
                                     bool fixOrigin, bool twoPasses, double synthesizedWeight) {
  MapBundleStats stats;
  BundleProblem p;
  std::vector<KeyFrame*> kfs;
  std::vector<MapPoint*> pts;
  std::map<KeyFrame*, int, ById> kfIndex;
  std::map<MapPoint*, int, ById> ptIndex;
  const PinholeCamera* cam = nullptr;
  double bf = 0;
  {
    std::shared_lock<std::shared_mutex> lock(map.mutex(), std::defer_lock);
    if (!alreadyLocked) lock.lock();
    auto addKF = [&](KeyFrame* kf, bool isFixed) {
      if (!kf || kf->bad || kfIndex.count(kf)) return;
      kfIndex[kf] = static_cast<int>(kfs.size());
      kfs.push_back(kf);
      p.poses.push_back(kf->T_cw);
      p.poseFixed.push_back(isFixed || (fixOrigin && kf->origin));
    };
    for (KeyFrame* kf : local) addKF(kf, false);
    for (KeyFrame* kf : fixed) addKF(kf, true);
    for (KeyFrame* kf : local) {
      if (!kf || kf->bad) continue;
      for (MapPoint* mp : kf->points)
        if (mp && !mp->bad && !ptIndex.count(mp)) {
          ptIndex[mp] = static_cast<int>(pts.size());
          pts.push_back(mp);
          p.points.push_back(mp->position);
        }
    }
    for (MapPoint* mp : pts) {
      for (const auto& [kf, idx] : mp->observations) {
        if (kf->bad) continue;
        if (!kfIndex.count(kf)) addKF(kf, true);
        const cv::KeyPoint& k = kf->keysUn[idx];
        p.observations.push_back({kfIndex[kf], ptIndex[mp], {k.pt.x, k.pt.y}, kf->uRight[idx],
                                  kf->scale->invSigma2[k.octave] * (kf->synthetic ? synthesizedWeight : 1.0)});
      }
    }
    if (!kfs.empty()) {
      cam = &kfs.front()->rig->camera;
      bf = kfs.front()->rig->bf;
    }
  }
  stats.keyFrames = static_cast<int>(kfs.size());
  for (char f : p.poseFixed) stats.fixedKeyFrames += f;
  stats.points = static_cast<int>(pts.size());
  stats.observations = static_cast<int>(p.observations.size());
  if (!cam || p.observations.empty() || stats.fixedKeyFrames == stats.keyFrames) return stats;

  BundleOptions opt;
  opt.firstIterations = twoPasses ? 5 : iterations;
  opt.secondIterations = twoPasses ? iterations : 0;
  opt.secondPass = twoPasses;
  BundleResult res = bundleAdjust(p, *cam, bf, opt);

  std::unique_lock<std::shared_mutex> lock(map.mutex(), std::defer_lock);
  if (!alreadyLocked) lock.lock();
  for (std::size_t i = 0; i < p.observations.size(); ++i) {
    if (!res.outlier[i]) continue;
    KeyFrame* kf = kfs[p.observations[i].pose];
    MapPoint* mp = pts[p.observations[i].point];
    if (kf->bad || mp->bad) continue;
    kf->erasePoint(mp);
    if (mp->eraseObservation(kf)) map.eraseMapPoint(mp);
    ++stats.outliers;
  }
  for (std::size_t k = 0; k < kfs.size(); ++k)
    if (!p.poseFixed[k] && !kfs[k]->bad) kfs[k]->T_cw = p.poses[k];
  for (std::size_t k = 0; k < pts.size(); ++k) {
    if (pts[k]->bad) continue;
    pts[k]->position = p.points[k];
    pts[k]->updateNormalAndDepth();
  }
  return stats;
}

}  // namespace interpslam
