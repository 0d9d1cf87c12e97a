#include "slam/tracking/frame_pose.hpp"

#include <algorithm>

#include "features/orb_matcher.hpp"
#include "geometry/pnp.hpp"
#include "optim/pose_optimizer.hpp"
#include "vocabulary/bow_matcher.hpp"

namespace interpslam {

int optimizeFramePose(Frame& frame, const MapReadLock&) {
  std::vector<PoseObservation> obs;
  std::vector<int> index;
  for (int i = 0; i < frame.size(); ++i) {
    MapPoint* mp = frame.points[i];
    if (!mp || mp->bad) continue;
    const cv::KeyPoint& k = frame.keysUn[i];
    obs.push_back({mp->position, {k.pt.x, k.pt.y}, frame.uRight[i], frame.scale->invSigma2[k.octave]});
    index.push_back(i);
  }
  if (obs.size() < 3) return 0;
  auto res = optimizePose(*frame.T_cw, obs, frame.rig->camera, frame.rig->bf);
  frame.T_cw = res.T_cw;
  for (std::size_t k = 0; k < index.size(); ++k) frame.outlier[index[k]] = res.inlier[k] ? 0 : 1;
  return res.inliers;
}

void dropOutliers(Frame& frame) {
  for (int i = 0; i < frame.size(); ++i)
    if (frame.outlier[i]) {
      frame.points[i] = nullptr;
      frame.outlier[i] = 0;
    }
}

std::vector<cv::DMatch> matchKeyFramePoints(const KeyFrame& kf, const Frame& frame, float nnRatio,
                                            int minPoints, std::vector<MapPoint*>& points,
                                            const MapReadLock&) {
  std::vector<cv::KeyPoint> kps;
  cv::Mat descs;
  points.clear();
  for (int i = 0; i < kf.size(); ++i) {
    MapPoint* mp = kf.points[i];
    if (!mp || mp->bad) continue;
    kps.push_back(kf.keysUn[i]);
    descs.push_back(kf.descriptors.row(i));
    points.push_back(mp);
  }
  if (static_cast<int>(points.size()) < minPoints) return {};
  BruteForceOptions bo;
  bo.maxDistance = OrbMatcher::TH_LOW;
  bo.nnRatio = nnRatio;
  bo.checkOrientation = true;
  return OrbMatcher::matchBruteForce(kps, descs, frame.keysUn, frame.descriptors, bo);
}

std::vector<cv::DMatch> matchKeyFramePointsByWords(const KeyFrame& kf, const Frame& frame,
                                                   const FeatureVector& frameFeatures,
                                                   const std::vector<float>& frameAngles, float nnRatio,
                                                   std::vector<MapPoint*>& points, const MapReadLock&) {
  points.clear();
  const std::vector<uint8_t> usable = kf.goodPointMask();
  const std::vector<float> kfAngles = keypointAngles(kf.keysUn);
  BowMatchOptions bo;
  bo.nnRatio = nnRatio;
  std::vector<int> byWord;
  matchByWords(kf.bowFeatures, kf.descriptors, kfAngles, usable, frameFeatures, frame.descriptors, frameAngles, bo,
               byWord);
  std::vector<cv::DMatch> matches;
  for (int i = 0; i < kf.size(); ++i)
    if (byWord[i] >= 0) {
      matches.emplace_back(static_cast<int>(points.size()), byWord[i], 0.f);
      points.push_back(kf.points[i]);
    }
  return matches;
}

int poseFromMatches(Frame& frame, const std::vector<cv::DMatch>& matches, const std::vector<MapPoint*>& mps,
                    std::uint64_t seed, const MapReadLock& lock) {
  std::vector<Eigen::Vector3d> obj;
  std::vector<Eigen::Vector2d> img;
  for (const auto& m : matches) {
    obj.push_back(mps[m.queryIdx]->position);
    const cv::Point2f& p = frame.keysUn[m.trainIdx].pt;
    img.emplace_back(p.x, p.y);
  }
  PnPParams pp;
  pp.seed = seed;
  PnPResult pnp = estimatePosePnP(obj, img, frame.rig->camera, pp);
  if (!pnp.success) return 0;
  frame.T_cw = pnp.T_cw;
  std::fill(frame.points.begin(), frame.points.end(), nullptr);
  std::fill(frame.outlier.begin(), frame.outlier.end(), 0);
  for (std::size_t k = 0; k < matches.size(); ++k)
    if (pnp.inliers[k]) frame.points[matches[k].trainIdx] = mps[matches[k].queryIdx];
  return optimizeFramePose(frame, lock);
}

void resolveReplacedPoints(Frame& frame) {
  for (auto& mp : frame.points)
    if (mp && mp->bad) mp = mp->resolve();
}

void addProjectedPoint(ProjectedPoints& c, MapPoint* mp, const SE3& T_cw, const CameraRig& rig,
                       const cv::KeyPoint& key, const cv::Mat& descriptor) {
  const Eigen::Vector3d Xc = T_cw * mp->position;
  if (Xc.z() <= 0) return;
  const Eigen::Vector2d uv = rig.camera.project(Xc);
  const cv::Rect2f& b = rig.bounds;
  if (uv.x() < b.x || uv.x() > b.x + b.width || uv.y() < b.y || uv.y() > b.y + b.height) return;
  c.points.push_back(mp);
  c.query.positions.emplace_back(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
  c.query.octaves.push_back(key.octave);
  c.query.angles.push_back(key.angle);
  c.query.descriptors.push_back(descriptor);
}

}  // namespace interpslam
