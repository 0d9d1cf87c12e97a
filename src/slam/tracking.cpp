#include "slam/tracking.hpp"

#include <algorithm>
#include <chrono>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <set>
#include <shared_mutex>
#include <sstream>
#include <unordered_set>

#include "features/orb_matcher.hpp"
#include "geometry/pnp.hpp"
#include "geometry/two_view.hpp"
#include "optim/pose_optimizer.hpp"
#include "slam/local_mapping.hpp"
#include "slam/map_bundle.hpp"
#include "util/error.hpp"

namespace interpslam {

const char* toString(TrackingState s) {
  switch (s) {
    case TrackingState::NotInitialized: return "not-initialized";
    case TrackingState::Ok: return "ok";
    case TrackingState::Lost: return "lost";
  }
  return "?";
}

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

OrbSettings doubled(OrbSettings s) {
  s.nFeatures *= 2;
  return s;
}

}  // namespace

void TrackingOptions::validate() const {
  auto check = [](bool ok, const char* field, const char* range, double value) {
    if (!ok) {
      std::ostringstream os;
      os << "TrackingOptions::" << field << ": must be " << range << ", got " << value;
      throw Error(os.str());
    }
  };
  check(minInitKeypoints >= 0, "minInitKeypoints", "at least 0", minInitKeypoints);
  check(minRgbdInitPoints >= 0, "minRgbdInitPoints", "at least 0", minRgbdInitPoints);
  check(relocalizationKeyFrames >= 1, "relocalizationKeyFrames", "at least 1", relocalizationKeyFrames);
  check(referenceRatio > 0 && referenceRatio <= 1, "referenceRatio", "in (0, 1]", referenceRatio);
  check(referenceRetryRatio > 0 && referenceRetryRatio <= 1, "referenceRetryRatio", "in (0, 1]",
        referenceRetryRatio);
  check(monoRotationKeyFrameGap >= 0, "monoRotationKeyFrameGap", "at least 0", monoRotationKeyFrameGap);
  check(monoTranslationRatio >= 0, "monoTranslationRatio", "at least 0", monoTranslationRatio);
  check(rgbdKeyFrameMinPoints >= 0, "rgbdKeyFrameMinPoints", "at least 0", rgbdKeyFrameMinPoints);
  check(rgbdMinTrackedWithDepth >= 0, "rgbdMinTrackedWithDepth", "at least 0", rgbdMinTrackedWithDepth);
}

Tracking::Tracking(const Settings& settings, bool rgbd, const TrackingOptions& options, Map& map,
                   LocalMapping& mapper)
    : settings_(settings),
      options_(options),
      map_(map),
      mapper_(mapper),
      extractor_(settings.orb),
      initExtractor_(doubled(settings.orb)),
      scale_(ScaleInfo::fromExtractor(extractor_)),
      initScale_(ScaleInfo::fromExtractor(initExtractor_)) {
  rig_.camera = settings.camera;
  rig_.bf = settings.bf;
  rig_.closeDepth = settings.closeDepthMetres();
  rig_.rgbd = rgbd;
  options_.validate();
  if (!options_.afterSynthesized)
    options_.afterSynthesized = rgbd ? AfterSynthesized::Union : AfterSynthesized::LastReal;
  rig_.bounds = undistortedImageBounds(settings.camera);
  maxFrames_ = std::max(1, static_cast<int>(std::lround(settings.fps)));
}

Tracking::~Tracking() = default;

Frame Tracking::makeFrame(const cv::Mat& image, const cv::Mat& depth, double timestamp, bool synthetic,
                          double& extractMs) {
  auto t0 = std::chrono::steady_clock::now();
  bool monoInit = !rig_.rgbd && state_ == TrackingState::NotInitialized;
  OrbExtractor& ex = monoInit ? initExtractor_ : extractor_;
  OrbFeatures f = ex.extract(image, rig_.camera);
  extractMs = msSince(t0);
  return Frame(nextFrameId_++, timestamp, synthetic, std::move(f), rig_.rgbd ? depth : cv::Mat(),
               monoInit ? &initScale_ : &scale_, &rig_);
}

