#include "slam/local_mapping.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <shared_mutex>

#include "features/descriptor_distance.hpp"
#include "features/orb_matcher.hpp"
#include "geometry/se3.hpp"
#include "geometry/triangulation.hpp"
#include "slam/map_bundle.hpp"
#include "slam/point_fusion.hpp"
#include "util/error.hpp"

namespace interpslam {

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

// F12 with x1^T F12 x2 = 0 (pixels), from the poses of two keyframes sharing one camera.
Eigen::Matrix3d fundamental12(const KeyFrame& k1, const KeyFrame& k2) {
  const Eigen::Matrix3d R12 = k1.T_cw.R * k2.T_cw.R.transpose();
  const Eigen::Vector3d t12 = -R12 * k2.T_cw.t + k1.T_cw.t;
  const Eigen::Matrix3d K = k1.rig->camera.K();
  const Eigen::Matrix3d Kinv = K.inverse();
  return Kinv.transpose() * skew(t12) * R12 * Kinv;
}

// Chi-square bounds at 95% (reprojection errors in units of the keypoint level's sigma):
constexpr double kChi2OneDof = 3.84;      // distance to an epipolar line
constexpr double kChi2TwoDof = 5.991;     // a monocular reprojection (triangulation)
constexpr double kChi2ThreeDof = 7.8;     // with the virtual right coordinate (RGB-D)

void check(bool ok, const char* field, const char* range, double value) {
  requireOptionRange(ok, std::string("LocalMappingOptions::") + field, range, value);
}

}  // namespace

void LocalMappingOptions::validate() const {
  check(synthesizedObservationWeight > 0 && synthesizedObservationWeight <= 1, "synthesizedObservationWeight",
        "in (0, 1]", synthesizedObservationWeight);
  check(mono.rotationPairRatio >= 0, "mono.rotationPairRatio", "at least 0", mono.rotationPairRatio);
  check(mono.rotationDominance >= 0, "mono.rotationDominance", "at least 0", mono.rotationDominance);
  check(mono.rotationPairMinParallaxDeg >= 0 && mono.rotationPairMinParallaxDeg < 90,
        "mono.rotationPairMinParallaxDeg", "in [0, 90) degrees", mono.rotationPairMinParallaxDeg);
  check(mono.pairDepthConsistency == 0 || mono.pairDepthConsistency >= 1, "mono.pairDepthConsistency",
        "0 (no check) or at least 1", mono.pairDepthConsistency);
  check(mono.pointDepthConsistency == 0 || mono.pointDepthConsistency >= 1, "mono.pointDepthConsistency",
        "0 (no check) or at least 1", mono.pointDepthConsistency);
  check(recentPointMinFoundRatio >= 0 && recentPointMinFoundRatio <= 1, "recentPointMinFoundRatio",
        "in [0, 1]", recentPointMinFoundRatio);
  check(recentPointCheckAfter >= 0, "recentPointCheckAfter", "at least 0", recentPointCheckAfter);
  check(recentPointKeepAfter >= 0, "recentPointKeepAfter", "at least 0", recentPointKeepAfter);
  check(recentPointMaxObservationsRgbd >= 0, "recentPointMaxObservationsRgbd", "at least 0",
        recentPointMaxObservationsRgbd);
  check(recentPointMaxObservationsMono >= 0, "recentPointMaxObservationsMono", "at least 0",
        recentPointMaxObservationsMono);
  check(neighboursRgbd >= 1, "neighboursRgbd", "at least 1", neighboursRgbd);
  check(neighboursMono >= 1, "neighboursMono", "at least 1", neighboursMono);
  check(secondNeighbours >= 0, "secondNeighbours", "at least 0", secondNeighbours);
  check(monoMinBaselineRatio >= 0, "monoMinBaselineRatio", "at least 0", monoMinBaselineRatio);
  check(maxParallaxCos > 0 && maxParallaxCos <= 1, "maxParallaxCos", "in (0, 1]", maxParallaxCos);
  check(epipoleExclusion >= 0, "epipoleExclusion", "at least 0", epipoleExclusion);
  check(scaleConsistencyFactor >= 1, "scaleConsistencyFactor", "at least 1", scaleConsistencyFactor);
  check(pairDepthCheckMinPoints >= 1, "pairDepthCheckMinPoints", "at least 1", pairDepthCheckMinPoints);
  check(fuseRadius > 0, "fuseRadius", "positive", fuseRadius);
  check(bundleAdjustmentIterations >= 1, "bundleAdjustmentIterations", "at least 1",
        bundleAdjustmentIterations);
  check(bundleAdjustmentMinKeyFrames >= 0, "bundleAdjustmentMinKeyFrames", "at least 0",
        bundleAdjustmentMinKeyFrames);
  check(redundantFraction >= 0 && redundantFraction <= 1, "redundantFraction", "in [0, 1]",
        redundantFraction);
  check(redundantObservations >= 1, "redundantObservations", "at least 1", redundantObservations);
}

