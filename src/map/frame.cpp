#include "map/frame.hpp"

#include <cmath>

#include "map/map_point.hpp"

namespace interpslam {

ScaleInfo ScaleInfo::fromExtractor(const OrbExtractor& e) {
  ScaleInfo s;
  s.levels = e.levels();
  s.scaleFactor = e.scaleFactor();
  s.logScaleFactor = std::log(s.scaleFactor);
  s.scale = e.scaleFactors();
  s.invScale = e.inverseScaleFactors();
  s.sigma2 = e.levelSigma2();
  s.invSigma2 = e.inverseLevelSigma2();
  return s;
}

int ScaleInfo::predictLevel(float maxDistance, float distance) const {
  float ratio = maxDistance / distance;
  int level = static_cast<int>(std::ceil(std::log(ratio) / logScaleFactor));
  if (level < 0) level = 0;
  if (level >= levels) level = levels - 1;
  return level;
}

Frame::Frame(std::uint64_t id_, double timestamp_, bool synthetic_, OrbFeatures f, const cv::Mat& depthImage,
             const ScaleInfo* scale_, const CameraRig* rig_)
    : id(id_),
      timestamp(timestamp_),
      synthetic(synthetic_),
      scale(scale_),
      rig(rig_),
      keys(std::move(f.keypoints)),
      keysUn(std::move(f.keypointsUn)),
      descriptors(std::move(f.descriptors)) {
  const int n = static_cast<int>(keysUn.size());
  uRight.assign(n, kNoRightCoordinate);
  depth.assign(n, -1.0f);
  if (!depthImage.empty()) {
    for (int i = 0; i < n; ++i) {
      int u = static_cast<int>(std::lround(keys[i].pt.x)), v = static_cast<int>(std::lround(keys[i].pt.y));
      if (u < 0 || v < 0 || u >= depthImage.cols || v >= depthImage.rows) continue;
      float d = depthImage.at<float>(v, u);
      if (d > 0 && std::isfinite(d)) {
        depth[i] = d;
        uRight[i] = keysUn[i].pt.x - static_cast<float>(rig->bf) / d;
      }
    }
  }
  grid.build(keysUn, rig->bounds);
  points.assign(n, nullptr);
  outlier.assign(n, 0);
}

std::optional<Eigen::Vector3d> Frame::unproject(int i) const {
  if (!T_cw || depth[i] <= 0) return std::nullopt;
  Eigen::Vector3d Xc = rig->camera.unproject({keysUn[i].pt.x, keysUn[i].pt.y}, depth[i]);
  return T_cw->inverse() * Xc;
}

bool Frame::isInFrustum(MapPoint* mp, float viewingCosLimit) const {
  mp->trackInView = false;
  const Eigen::Vector3d Xc = (*T_cw) * mp->position;
  if (Xc.z() <= 0) return false;
  const PinholeCamera& cam = rig->camera;
  const double iz = 1.0 / Xc.z();
  const float u = static_cast<float>(cam.fx * Xc.x() * iz + cam.cx);
  const float v = static_cast<float>(cam.fy * Xc.y() * iz + cam.cy);
  const cv::Rect2f& b = rig->bounds;
  if (u < b.x || u > b.x + b.width || v < b.y || v > b.y + b.height) return false;
  const Eigen::Vector3d O = cameraCenter();
  const Eigen::Vector3d PO = mp->position - O;
  const float dist = static_cast<float>(PO.norm());
  if (!mp->inScaleRange(dist)) return false;
  const float viewCos = static_cast<float>(PO.dot(mp->normal) / dist);
  if (viewCos < viewingCosLimit) return false;
  mp->trackInView = true;
  mp->trackProjX = u;
  mp->trackProjY = v;
  mp->trackProjXR = static_cast<float>(u - rig->bf * iz);
  mp->trackScaleLevel = scale->predictLevel(mp->maxDistance, dist);
  mp->trackViewCos = viewCos;
  return true;
}

int Frame::countTrackedPoints() const {
  int n = 0;
  for (int i = 0; i < size(); ++i)
    if (points[i] && !outlier[i] && !points[i]->bad) ++n;
  return n;
}

}  // namespace interpslam