FrameResult Tracking::track(const cv::Mat& image, const cv::Mat& depth, double timestamp, bool synthetic) {
  FrameResult r;
  auto t0 = std::chrono::steady_clock::now();
  if (!synthetic) ++clock_;
  pendingKeyFrame_ = false;
  current_ = makeFrame(image, depth, timestamp, synthetic, r.extractMs);
  r.frameId = current_.id;
  r.timestamp = timestamp;
  r.synthetic = synthetic;
  r.keypoints = current_.size();

  if (state_ == TrackingState::NotInitialized) {
    bool ok = rig_.rgbd ? initializeRgbd(r) : initializeMonocular(r);
    if (ok) {
      state_ = TrackingState::Ok;
      r.initialized = true;
      r.tracked = true;
      r.T_cw = current_.T_cw;
      r.inliers = current_.countTrackedPoints();
      {
        std::shared_lock lock(map_.mutex());  // a keyframe's pose is local mapping's to move (map.hpp)
        relative_.push_back({current_.id, timestamp, synthetic, referenceKF_, *current_.T_cw * referenceKF_->T_cw.inverse()});
      }
      last_ = current_;
      if (!synthetic) lastReal_ = current_;
    } else if (!rig_.rgbd) {
      last_ = current_;
    }
    r.state = state_;
    r.trackMs = msSince(t0);
    return r;
  }

  bool ok = false;
  {
    std::shared_lock lock(map_.mutex());
    if (state_ == TrackingState::Ok) {
      checkReplacedInLastFrame();
      if (velocity_ && current_.id > lastRelocFrameId_ + 1) {
        r.motionModelUsed = true;
        ok = trackWithMotionModel(r);
        if (!ok) ok = trackReferenceKeyFrame(r);
      } else {
        ok = trackReferenceKeyFrame(r);
      }
      // ORB-SLAM2 declares the frame lost here and relocalizes from the next one; the frame itself
      // is tried against the relocalization candidates at once (the reference keyframe may not be
      // the one that sees it best: after a sudden turn back, an older one does)
      if (!ok && options_.relocalizeAtOnce) {
        ok = relocalize(r, /*lost=*/false);
        r.rescued = ok;
      }
    } else {
      ok = relocalize(r, /*lost=*/true);
      r.relocalized = ok;
    }
    current_.referenceKF = referenceKF_;
    if (ok) ok = trackLocalMap(r);
  }

  if (ok) {
    state_ = TrackingState::Ok;
    if (last_.T_cw) velocity_ = (*current_.T_cw) * last_.T_cw->inverse();
    else velocity_.reset();
    // outliers of the pose optimization are dropped before a keyframe is made from the frame:
    // kept (as ORB-SLAM2 does) they pull the keyframe off in its first local BA
    dropOutliers();
    if (needNewKeyFrame()) {
      if (deferRealKeyFrame_ && !synthetic) {
        pendingKeyFrame_ = true;
      } else {
        std::unique_lock lock(map_.mutex());
        createNewKeyFrame();
        r.newKeyFrame = true;
      }
    }
    r.tracked = true;
    r.T_cw = current_.T_cw;
    lastKnownPose_ = current_.T_cw;
    {
      // the reference keyframe's pose is read under the map lock: local BA on the mapping thread
      // writes it (found by ThreadSanitizer: a torn read gives the frame a wrong trajectory entry)
      std::shared_lock lock(map_.mutex());
      relative_.push_back({current_.id, timestamp, synthetic, referenceKF_, *current_.T_cw * referenceKF_->T_cw.inverse()});
    }
  } else {
    if (state_ == TrackingState::Ok) lostSince_ = clock_;
    state_ = TrackingState::Lost;
    velocity_.reset();
    current_.T_cw.reset();
    bool youngMap = false;
    {
      std::shared_lock lock(map_.mutex());  // local mapping culls keyframes on its thread
      youngMap = map_.numKeyFrames() <= 5;
    }
    bool rgbdGiveUp = rig_.rgbd && clock_ >= lostSince_ + static_cast<std::uint64_t>(maxFrames_);
    if (allowReset_ && (youngMap || rgbdGiveUp)) {
      reset();
      r.reset = true;
    }
  }
  last_ = current_;
  if (!synthetic) lastReal_ = current_;
  r.state = state_;
  r.trackMs = msSince(t0);
  return r;
}


bool Tracking::initializeRgbd(FrameResult&) {
  int withDepth = 0;
  for (float d : current_.depth) withDepth += d > 0;
  if (withDepth < options_.minRgbdInitPoints) return false;
  std::unique_lock lock(map_.mutex());
  current_.T_cw = lastKnownPose_.value_or(SE3());
  KeyFrame* kf = map_.createKeyFrame(current_);
  for (int i = 0; i < current_.size(); ++i) {
    auto X = current_.unproject(i);
    if (!X) continue;
    MapPoint* mp = map_.createMapPoint(*X, kf);
    mp->addObservation(kf, i);
    kf->addPoint(mp, i);
    mp->computeDistinctiveDescriptor();
    mp->updateNormalAndDepth();
    current_.points[i] = mp;
  }
  lastKeyFrameMedianDepth_ = kf->sceneMedianDepth();
  mapper_.insertKeyFrame(kf);
  lastKeyFrame_ = referenceKF_ = current_.referenceKF = kf;
  lastKeyFrameClock_ = clock_;
  localKeyFrames_ = {kf};
  localPoints_ = map_.mapPoints();
  return true;
}