LocalMapping::LocalMapping(Map& map, bool rgbd, bool threaded, const LocalMappingOptions& options)
    : map_(map), options_(options), rgbd_(rgbd), threaded_(threaded) {
  options_.validate();
  if (threaded_) thread_ = std::thread([this] { worker(); });
}

LocalMapping::~LocalMapping() { finish(); }

void LocalMapping::insertKeyFrame(KeyFrame* kf) {
  {
    std::lock_guard lock(queueMutex_);
    queue_.push_back(kf);
    idle_ = false;
    abortBA_ = true;
  }
  queueCv_.notify_one();
}

std::size_t LocalMapping::queueSize() const {
  std::lock_guard lock(queueMutex_);
  return queue_.size();
}

void LocalMapping::reset() {
  std::unique_lock lock(queueMutex_);
  queue_.clear();
  idleCv_.wait(lock, [this] { return !busy_; });
  recentPoints_.clear();
  idle_ = true;
}

void LocalMapping::runUntilIdle() {
  if (threaded_) {
    std::unique_lock lock(queueMutex_);
    idleCv_.wait(lock, [this] { return queue_.empty() && !busy_; });
    return;
  }
  for (;;) {
    KeyFrame* kf = nullptr;
    {
      std::lock_guard lock(queueMutex_);
      if (queue_.empty()) break;
      kf = queue_.front();
      queue_.pop_front();
    }
    processKeyFrame(kf);
  }
  idle_ = true;
}

void LocalMapping::finish() {
  if (!threaded_) {
    runUntilIdle();
    return;
  }
  {
    std::lock_guard lock(queueMutex_);
    if (stop_) return;
    stop_ = true;
  }
  queueCv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

LocalMappingStats LocalMapping::stats() const {
  std::lock_guard lock(statsMutex_);
  return stats_;
}

void LocalMapping::worker() {
  for (;;) {
    KeyFrame* kf = nullptr;
    {
      std::unique_lock lock(queueMutex_);
      queueCv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) {
        if (stop_) break;
        continue;
      }
      kf = queue_.front();
      queue_.pop_front();
      busy_ = true;
      idle_ = false;
    }
    processKeyFrame(kf);
    {
      std::lock_guard lock(queueMutex_);
      busy_ = false;
      if (queue_.empty()) idle_ = true;
    }
    idleCv_.notify_all();
  }
  std::lock_guard lock(queueMutex_);
  busy_ = false;
  idle_ = true;
  idleCv_.notify_all();
}

void LocalMapping::processKeyFrame(KeyFrame* kf) {
  auto t0 = std::chrono::steady_clock::now();
  {
    std::unique_lock lock(map_.mutex());
    if (kf->bad) return;
    processNewKeyFrame(kf);
    cullRecentPoints(kf);
    createNewMapPoints(kf);
  }
  bool more;
  {
    std::lock_guard lock(queueMutex_);
    more = !queue_.empty();
  }
  if (!more) {
    bool enoughKeyFrames = false;
    {
      std::unique_lock lock(map_.mutex());
      searchInNeighbors(kf, lock);
      // under the lock: tracking adds keyframes on its thread
      enoughKeyFrames = map_.numKeyFrames() > static_cast<std::size_t>(options_.bundleAdjustmentMinKeyFrames);
    }
    abortBA_ = false;
    if (enoughKeyFrames) {
      auto tb = std::chrono::steady_clock::now();
      std::vector<KeyFrame*> local;
      {
        std::shared_lock lock(map_.mutex());
        local.push_back(kf);
        for (KeyFrame* n : kf->ordered)
          if (!n->bad) local.push_back(n);
      }
      bundleAdjustKeyFrames(map_, local, {}, options_.bundleAdjustmentIterations, /*alreadyLocked=*/false,
                            /*fixOrigin=*/true, /*twoPasses=*/true, options_.synthesizedObservationWeight);
      std::lock_guard lock(statsMutex_);
      stats_.bundleAdjustments++;
      stats_.bundleMs += msSince(tb);
    }
    std::unique_lock lock(map_.mutex());
    cullKeyFrames(kf);
    map_.purgeBad();
  }
  {
    std::lock_guard lock(statsMutex_);
    stats_.keyFramesProcessed++;
    stats_.totalMs += msSince(t0);
  }
  if (keyFrameSink_ && !kf->synthetic) keyFrameSink_(kf);
}

