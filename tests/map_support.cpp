#include "map_support.hpp"

#include "features/orb_extractor.hpp"

namespace interpslam::test {

HandBuiltMap::HandBuiltMap(bool rgbd_) : scale(ScaleInfo::fromExtractor(OrbExtractor{})), rgbd(rgbd_) {
  rig.bf = 40.0;
  rig.closeDepth = 3.0;
  rig.bounds = cv::Rect2f(0, 0, static_cast<float>(rig.camera.width), static_cast<float>(rig.camera.height));
  rig.rgbd = rgbd_;
}

Frame HandBuiltMap::frame(int n, const SE3& T_cw) const {
  OrbFeatures f;
  f.descriptors = cv::Mat(n, 32, CV_8U);
  for (int i = 0; i < n; ++i) {
    const cv::KeyPoint k(cv::Point2f(20.0f + 30.0f * (i % 20), 20.0f + 30.0f * (i / 20)), 31.0f, 0.0f, 0.0f,
                         0);
    f.keypoints.push_back(k);
    f.keypointsUn.push_back(k);
    for (int b = 0; b < 32; ++b)
      f.descriptors.at<std::uint8_t>(i, b) = static_cast<std::uint8_t>((i * 37 + b * 11) & 0xff);
  }
  const cv::Mat depth =
      rgbd ? cv::Mat(rig.camera.height, rig.camera.width, CV_32F, cv::Scalar(2.0f)) : cv::Mat();
  const std::uint64_t id = nextFrameId_++;
  Frame fr(id, 0.1 * static_cast<double>(id), false, std::move(f), depth, &scale, &rig);
  fr.T_cw = T_cw;
  return fr;
}

MapPoint* HandBuiltMap::point(const std::vector<std::pair<KeyFrame*, int>>& seenBy) {
  const auto [first, i] = seenBy.front();
  const cv::Point2f& p = first->keysUn[i].pt;
  MapPoint* mp = map.createMapPoint(first->T_cw.inverse() * rig.camera.unproject({p.x, p.y}, 2.0), first);
  for (const auto& [kf, index] : seenBy) {
    mp->addObservation(kf, index);
    kf->addPoint(mp, index);
  }
  mp->computeDistinctiveDescriptor();
  mp->updateNormalAndDepth();
  return mp;
}

std::vector<MapPoint*> HandBuiltMap::shared(KeyFrame* a, int firstA, KeyFrame* b, int firstB, int count) {
  std::vector<MapPoint*> out;
  for (int k = 0; k < count; ++k) out.push_back(point({{a, firstA + k}, {b, firstB + k}}));
  return out;
}

}  // namespace interpslam::test