bool Tracking::initializeMonocular(FrameResult& r) {
  if (!initFrame_) {
    if (current_.size() > options_.minInitKeypoints) {
      initFrame_ = std::make_unique<Frame>(current_);
      initPrevMatched_.clear();
      for (const auto& k : current_.keysUn) initPrevMatched_.push_back(k.pt);
    }
    return false;
  }
  if (current_.size() <= options_.minInitKeypoints) {
    initFrame_.reset();
    return false;
  }
  std::vector<int> matches12;
  std::vector<cv::Point2f> prev = initPrevMatched_;
  int n = OrbMatcher::searchForInitialization(initFrame_->keysUn, initFrame_->descriptors, current_.grid,
                                              current_.descriptors, prev, matches12, 100.f, 0.9f, true);
  r.matches = n;
  if (n < 100) {
    initFrame_.reset();
    return false;
  }
  initPrevMatched_ = prev;
  std::vector<cv::Point2f> ref, cur;
  for (const auto& k : initFrame_->keysUn) ref.push_back(k.pt);
  for (const auto& k : current_.keysUn) cur.push_back(k.pt);
  std::vector<TwoViewMatch> m;
  for (int i = 0; i < static_cast<int>(matches12.size()); ++i)
    if (matches12[i] >= 0) m.emplace_back(i, matches12[i]);
  TwoViewParams params;
  params.seed = options_.seed + static_cast<std::uint64_t>(initAttempts_++);
  TwoViewResult tv = initializeTwoView(ref, cur, m, rig_.camera, params);
  if (!tv.success) return false;
  return createInitialMonocularMap(tv.points, m, tv.triangulated, tv.T_cur_ref);
}

bool Tracking::createInitialMonocularMap(const std::vector<Eigen::Vector3d>& points,
                                         const std::vector<std::pair<int, int>>& matches, const std::vector<bool>& good,
                                         const SE3& T_cur_ref) {
  std::unique_lock lock(map_.mutex());
  initFrame_->T_cw = SE3();
  current_.T_cw = T_cur_ref;
  KeyFrame* kfIni = map_.createKeyFrame(*initFrame_);
  KeyFrame* kfCur = map_.createKeyFrame(current_);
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
    current_.points[j] = mp;
  }
  kfIni->updateConnections();
  kfCur->updateConnections();
  bundleAdjustKeyFrames(map_, {kfIni, kfCur}, {}, 20, /*alreadyLocked=*/true, /*fixOrigin=*/true);

  float medianDepth = kfIni->sceneMedianDepth();
  if (medianDepth <= 0 || kfCur->trackedPoints(1) < 100) {
    lock.unlock();
    reset();
    return false;
  }
  double inv = 1.0 / medianDepth;
  kfCur->T_cw.t *= inv;
  for (MapPoint* mp : kfIni->goodPoints()) {
    mp->position *= inv;
    mp->updateNormalAndDepth();
  }
  current_.T_cw = kfCur->T_cw;
  for (int j = 0; j < current_.size(); ++j)
    if (current_.points[j] && current_.points[j]->bad) current_.points[j] = nullptr;
  lastKeyFrameMedianDepth_ = kfCur->sceneMedianDepth();
  mapper_.insertKeyFrame(kfIni);
  mapper_.insertKeyFrame(kfCur);
  lastKeyFrame_ = referenceKF_ = current_.referenceKF = kfCur;
  lastKeyFrameClock_ = clock_;
  localKeyFrames_ = {kfCur, kfIni};
  localPoints_ = map_.mapPoints();
  initFrame_.reset();
  return true;
}

void Tracking::checkReplacedInLastFrame() {
  for (Frame* f : {&last_, &lastReal_})
    for (auto& mp : f->points)
      if (mp && mp->bad) mp = mp->resolve();
}

namespace {

// Projection search of `points` (world positions + descriptors + predicted octave + angles) into frame.
struct Candidates {
  std::vector<MapPoint*> points;
  ProjectionQuery query;
};

}  // namespace