void LocalMapping::processNewKeyFrame(KeyFrame* kf) {
  for (int i = 0; i < kf->size(); ++i) {
    MapPoint* mp = kf->points[i];
    if (!mp) continue;
    if (mp->bad) {
      kf->points[i] = mp->resolve();
      mp = kf->points[i];
      if (!mp) continue;
    }
    if (!mp->isObservedBy(kf)) {
      mp->addObservation(kf, i);
      mp->updateNormalAndDepth();
      mp->computeDistinctiveDescriptor();
    } else if (mp->indexIn(kf) != i) {
      kf->points[i] = nullptr;  // matched twice in the frame: keep the first association
    } else {
      recentPoints_.push_back(mp);  // created for this keyframe by tracking (RGB-D)
    }
  }
  kf->updateConnections();
}

void LocalMapping::cullRecentPoints(KeyFrame* kf) {
  const int thObs = rgbd_ ? options_.recentPointMaxObservationsRgbd : options_.recentPointMaxObservationsMono;
  const auto checkAfter = static_cast<std::uint64_t>(options_.recentPointCheckAfter);
  const auto keepAfter = static_cast<std::uint64_t>(options_.recentPointKeepAfter);
  for (auto it = recentPoints_.begin(); it != recentPoints_.end();) {
    MapPoint* mp = *it;
    if (mp->bad) {
      it = recentPoints_.erase(it);
    } else if (mp->foundRatio() < options_.recentPointMinFoundRatio) {
      mp->setBad();
      map_.eraseMapPoint(mp);
      it = recentPoints_.erase(it);
      std::lock_guard lock(statsMutex_);
      stats_.pointsCulled++;
    } else if (kf->id >= mp->firstKeyFrameId + checkAfter && static_cast<int>(mp->numObservations) <= thObs) {
      mp->setBad();
      map_.eraseMapPoint(mp);
      it = recentPoints_.erase(it);
      std::lock_guard lock(statsMutex_);
      stats_.pointsCulled++;
    } else if (kf->id >= mp->firstKeyFrameId + keepAfter) {
      it = recentPoints_.erase(it);
    } else {
      ++it;
    }
  }
}

