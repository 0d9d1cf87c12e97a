#include "slam/tracking/initializer.hpp"

#include <mutex>
#include <shared_mutex>

#include "features/orb_matcher.hpp"
#include "geometry/two_view.hpp"
#include "slam/local_mapping.hpp"
#include "slam/map_bundle.hpp"
#include "util/error.hpp"

namespace interpslam {

void InitializerOptions::validate() const {
  auto check = [](bool ok, const char* field, const char* range, double value) {
    requireOptionRange(ok, std::string("InitializerOptions::") + field, range, value);
  };
  check(minInitKeypoints >= 0, "minInitKeypoints", "at least 0", minInitKeypoints);
  check(minRgbdInitPoints >= 0, "minRgbdInitPoints", "at least 0", minRgbdInitPoints);
  check(searchWindow > 0, "searchWindow", "positive", searchWindow);
  check(searchRatio > 0 && searchRatio <= 1, "searchRatio", "in (0, 1]", searchRatio);
  check(minMatches >= 0, "minMatches", "at least 0", minMatches);
  check(bundleAdjustmentIterations >= 1, "bundleAdjustmentIterations", "at least 1",
        bundleAdjustmentIterations);
  check(minTrackedPoints >= 0, "minTrackedPoints", "at least 0", minTrackedPoints);
}

Initializer::Initializer(const InitializerOptions& options, const CameraRig& rig, std::uint64_t seed,
                         Map& map, LocalMapping& mapper)
    : options_(options), rig_(rig), seed_(seed), map_(map), mapper_(mapper) {}

Initializer::~Initializer() = default;

void Initializer::reset() { initFrame_.reset(); }

Initializer::Result Initializer::initializeRgbd(Frame& current, const SE3& T_cw) {
  int withDepth = 0;
  for (float d : current.depth) withDepth += d > 0;
  if (withDepth < options_.minRgbdInitPoints) return {};
  std::unique_lock lock(map_.mutex());
  current.T_cw = T_cw;
  KeyFrame* kf = map_.createKeyFrame(current);
  for (int i = 0; i < current.size(); ++i) {
    auto X = current.unproject(i);
    if (!X) continue;
    MapPoint* mp = map_.createMapPoint(*X, kf);
    mp->addObservation(kf, i);
    kf->addPoint(mp, i);
    mp->computeDistinctiveDescriptor();
    mp->updateNormalAndDepth();
    current.points[i] = mp;
  }
  const double medianDepth = kf->sceneMedianDepth();
  mapper_.insertKeyFrame(kf);
  current.referenceKF = kf;
  return {Outcome::Initialized, kf, medianDepth};
}

Initializer::Result Initializer::initializeMonocular(Frame& current, FrameResult& r) {
  if (!initFrame_) {
    if (current.size() > options_.minInitKeypoints) {
      initFrame_ = std::make_unique<Frame>(current);
      initPrevMatched_.clear();
      for (const auto& k : current.keysUn) initPrevMatched_.push_back(k.pt);
    }
    return {};
  }
  if (current.size() <= options_.minInitKeypoints) {
    initFrame_.reset();
    return {};
  }
  std::vector<int> matches12;
  std::vector<cv::Point2f> prev = initPrevMatched_;
  int n = OrbMatcher::searchForInitialization(initFrame_->keysUn, initFrame_->descriptors, current.grid,
                                              current.descriptors, prev, matches12, options_.searchWindow,
                                              options_.searchRatio, true);
  r.matches = n;
  if (n < options_.minMatches) {
    initFrame_.reset();
    return {};
  }
  initPrevMatched_ = prev;
  std::vector<cv::Point2f> ref, cur;
  for (const auto& k : initFrame_->keysUn) ref.push_back(k.pt);
  for (const auto& k : current.keysUn) cur.push_back(k.pt);
  std::vector<TwoViewMatch> m;
  for (int i = 0; i < static_cast<int>(matches12.size()); ++i)
    if (matches12[i] >= 0) m.emplace_back(i, matches12[i]);
  TwoViewParams params;
  params.seed = seed_ + static_cast<std::uint64_t>(initAttempts_++);
  TwoViewResult tv = initializeTwoView(ref, cur, m, rig_.camera, params);
  if (!tv.success) return {};
  return createInitialMonocularMap(current, tv.points, m, tv.triangulated, tv.T_cur_ref);
}

Initializer::Result Initializer::createInitialMonocularMap(Frame& current,
                                                           const std::vector<Eigen::Vector3d>& points,
                                                           const std::vector<std::pair<int, int>>& matches,
                                                           const std::vector<bool>& good,
                                                           const SE3& T_cur_ref) {
  std::unique_lock lock(map_.mutex());
  initFrame_->T_cw = SE3();
  current.T_cw = T_cur_ref;
  KeyFrame* kfIni = map_.createKeyFrame(*initFrame_);
  KeyFrame* kfCur = map_.createKeyFrame(current);
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!good[k]) continue;
    const auto [i, j] = matches[k];
    MapPoint* mp = map_.createMapPoint(points[k], kfCur);
    kfIni->addPoint(mp, i);
    kfCur->addPoint(mp, j);
    mp->addObservation(kfIni, i);
    mp->addObservation(kfCur, j);
    mp->computeDistinctiveDescriptor();
    mp->updateNormalAndDepth();
    current.points[j] = mp;
  }
  kfIni->updateConnections();
  kfCur->updateConnections();
  // under `lock` (held exclusive)
  bundleAdjustKeyFrames(map_, {kfIni, kfCur}, {}, options_.bundleAdjustmentIterations, /*alreadyLocked=*/true,
                        /*fixOrigin=*/true);

  float medianDepth = kfIni->sceneMedianDepth();
  if (medianDepth <= 0 || kfCur->trackedPoints(1) < options_.minTrackedPoints) {
    lock.unlock();
    return {Outcome::Failed};
  }
  double inv = 1.0 / medianDepth;
  kfCur->T_cw.t *= inv;
  for (MapPoint* mp : kfIni->goodPoints()) {
    mp->position *= inv;
    mp->updateNormalAndDepth();
  }
  current.T_cw = kfCur->T_cw;
  for (int j = 0; j < current.size(); ++j)
    if (current.points[j] && current.points[j]->bad) current.points[j] = nullptr;
  const double curMedianDepth = kfCur->sceneMedianDepth();
  mapper_.insertKeyFrame(kfIni);
  mapper_.insertKeyFrame(kfCur);
  current.referenceKF = kfCur;
  initFrame_.reset();
  return {Outcome::Initialized, kfCur, curMedianDepth};
}

}  // namespace interpslam