bool Tracking::trackWithMotionModel(FrameResult& r) {
  current_.T_cw = (*velocity_) * (*last_.T_cw);
  std::fill(current_.points.begin(), current_.points.end(), nullptr);
  std::fill(current_.outlier.begin(), current_.outlier.end(), 0);

  // the last frame's points, projected with the predicted pose. A real frame after synthesized
  // ones (TrackingOptions::afterSynthesized): Union (RGB-D) also gets the last real frame's points
  // that the synthesized frame lacks, with descriptors from a real image; LastReal (monocular) gets
  // the last real frame's points only, the synthesized frames give just the predicted pose
  Candidates c;
  const PinholeCamera& cam = rig_.camera;
  std::unordered_set<const MapPoint*> seen;
  const bool afterSynth = !current_.synthetic && last_.synthetic && lastReal_.T_cw && lastReal_.size() > 0;
  const bool lastRealOnly = afterSynth && options_.afterSynthesized == AfterSynthesized::LastReal;
  if (afterSynth && !lastRealOnly)
    for (const MapPoint* mp : last_.points) seen.insert(mp);
  for (const Frame* f : {lastRealOnly ? nullptr : &last_, afterSynth ? &lastReal_ : nullptr}) {
    if (!f) continue;
    const bool extra = f == &lastReal_;  // only points the synthesized frame did not have
    for (int i = 0; i < f->size(); ++i) {
      MapPoint* mp = f->points[i];
      if (!mp || mp->bad || f->outlier[i] || (extra && !seen.insert(mp).second)) continue;
      Eigen::Vector3d Xc = (*current_.T_cw) * mp->position;
      if (Xc.z() <= 0) continue;
      Eigen::Vector2d uv = cam.project(Xc);
      const cv::Rect2f& b = rig_.bounds;
      if (uv.x() < b.x || uv.x() > b.x + b.width || uv.y() < b.y || uv.y() > b.y + b.height) continue;
      c.points.push_back(mp);
      c.query.positions.emplace_back(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
      c.query.octaves.push_back(f->keysUn[i].octave);
      c.query.angles.push_back(f->keysUn[i].angle);
      c.query.descriptors.push_back(f->descriptors.row(i));
    }
  }
  if (c.points.empty()) return false;
  ProjectionSearchOptions opt;
  opt.radius = 15.0f;  // ORB-SLAM2: 15 for monocular and RGB-D, 7 for stereo
  opt.levelsBelow = 1;
  opt.levelsAbove = 1;
  opt.maxDistance = OrbMatcher::TH_HIGH;
  opt.nnRatio = 1.0f;
  opt.checkOrientation = true;
  std::vector<int> matches;
  int n = OrbMatcher::searchByProjection(c.query, current_.grid, current_.descriptors, scale_.scale, opt, matches);
  if (n < 20) {
    opt.radius *= 2;
    n = OrbMatcher::searchByProjection(c.query, current_.grid, current_.descriptors, scale_.scale, opt, matches);
  }
  if (n < 20) return false;
  for (std::size_t k = 0; k < matches.size(); ++k)
    if (matches[k] >= 0) current_.points[matches[k]] = c.points[k];
  r.matches = n;
  int inliers = optimizeCurrentPose();
  dropOutliers();
  return inliers >= 10;
}

void Tracking::dropOutliers() {
  for (int i = 0; i < current_.size(); ++i)
    if (current_.outlier[i]) {
      current_.points[i] = nullptr;
      current_.outlier[i] = 0;
    }
}

std::vector<cv::DMatch> Tracking::matchKeyFramePoints(const KeyFrame* kf, float nnRatio,
                                                      std::vector<MapPoint*>& points) const {
  std::vector<cv::KeyPoint> kps;
  cv::Mat descs;
  points.clear();
  for (int i = 0; i < kf->size(); ++i) {
    MapPoint* mp = kf->points[i];
    if (!mp || mp->bad) continue;
    kps.push_back(kf->keysUn[i]);
    descs.push_back(kf->descriptors.row(i));
    points.push_back(mp);
  }
  if (points.size() < 15) return {};
  BruteForceOptions bo;
  bo.maxDistance = OrbMatcher::TH_LOW;
  bo.nnRatio = nnRatio;
  bo.checkOrientation = true;
  return OrbMatcher::matchBruteForce(kps, descs, current_.keysUn, current_.descriptors, bo);
}

bool Tracking::trackReferenceKeyFrame(FrameResult& r) {
  // Until the bag-of-words vocabulary lands this matches the reference keyframe's map points by
  // descriptor against the whole frame (ratio and orientation tests), which needs no pose prior.
  // A ratio test against every feature of the frame is stricter than ORB-SLAM2's against the
  // features of one vocabulary node: where it leaves too few matches (typically the first frame
  // of a sudden turn, where the motion model has just failed) a looser ratio is tried. The pose
  // is optimized from the last frame's, as ORB-SLAM2 does; where that leaves too few inliers (the
  // frame turned too far from the last one) it is estimated from the matches alone (PnP RANSAC,
  // as relocalization does). Either must still pass the local map's inlier count.
  KeyFrame* ref = referenceKF_;
  if (!ref) return false;
  std::vector<MapPoint*> mps;
  auto matches = matchKeyFramePoints(ref, options_.referenceRatio, mps);
  if (matches.size() < 15 && options_.referenceRetryRatio > options_.referenceRatio) {
    matches = matchKeyFramePoints(ref, options_.referenceRetryRatio, mps);
    r.referenceRetry = true;
  }
  r.matches = static_cast<int>(matches.size());
  if (matches.size() < 15) return false;
  std::fill(current_.points.begin(), current_.points.end(), nullptr);
  std::fill(current_.outlier.begin(), current_.outlier.end(), 0);
  for (const auto& m : matches) current_.points[m.trainIdx] = mps[m.queryIdx];
  current_.T_cw = last_.T_cw ? *last_.T_cw : ref->T_cw;
  int inliers = optimizeCurrentPose();
  if (inliers < 10 && options_.referencePnP) {
    inliers = poseFromMatches(matches, mps);
    r.referencePnP = inliers >= 10;
  }
  dropOutliers();
  return inliers >= 10;
}

int Tracking::poseFromMatches(const std::vector<cv::DMatch>& matches, const std::vector<MapPoint*>& mps) {
  std::vector<Eigen::Vector3d> obj;
  std::vector<Eigen::Vector2d> img;
  for (const auto& m : matches) {
    obj.push_back(mps[m.queryIdx]->position);
    const cv::Point2f& p = current_.keysUn[m.trainIdx].pt;
    img.emplace_back(p.x, p.y);
  }
  PnPParams pp;
  pp.seed = options_.seed;
  PnPResult pnp = estimatePosePnP(obj, img, rig_.camera, pp);
  if (!pnp.success) return 0;
  current_.T_cw = pnp.T_cw;
  std::fill(current_.points.begin(), current_.points.end(), nullptr);
  std::fill(current_.outlier.begin(), current_.outlier.end(), 0);
  for (std::size_t k = 0; k < matches.size(); ++k)
    if (pnp.inliers[k]) current_.points[matches[k].trainIdx] = mps[matches[k].queryIdx];
  return optimizeCurrentPose();
}

bool Tracking::relocalize(FrameResult& r, bool lost) {
  // Candidate keyframes: the most recent ones and the last reference keyframe's neighbours.
  std::vector<KeyFrame*> all = map_.keyFrames();
  std::vector<KeyFrame*> candidates;
  std::set<KeyFrame*, ById> seen;
  auto add = [&](KeyFrame* kf) {
    if (kf && !kf->bad && seen.insert(kf).second) candidates.push_back(kf);
  };
  if (referenceKF_) {
    add(referenceKF_);
    for (KeyFrame* kf : referenceKF_->bestCovisibles(options_.relocalizationKeyFrames / 2)) add(kf);
  }
  for (auto it = all.rbegin(); it != all.rend() && static_cast<int>(candidates.size()) < options_.relocalizationKeyFrames; ++it)
    add(*it);

  for (KeyFrame* kf : candidates) {
    std::vector<MapPoint*> mps;
    auto matches = matchKeyFramePoints(kf, 0.75f, mps);
    if (matches.size() < 15) continue;
    const int good = poseFromMatches(matches, mps);
    if (good < 10) continue;
    dropOutliers();
    r.matches = good;
    referenceKF_ = kf;
    if (lost) {  // ORB-SLAM2's rules after a relocalization (the motion model was lost with the track)
      lastRelocFrameId_ = current_.id;
      lastRelocClock_ = clock_;
    }
    return true;
  }
  return false;
}

void Tracking::updateLocalMap() {
  // keyframes that see the current frame's points, weighted by how many
  std::map<KeyFrame*, int, ById> counter;
  for (int i = 0; i < current_.size(); ++i) {
    MapPoint* mp = current_.points[i];
    if (!mp) continue;
    if (mp->bad) {
      current_.points[i] = nullptr;
      continue;
    }
    for (const auto& [kf, idx] : mp->observations) counter[kf]++;
  }
  localKeyFrames_.clear();
  KeyFrame* best = nullptr;
  int bestCount = 0;
  for (const auto& [kf, n] : counter) {
    if (kf->bad) continue;
    if (n > bestCount) {
      bestCount = n;
      best = kf;
    }
    localKeyFrames_.push_back(kf);
    kf->trackReferenceForFrame = current_.id;
  }
  // neighbours, children, parent (up to 80 keyframes)
  const std::size_t base = localKeyFrames_.size();
  for (std::size_t k = 0; k < base && localKeyFrames_.size() < 80; ++k) {
    KeyFrame* kf = localKeyFrames_[k];
    for (KeyFrame* n : kf->bestCovisibles(10))
      if (!n->bad && n->trackReferenceForFrame != current_.id) {
        n->trackReferenceForFrame = current_.id;
        localKeyFrames_.push_back(n);
        break;
      }
    for (KeyFrame* c : kf->children)
      if (!c->bad && c->trackReferenceForFrame != current_.id) {
        c->trackReferenceForFrame = current_.id;
        localKeyFrames_.push_back(c);
        break;
      }
    KeyFrame* p = kf->parent;
    if (p && !p->bad && p->trackReferenceForFrame != current_.id) {
      p->trackReferenceForFrame = current_.id;
      localKeyFrames_.push_back(p);
    }
  }
  if (best) {
    referenceKF_ = best;
    current_.referenceKF = best;
  }
  localPoints_.clear();
  for (KeyFrame* kf : localKeyFrames_)
    for (MapPoint* mp : kf->points)
      if (mp && !mp->bad && mp->trackReferenceForFrame != current_.id) {
        mp->trackReferenceForFrame = current_.id;
        localPoints_.push_back(mp);
      }
}

int Tracking::searchLocalPoints(int& inView) {
  // a synthesized frame is no observation: it leaves the points' visible/found counts (which
  // decide their culling) alone
  const int seen = current_.synthetic ? 0 : 1;
  inView = 0;
  for (MapPoint* mp : current_.points)
    if (mp && !mp->bad) {
      mp->visible += seen;
      mp->lastFrameSeen = current_.id;
      mp->trackInView = false;
      ++inView;
    }
  Candidates c;
  for (MapPoint* mp : localPoints_) {
    if (mp->lastFrameSeen == current_.id || mp->bad) continue;
    if (current_.isInFrustum(mp, 0.5f)) {
      mp->visible += seen;
      c.points.push_back(mp);
      c.query.positions.emplace_back(mp->trackProjX, mp->trackProjY);
      c.query.octaves.push_back(mp->trackScaleLevel);
      c.query.radiusFactors.push_back(mp->trackViewCos > 0.998f ? 2.5f : 4.0f);
      c.query.descriptors.push_back(mp->descriptor);
    }
  }
  inView += static_cast<int>(c.points.size());
  if (c.points.empty()) return 0;
  ProjectionSearchOptions opt;
  opt.radius = rig_.rgbd ? 3.0f : 1.0f;
  if (current_.id < lastRelocFrameId_ + 2) opt.radius = 5.0f;
  opt.levelsBelow = 1;
  opt.levelsAbove = 0;
  opt.maxDistance = OrbMatcher::TH_HIGH;
  opt.nnRatio = 0.8f;
  std::vector<uint8_t> available(current_.size(), 1);
  for (int i = 0; i < current_.size(); ++i)
    if (current_.points[i] && !current_.points[i]->observations.empty()) available[i] = 0;
  std::vector<int> matches;
  int n = OrbMatcher::searchByProjection(c.query, current_.grid, current_.descriptors, scale_.scale, opt, matches,
                                         available);
  for (std::size_t k = 0; k < matches.size(); ++k)
    if (matches[k] >= 0) current_.points[matches[k]] = c.points[k];
  return n;
}

int Tracking::optimizeCurrentPose() {
  std::vector<PoseObservation> obs;
  std::vector<int> index;
  for (int i = 0; i < current_.size(); ++i) {
    MapPoint* mp = current_.points[i];
    if (!mp || mp->bad) continue;
    const cv::KeyPoint& k = current_.keysUn[i];
    obs.push_back({mp->position, {k.pt.x, k.pt.y}, current_.uRight[i], current_.scale->invSigma2[k.octave]});
    index.push_back(i);
  }
  if (obs.size() < 3) return 0;
  auto res = optimizePose(*current_.T_cw, obs, rig_.camera, rig_.bf);
  current_.T_cw = res.T_cw;
  for (std::size_t k = 0; k < index.size(); ++k) current_.outlier[index[k]] = res.inlier[k] ? 0 : 1;
  return res.inliers;
}

bool Tracking::trackLocalMap(FrameResult& r) {
  updateLocalMap();
  r.localKeyFrames = static_cast<int>(localKeyFrames_.size());
  int found = searchLocalPoints(r.inView);
  r.matches += found;
  std::fill(current_.outlier.begin(), current_.outlier.end(), 0);
  optimizeCurrentPose();
  matchesInliers_ = 0;
  r.inliersFromSynthesized = 0;
  std::vector<double> ages;
  for (int i = 0; i < current_.size(); ++i) {
    MapPoint* mp = current_.points[i];
    if (!mp) continue;
    if (!current_.outlier[i]) {
      if (!current_.synthetic) mp->found++;
      if (!mp->observations.empty()) {
        ++matchesInliers_;
        if (mp->reference) {
          if (mp->reference->synthetic) ++r.inliersFromSynthesized;
          ages.push_back(current_.timestamp - mp->reference->timestamp);
        }
      }
    }
  }
  if (!ages.empty()) {
    std::nth_element(ages.begin(), ages.begin() + ages.size() / 2, ages.end());
    r.inlierAgeMedian = ages[ages.size() / 2];
  }
  r.inliers = matchesInliers_;
  if (clock_ < lastRelocClock_ + static_cast<std::uint64_t>(maxFrames_) && matchesInliers_ < 50) return false;
  return matchesInliers_ >= 30;
}

bool Tracking::needNewKeyFrame() const {
  if (mapper_.stopped()) return false;
  if (current_.synthetic && !options_.syntheticKeyFrames) return false;
  int nKFs = 0, refMatches = 0;
  {
    // the keyframe count under the map lock too: local mapping culls keyframes on its thread
    // (found by ThreadSanitizer)
    std::shared_lock lock(map_.mutex());
    nKFs = static_cast<int>(map_.numKeyFrames());
    if (clock_ < lastRelocClock_ + static_cast<std::uint64_t>(maxFrames_) && nKFs > maxFrames_) return false;
    const int minObs = nKFs <= 2 ? 2 : 3;
    refMatches = referenceKF_ ? referenceKF_->trackedPoints(minObs) : 0;
  }
  const bool idle = mapper_.acceptsKeyFrames();
  int trackedClose = 0, nonTrackedClose = 0, trackedDepth = 0, nonTrackedDepth = 0;
  if (rig_.rgbd) {
    for (int i = 0; i < current_.size(); ++i) {
      const float d = current_.depth[i];
      if (d <= 0) continue;
      const bool tracked = current_.points[i] && !current_.outlier[i];
      (tracked ? trackedDepth : nonTrackedDepth)++;
      if (d < rig_.closeDepth) (tracked ? trackedClose : nonTrackedClose)++;
    }
  }
  // ORB-SLAM2's close-point rule, and the same at any depth (TrackingOptions::rgbdMinTrackedWithDepth)
  const bool needClose =
      rig_.rgbd && ((trackedClose < 100 && nonTrackedClose > 70) ||
                    (trackedDepth < options_.rgbdMinTrackedWithDepth && nonTrackedDepth > 70));
  double thRefRatio = rig_.rgbd ? 0.75 : 0.9;
  if (nKFs < 2) thRefRatio = 0.4;
  const bool c1a = clock_ >= lastKeyFrameClock_ + static_cast<std::uint64_t>(maxFrames_);
  int minFrames = minFrames_;
  if (!rig_.rgbd && options_.monoRotationKeyFrameGap > minFrames && lastKeyFrame_ && current_.T_cw) {
    std::shared_lock lock(map_.mutex());
    const double median = lastKeyFrame_->sceneMedianDepth();
    const double moved = (current_.T_cw->inverse().t - lastKeyFrame_->cameraCenter()).norm();
    if (median > 0 && moved < options_.monoTranslationRatio * median) minFrames = options_.monoRotationKeyFrameGap;
  }
  const bool c1b = clock_ >= lastKeyFrameClock_ + static_cast<std::uint64_t>(minFrames) && idle;
  const bool c1c = rig_.rgbd && (matchesInliers_ < refMatches * 0.25 || needClose);
  const bool c2 = (matchesInliers_ < refMatches * thRefRatio || needClose) && matchesInliers_ > 15;
  if (!((c1a || c1b || c1c) && c2)) return false;
  if (idle) return true;
  mapper_.interruptBA();
  return rig_.rgbd && mapper_.queueSize() < 3;
}

void Tracking::createNewKeyFrame() {
  KeyFrame* kf = map_.createKeyFrame(current_);
  referenceKF_ = current_.referenceKF = kf;
  if (rig_.rgbd && (!current_.synthetic || options_.syntheticKeyFramePoints)) {
    std::vector<std::pair<float, int>> byDepth;
    for (int i = 0; i < current_.size(); ++i)
      if (current_.depth[i] > 0) byDepth.emplace_back(current_.depth[i], i);
    std::sort(byDepth.begin(), byDepth.end());
    int nPoints = 0, nMapped = 0;
    for (const auto& [d, i] : byDepth) {
      MapPoint* mp = current_.points[i];
      bool create = !mp || mp->bad || mp->observations.empty();
      if (create) {
        if (mp) {
          kf->points[i] = nullptr;
          current_.points[i] = nullptr;
        }
        auto X = current_.unproject(i);
        if (X) {
          MapPoint* np = map_.createMapPoint(*X, kf);
          np->addObservation(kf, i);
          kf->addPoint(np, i);
          np->computeDistinctiveDescriptor();
          np->updateNormalAndDepth();
          current_.points[i] = np;
          current_.outlier[i] = 0;
        }
      }
      ++nPoints;
      if (kf->points[i]) ++nMapped;
      // ORB-SLAM2: every point closer than ThDepth, beyond it until 100 are counted; and here until
      // the keyframe holds rgbdKeyFrameMinPoints map points
      if (d > rig_.closeDepth && nPoints > 100 && nMapped >= options_.rgbdKeyFrameMinPoints) break;
    }
  }
  lastKeyFrameMedianDepth_ = kf->sceneMedianDepth();
  mapper_.insertKeyFrame(kf);
  lastKeyFrame_ = kf;
  lastKeyFrameClock_ = clock_;
}

Tracking::Snapshot Tracking::snapshot() const {
  // the map's counters under its lock: local mapping creates points (triangulation) on its thread
  // (found by ThreadSanitizer)
  std::shared_lock lock(map_.mutex());
  return {last_,         lastReal_,          velocity_,          lastKnownPose_,    state_,          referenceKF_,
          lastKeyFrame_, lastKeyFrameClock_, lastRelocFrameId_, lastRelocClock_, lostSince_,
          clock_,        relative_.size(),   matchesInliers_,   map_.keyFramesCreated(),
          map_.pointsCreated()};
}

bool Tracking::commitDeferredKeyFrame() {
  if (!pendingKeyFrame_) return false;
  pendingKeyFrame_ = false;
  {
    std::unique_lock lock(map_.mutex());
    createNewKeyFrame();
  }
  last_ = lastReal_ = current_;  // the next frame's projection search sees the keyframe's new points
  return true;
}

void Tracking::restore(const Snapshot& s) {
  pendingKeyFrame_ = false;
  if (map_.keyFramesCreated() > s.keyFramesCreated) {
    mapper_.runUntilIdle();  // nothing of the attempt may still be in local mapping's hands
    std::unique_lock lock(map_.mutex());
    for (KeyFrame* kf : map_.keyFrames())
      if (kf->id >= s.keyFramesCreated && !kf->bad && !kf->origin) {
        for (int i = 0; i < kf->size(); ++i) {
          MapPoint* mp = kf->points[i];
          if (!mp || mp->bad) continue;
          if (mp->id >= s.pointsCreated) {
            mp->setBad();
          } else if (!mp->eraseObservation(kf, /*cullWhenFew=*/false)) {
            mp->computeDistinctiveDescriptor();
            mp->updateNormalAndDepth();
          }
          kf->points[i] = nullptr;
        }
        kf->setBad();
        map_.eraseKeyFrame(kf);
        ++discardedKeyFrames_;
      }
  }
  last_ = s.last;
  lastReal_ = s.lastReal;
  velocity_ = s.velocity;
  lastKnownPose_ = s.lastKnownPose;
  state_ = s.state;
  referenceKF_ = s.referenceKF;
  lastKeyFrame_ = s.lastKeyFrame;
  lastKeyFrameClock_ = s.lastKeyFrameClock;
  lastRelocFrameId_ = s.lastRelocFrameId;
  lastRelocClock_ = s.lastRelocClock;
  lostSince_ = s.lostSince;
  clock_ = s.clock;
  relative_.resize(std::min(relative_.size(), s.relativeCount));
  matchesInliers_ = s.matchesInliers;
  // points of the last frame may have been replaced or culled since the snapshot
  checkReplacedInLastFrame();
}

void Tracking::reset() {
  mapper_.reset();
  std::unique_lock lock(map_.mutex());
  map_.clear();
  ++resets_;
  state_ = TrackingState::NotInitialized;
  velocity_.reset();
  referenceKF_ = lastKeyFrame_ = nullptr;
  localKeyFrames_.clear();
  localPoints_.clear();
  initFrame_.reset();
  std::fill(current_.points.begin(), current_.points.end(), nullptr);
  std::fill(last_.points.begin(), last_.points.end(), nullptr);
  std::fill(lastReal_.points.begin(), lastReal_.points.end(), nullptr);
}

}  // namespace interpslam