void LocalMapping::createNewMapPoints(KeyFrame* kf) {
  const int nn = rgbd_ ? options_.neighboursRgbd : options_.neighboursMono;
  std::vector<KeyFrame*> neighbours = kf->bestCovisibles(nn);
  const PinholeCamera& cam = kf->rig->camera;
  const Eigen::Matrix3d K = cam.K(), Kinv = K.inverse();
  const ScaleInfo& sc = *kf->scale;
  const float ratioFactor = options_.scaleConsistencyFactor * sc.scaleFactor;
  const Eigen::Vector3d Ow1 = kf->cameraCenter();
  const SE3& T1 = kf->T_cw;
  const double mb = kf->rig->bf / cam.fx;
  const Matrix34d P1 = projectionMatrix(K, T1);
  int created = 0;
  const bool guarded = !rgbd_ && options_.mono.enabled;
  const double medianDepth1 = guarded ? kf->sceneMedianDepth() : -1.0;
  const double cosRotationPair = std::cos(options_.mono.rotationPairMinParallaxDeg * M_PI / 180.0);

  struct Candidate {
    int i, j;
    Eigen::Vector3d X;
    double depth1;  // in kf
  };
  std::vector<Candidate> candidates;
  // Rotation-dominant pairs (guarded runs only): whether a depth in kf is more than `factor` from
  // kf's median depth (mono.pairDepthConsistency for a pair's median, pointDepthConsistency for one
  // point; 0: never).
  auto offMedianDepth = [medianDepth1](double depth, double factor) {
    return factor > 0 && medianDepth1 > 0 && (depth < medianDepth1 / factor || depth > medianDepth1 * factor);
  };
  std::uint64_t pointsRejected = 0;
  for (KeyFrame* kf2 : neighbours) {
    if (kf2->bad) continue;
    const Eigen::Vector3d Ow2 = kf2->cameraCenter();
    const double baseline = (Ow2 - Ow1).norm();
    bool rotationPair = false;
    if (rgbd_) {
      if (baseline < mb) continue;
    } else {
      float median2 = kf2->sceneMedianDepth();
      if (median2 <= 0 || baseline / median2 < options_.monoMinBaselineRatio) continue;
      const double ratio = baseline / median2;
      if (guarded && ratio < options_.mono.rotationPairRatio) {
        const double angle = rotationAngle(kf->T_cw.R * kf2->T_cw.R.transpose());
        rotationPair = angle > options_.mono.rotationDominance * ratio;
      }
    }
    const double cosMinParallax = rotationPair ? cosRotationPair : options_.maxParallaxCos;
    candidates.clear();
    const SE3& T2 = kf2->T_cw;
    const Matrix34d P2 = projectionMatrix(K, T2);
    const Eigen::Matrix3d F12 = fundamental12(*kf, *kf2);
    // epipole of camera 1 in image 2 (monocular: reject matches near it)
    Eigen::Vector3d C1in2 = T2 * Ow1;
    const double ex = cam.fx * C1in2.x() / C1in2.z() + cam.cx, ey = cam.fy * C1in2.y() / C1in2.z() + cam.cy;

    // unmatched keypoints of both keyframes: for each keypoint of kf, the unmatched keypoints of
    // kf2 near its epipolar line (cheap test first), then the closest descriptor
    struct Free2 {
      float x, y, th2;  // position, squared epipolar distance threshold (3.84 sigma^2)
      int index;
      bool nearEpipole;
    };
    std::vector<Free2> free2;
    for (int j = 0; j < kf2->size(); ++j) {
      if (kf2->points[j]) continue;
      const cv::KeyPoint& k2 = kf2->keysUn[j];
      const double dx = ex - k2.pt.x, dy = ey - k2.pt.y;
      const bool nearEpipole = !hasRightCoordinate(kf2->uRight[j]) &&
                               dx * dx + dy * dy < options_.epipoleExclusion * sc.scale[k2.octave];
      free2.push_back(
          {k2.pt.x, k2.pt.y, static_cast<float>(kChi2OneDof * sc.sigma2[k2.octave]), j, nearEpipole});
    }
    std::vector<int> match12(kf->size(), -1);
    std::vector<int> best1For2(kf2->size(), -1), bestDistFor2(kf2->size(), 256);
    RotationHistogram hist;
    for (int i = 0; i < kf->size(); ++i) {
      if (kf->points[i]) continue;
      const cv::KeyPoint& k1 = kf->keysUn[i];
      const bool stereo1 = hasRightCoordinate(kf->uRight[i]);
      const uint8_t* d1 = kf->descriptors.ptr<uint8_t>(i);
      const Eigen::Vector3d l = Eigen::Vector3d(k1.pt.x, k1.pt.y, 1.0).transpose() * F12;  // line in image 2
      const double lnorm2 = l.x() * l.x() + l.y() * l.y();
      if (lnorm2 == 0) continue;
      const float la = static_cast<float>(l.x()), lb = static_cast<float>(l.y()), lc = static_cast<float>(l.z());
      const float invNorm2 = static_cast<float>(1.0 / lnorm2);
      int bestDist = OrbMatcher::TH_LOW + 1, bestIdx = -1;
      for (const Free2& f : free2) {
        const float num = la * f.x + lb * f.y + lc;
        if (num * num * invNorm2 >= f.th2) continue;
        if (!stereo1 && f.nearEpipole) continue;
        const int dist = descriptorDistance(d1, kf2->descriptors.ptr<uint8_t>(f.index));
        if (dist < bestDist) {
          bestDist = dist;
          bestIdx = f.index;
        }
      }
      if (bestIdx >= 0 && bestDist < bestDistFor2[bestIdx]) {
        if (best1For2[bestIdx] >= 0) match12[best1For2[bestIdx]] = -1;
        best1For2[bestIdx] = i;
        bestDistFor2[bestIdx] = bestDist;
        match12[i] = bestIdx;
      }
    }
    for (int i = 0; i < kf->size(); ++i)
      if (match12[i] >= 0) hist.add(kf->keysUn[i].angle, kf2->keysUn[match12[i]].angle, i);
    for (int i : hist.inconsistent()) match12[i] = -1;

    for (int i = 0; i < kf->size(); ++i) {
      const int j = match12[i];
      if (j < 0 || kf->points[i] || kf2->points[j]) continue;
      const cv::KeyPoint& k1 = kf->keysUn[i];
      const cv::KeyPoint& k2 = kf2->keysUn[j];
      const float ur1 = kf->uRight[i], ur2 = kf2->uRight[j];
      const bool stereo1 = hasRightCoordinate(ur1), stereo2 = hasRightCoordinate(ur2);
      const Eigen::Vector3d xn1 = Kinv * Eigen::Vector3d(k1.pt.x, k1.pt.y, 1.0);
      const Eigen::Vector3d xn2 = Kinv * Eigen::Vector3d(k2.pt.x, k2.pt.y, 1.0);
      const Eigen::Vector3d ray1 = T1.R.transpose() * xn1, ray2 = T2.R.transpose() * xn2;
      const double cosRays = ray1.dot(ray2) / (ray1.norm() * ray2.norm());
      double cosStereo1 = 2.0, cosStereo2 = 2.0;
      if (stereo1) cosStereo1 = std::cos(2.0 * std::atan2(mb / 2.0, kf->depth[i]));
      if (stereo2) cosStereo2 = std::cos(2.0 * std::atan2(mb / 2.0, kf2->depth[j]));
      const double cosStereo = std::min(cosStereo1, cosStereo2);
      Eigen::Vector3d X;
      bool triangulated = false;
      if (rotationPair && options_.mono.depthPriorForLowParallax && cosRays >= cosMinParallax && cosRays > 0 &&
          medianDepth1 > 0) {
        X = T1.inverse() * (xn1 * medianDepth1);  // too little parallax for a depth: the keyframe's median
      } else if (cosRays < cosStereo && cosRays > 0 && (stereo1 || stereo2 || cosRays < cosMinParallax)) {
        X = triangulateLinear(P1, P2, {k1.pt.x, k1.pt.y}, {k2.pt.x, k2.pt.y});
        if (!X.allFinite()) continue;
        triangulated = true;
      } else if (stereo1 && cosStereo1 < cosStereo2) {
        X = *kf->unproject(i);
      } else if (stereo2 && cosStereo2 < cosStereo1) {
        X = *kf2->unproject(j);
      } else {
        continue;  // no parallax
      }
      const Eigen::Vector3d X1 = T1 * X, X2 = T2 * X;
      if (X1.z() <= 0 || X2.z() <= 0) continue;
      auto reprojOk = [&](const Eigen::Vector3d& Xc, const cv::KeyPoint& k, float ur) {
        const double u = cam.fx * Xc.x() / Xc.z() + cam.cx, v = cam.fy * Xc.y() / Xc.z() + cam.cy;
        const double du = u - k.pt.x, dv = v - k.pt.y;
        const double s2 = sc.sigma2[k.octave];
        if (!hasRightCoordinate(ur)) return du * du + dv * dv <= kChi2TwoDof * s2;
        const double dr = (u - kf->rig->bf / Xc.z()) - ur;
        return du * du + dv * dv + dr * dr <= kChi2ThreeDof * s2;
      };
      if (!reprojOk(X1, k1, ur1) || !reprojOk(X2, k2, ur2)) continue;
      const double dist1 = (X - Ow1).norm(), dist2 = (X - Ow2).norm();
      if (dist1 == 0 || dist2 == 0) continue;
      const float ratioDist = static_cast<float>(dist2 / dist1);
      const float ratioOctave = sc.scale[k1.octave] / sc.scale[k2.octave];
      if (ratioDist * ratioFactor < ratioOctave || ratioDist > ratioOctave * ratioFactor) continue;
      if (rotationPair && triangulated && offMedianDepth(X1.z(), options_.mono.pointDepthConsistency)) {
        ++pointsRejected;  // a mismatch along the epipolar line, see pointDepthConsistency
        continue;
      }
      candidates.push_back({i, j, X, X1.z()});
    }
    if (rotationPair && options_.mono.pairDepthConsistency > 0 && medianDepth1 > 0 &&
        candidates.size() >= static_cast<std::size_t>(options_.pairDepthCheckMinPoints)) {
      std::vector<double> depths;
      for (const Candidate& c : candidates) depths.push_back(c.depth1);
      std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
      const double m = depths[depths.size() / 2];
      if (offMedianDepth(m, options_.mono.pairDepthConsistency)) {
        std::lock_guard lock(statsMutex_);
        stats_.pairsRejected++;
        continue;
      }
    }
    for (const Candidate& c : candidates) {
      MapPoint* mp = map_.createMapPoint(c.X, kf);
      mp->addObservation(kf, c.i);
      mp->addObservation(kf2, c.j);
      kf->addPoint(mp, c.i);
      kf2->addPoint(mp, c.j);
      mp->computeDistinctiveDescriptor();
      mp->updateNormalAndDepth();
      recentPoints_.push_back(mp);
      ++created;
    }
  }
  std::lock_guard lock(statsMutex_);
  stats_.pointsTriangulated += created;
  stats_.pointsRejected += pointsRejected;
}

