#include "slam/point_fusion.hpp"

#include <algorithm>

#include "features/descriptor_distance.hpp"
#include "features/orb_matcher.hpp"

namespace interpslam {

namespace {

// Chi-square bounds at 95% in units of the keypoint level's sigma (ORB-SLAM2 rounds 5.991 here).
constexpr double kChi2TwoDofFuse = 5.99;
constexpr double kChi2ThreeDof = 7.8;  // with the virtual right coordinate (RGB-D)
// A point is matched only from within 60 degrees of its mean view (cos 0.5).
constexpr double kMinViewCos = 0.5;

}  // namespace

int fusePoints(Map& map, KeyFrame* target, const std::vector<MapPoint*>& points, const FuseOptions& o,
               const MapWriteLock&) {
  const PinholeCamera& cam = target->rig->camera;
  const ScaleInfo& sc = *target->scale;
  const Eigen::Vector3d Ow = target->cameraCenter();
  const cv::Rect2f& b = target->rig->bounds;
  std::vector<int> cand;
  int fused = 0;
  for (MapPoint* mp : points) {
    if (!mp || mp->bad || mp->isObservedBy(target)) continue;
    const Eigen::Vector3d Xc = target->T_cw * mp->position;
    if (Xc.z() <= 0) continue;
    const double u = cam.fx * Xc.x() / Xc.z() + cam.cx, v = cam.fy * Xc.y() / Xc.z() + cam.cy;
    if (u < b.x || u > b.x + b.width || v < b.y || v > b.y + b.height) continue;
    const Eigen::Vector3d PO = mp->position - Ow;
    const float dist = static_cast<float>(PO.norm());
    if (!mp->inScaleRange(dist)) continue;
    if (PO.dot(mp->normal) < kMinViewCos * dist) continue;
    const int level = sc.predictLevel(mp->maxDistance, dist);
    const float radius = o.radius * sc.scale[level];
    target->grid.featuresInArea(static_cast<float>(u), static_cast<float>(v), radius, std::max(0, level - 1), level,
                                cand);
    const double ur = u - target->rig->bf / Xc.z();
    int bestDist = 256, bestIdx = -1;
    for (int idx : cand) {
      const cv::KeyPoint& k = target->keysUn[idx];
      if (o.reprojectionCheck) {
        const double du = u - k.pt.x, dv = v - k.pt.y;
        double e2 = du * du + dv * dv;
        double chi = kChi2TwoDofFuse;
        if (hasRightCoordinate(target->uRight[idx])) {
          const double dr = ur - target->uRight[idx];
          e2 += dr * dr;
          chi = kChi2ThreeDof;
        }
        if (e2 * sc.invSigma2[k.octave] > chi) continue;
      }
      int d = descriptorDistance(mp->descriptor, 0, target->descriptors, idx);
      if (d < bestDist) {
        bestDist = d;
        bestIdx = idx;
      }
    }
    if (bestIdx < 0 || bestDist > OrbMatcher::TH_LOW) continue;
    MapPoint* existing = target->points[bestIdx];
    if (existing && !existing->bad) {
      if (existing == mp) continue;
      if (!o.givenPointWins && existing->numObservations > mp->numObservations) {
        mp->replaceWith(existing);
        map.eraseMapPoint(mp);
      } else {
        existing->replaceWith(mp);
        map.eraseMapPoint(existing);
      }
    } else {
      mp->addObservation(target, bestIdx);
      target->addPoint(mp, bestIdx);
    }
    ++fused;
  }
  return fused;
}

}  // namespace interpslam
