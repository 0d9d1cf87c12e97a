#include "slam/system.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <shared_mutex>

namespace interpslam {

void SystemOptions::validate() const {
  tracking.validate();
  mapping.validate();
  loop.validate();
}

void useOrbSlam2Fallback(TrackingOptions& o) {
  o.frame.referenceRetryRatio = o.frame.referenceRatio;
  o.frame.referencePnP = false;
  o.frame.referenceByWords = true;
  o.relocalizer.relocalizeAtOnce = false;
}

void useOrbSlam2MonocularRules(SystemOptions& o) {
  o.mapping.mono.enabled = false;
  o.tracking.keyFrames.monoRotationKeyFrameGap = 0;
}

void useOrbSlam2RgbdKeyFrameRules(SystemOptions& o) {
  o.tracking.keyFrames.rgbdKeyFrameMinPoints = 0;
  o.tracking.keyFrames.rgbdMinTrackedWithDepth = 0;
}

namespace {

const SystemOptions& validated(const SystemOptions& o) {
  o.validate();
  return o;
}

}  // namespace

System::System(const Settings& settings, const SystemOptions& options)
    : options_(validated(options)),
      map_(std::make_unique<Map>()),
      mapper_(std::make_unique<LocalMapping>(*map_, options.rgbd, !options.sequential, options.mapping)),
      loopCloser_(std::make_unique<LoopClosing>(*map_, *mapper_, gate_, options.rgbd, !options.sequential, options.loop)),
      tracking_(std::make_unique<Tracking>(settings, options.rgbd, options.tracking, *map_, *mapper_)) {
  map_->setVocabulary(options.vocabulary);
  if (options.loop.enabled && options.vocabulary)
    mapper_->setKeyFrameSink([this](KeyFrame* kf) { loopCloser_->insertKeyFrame(kf); });
}

System::~System() {
  mapper_->finish();
  loopCloser_->finish();
}

System::FrameScope::FrameScope(System& system) : system_(system) { system_.gate_.enter(); }

System::FrameScope::~FrameScope() {
  if (system_.gate_.leave() && system_.options_.sequential) system_.loopCloser_->runUntilIdle();
}

FrameResult System::track(const cv::Mat& image, const cv::Mat& depth, double timestamp, bool synthetic) {
  FrameScope scope(*this);
  FrameResult r = tracking_->track(image, depth, timestamp, synthetic);
  if (options_.sequential) mapper_->runUntilIdle();
  return r;
}

bool System::commitDeferredKeyFrame() {
  FrameScope scope(*this);
  const bool made = tracking_->commitDeferredKeyFrame();
  if (made && options_.sequential) mapper_->runUntilIdle();
  return made;
}

void System::finish() {
  mapper_->runUntilIdle();
  loopCloser_->runUntilIdle();
}

std::size_t System::mapCorrections() const {
  std::shared_lock lock(map_->mutex());
  return map_->corrections();
}

Similarity System::correctionSince(std::size_t since) const {
  std::shared_lock lock(map_->mutex());
  return map_->correctionSince(since);
}

Trajectory System::trajectory() const {
  std::shared_lock lock(map_->mutex());
  Trajectory out;
  for (const auto& rp : tracking_->relativePoses()) {
    if (rp.synthetic) continue;
    KeyFrame* ref = rp.reference;
    SE3 T_c_ref = rp.T_c_ref;
    for (int guard = 0; ref && ref->culled && guard < 10000; ++guard) {
      T_c_ref = T_c_ref * ref->T_cp;
      ref = ref->parent;
    }
    if (!ref) continue;
    SE3 T_cw = T_c_ref * ref->T_cw;
    out.push_back({rp.timestamp, T_cw.inverse()});
  }
  return out;
}

Trajectory System::keyFrameTrajectory() const {
  std::shared_lock lock(map_->mutex());
  Trajectory out;
  for (KeyFrame* kf : map_->keyFrames())
    if (!kf->bad && !kf->synthetic) out.push_back({kf->timestamp, kf->T_cw.inverse()});
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.timestamp < b.timestamp; });
  return out;
}

std::vector<System::KeyFrameDepth> System::keyFrameMedianDepths() const {
  std::shared_lock lock(map_->mutex());
  std::vector<KeyFrameDepth> out;
  for (KeyFrame* kf : map_->keyFrames())
    if (!kf->bad) out.push_back({kf->timestamp, kf->synthetic, kf->sceneMedianDepth()});
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.timestamp < b.timestamp; });
  return out;
}

std::optional<double> System::lastKeyFrameDepthScale(const cv::Mat& depth, int minSamples) const {
  if (depth.empty() || depth.type() != CV_32F) return std::nullopt;
  std::shared_lock lock(map_->mutex());
  const KeyFrame* kf = tracking_->lastKeyFrame();
  if (!kf || kf->bad) return std::nullopt;
  const PinholeCamera& cam = kf->rig->camera;
  std::vector<double> ratios;
  for (int i = 0; i < kf->size(); ++i) {
    const MapPoint* mp = kf->points[i];
    if (!mp || mp->bad) continue;
    const Eigen::Vector2d raw = cam.distortPoint({kf->keysUn[i].pt.x, kf->keysUn[i].pt.y});
    const int u = static_cast<int>(std::lround(raw.x())), v = static_cast<int>(std::lround(raw.y()));
    if (u < 0 || v < 0 || u >= depth.cols || v >= depth.rows) continue;
    const float z = depth.at<float>(v, u);
    const double zEst = (kf->T_cw * mp->position).z();
    if (z > 0 && std::isfinite(z) && zEst > 0) ratios.push_back(zEst / z);
  }
  if (static_cast<int>(ratios.size()) < minSamples) return std::nullopt;
  std::nth_element(ratios.begin(), ratios.begin() + ratios.size() / 2, ratios.end());
  return ratios[ratios.size() / 2];
}

std::size_t System::numKeyFrames() const {
  std::shared_lock lock(map_->mutex());
  return map_->numKeyFrames();
}

std::size_t System::numMapPoints() const {
  std::shared_lock lock(map_->mutex());
  return map_->numMapPoints();
}

}  // namespace interpslam