void LocalMapping::searchInNeighbors(KeyFrame* kf, const MapWriteLock& lock) {
  const int nn = rgbd_ ? options_.neighboursRgbd : options_.neighboursMono;
  std::vector<KeyFrame*> targets;
  std::set<KeyFrame*, ById> seen{kf};
  for (KeyFrame* n : kf->bestCovisibles(nn)) {
    if (n->bad || !seen.insert(n).second) continue;
    targets.push_back(n);
  }
  const std::size_t first = targets.size();
  for (std::size_t k = 0; k < first; ++k)
    for (KeyFrame* n2 : targets[k]->bestCovisibles(options_.secondNeighbours))
      if (!n2->bad && seen.insert(n2).second) targets.push_back(n2);

  int fused = 0;
  std::vector<MapPoint*> own = kf->goodPoints();
  for (KeyFrame* t : targets) fused += fusePoints(map_, t, own, {options_.fuseRadius}, lock);
  std::vector<MapPoint*> candidates;
  std::set<MapPoint*, ById> cseen;
  for (KeyFrame* t : targets)
    for (MapPoint* mp : t->points)
      if (mp && !mp->bad && cseen.insert(mp).second) candidates.push_back(mp);
  fused += fusePoints(map_, kf, candidates, {options_.fuseRadius}, lock);
  for (MapPoint* mp : kf->points)
    if (mp && !mp->bad) {
      mp->computeDistinctiveDescriptor();
      mp->updateNormalAndDepth();
    }
  kf->updateConnections();
  std::lock_guard statsLock(statsMutex_);
  stats_.pointsFused += fused;
}

void LocalMapping::cullKeyFrames(KeyFrame* kf) {
  const int thObs = options_.redundantObservations;
  int culled = 0;
  std::vector<KeyFrame*> neighbours = kf->ordered;
  for (KeyFrame* k2 : neighbours) {
    if (k2->bad || k2->origin || !k2->loopEdges.empty()) continue;  // a loop's keyframes stay (ORB-SLAM2)
    int redundant = 0, total = 0;
    for (int i = 0; i < k2->size(); ++i) {
      MapPoint* mp = k2->points[i];
      if (!mp || mp->bad) continue;
      if (rgbd_ && (k2->depth[i] > k2->rig->closeDepth || k2->depth[i] < 0)) continue;
      ++total;
      if (mp->numObservations <= thObs) continue;
      const int level = k2->keysUn[i].octave;
      int n = 0;
      for (const auto& [k3, idx] : mp->observations) {
        if (k3 == k2) continue;
        if (k3->keysUn[idx].octave <= level + 1 && ++n >= thObs) break;
      }
      if (n >= thObs) ++redundant;
    }
    if (total > 0 && redundant > options_.redundantFraction * total) {
      k2->setBad();
      map_.eraseKeyFrame(k2);
      ++culled;
    }
  }
  std::lock_guard lock(statsMutex_);
  stats_.keyFramesCulled += culled;
}

}  // namespace interpslam
