#include "slam/loop_closing.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <shared_mutex>

#include "features/descriptor_distance.hpp"
#include "features/orb_matcher.hpp"
#include "geometry/sim3_ransac.hpp"
#include "optim/bundle_adjuster.hpp"
#include "optim/sim3_optimizer.hpp"
#include "slam/local_mapping.hpp"
#include "slam/place_recognition.hpp"
#include "slam/point_fusion.hpp"
#include "util/error.hpp"
#include "vocabulary/bow_matcher.hpp"

namespace interpslam {

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// As fusion: a point is matched only from within 60 degrees of its mean view.
constexpr double kMinViewCos = 0.5;

bool inBounds(const cv::Rect2f& b, double u, double v) {
  return u >= b.x && u <= b.x + b.width && v >= b.y && v <= b.y + b.height;
}

bool good(const MapPoint* mp) { return mp && !mp->bad; }

// ORB-SLAM2's SearchByProjection(KF, Scw, points, matched, th): each point (world coordinates of
// the loop's side) projected into kf through Scw, matched to the closest free keypoint at its
// predicted level within th x the level's scale (distance <= TH_LOW). Returns the matches added.
int searchByProjection(const KeyFrame& kf, const Similarity& Scw, const std::vector<MapPoint*>& points,
                       std::vector<MapPoint*>& matched, float th) {
  const PinholeCamera& cam = kf.rig->camera;
  const ScaleInfo& sc = *kf.scale;
  const Eigen::Vector3d Ow = Scw.inverse().t;
  std::set<MapPoint*, ById> already;
  for (MapPoint* mp : matched)
    if (mp) already.insert(mp);
  std::vector<int> cand;
  int added = 0;
  for (MapPoint* mp : points) {
    if (!good(mp) || already.count(mp)) continue;
    const Eigen::Vector3d Xc = Scw * mp->position;
    if (Xc.z() <= 0) continue;
    const double u = cam.fx * Xc.x() / Xc.z() + cam.cx, v = cam.fy * Xc.y() / Xc.z() + cam.cy;
    if (!inBounds(kf.rig->bounds, u, v)) continue;
    const Eigen::Vector3d PO = mp->position - Ow;
    const float dist = static_cast<float>(PO.norm());
    if (!mp->inScaleRange(dist)) continue;
    if (PO.dot(mp->normal) < kMinViewCos * dist) continue;
    const int level = sc.predictLevel(mp->maxDistance, dist);
    kf.grid.featuresInArea(static_cast<float>(u), static_cast<float>(v), th * sc.scale[level], std::max(0, level - 1),
                           level, cand);
    int bestDist = 256, bestIdx = -1;
    for (int idx : cand) {
      if (matched[idx]) continue;
      const int d = descriptorDistance(mp->descriptor, 0, kf.descriptors, idx);
      if (d < bestDist) {
        bestDist = d;
        bestIdx = idx;
      }
    }
    if (bestIdx >= 0 && bestDist <= OrbMatcher::TH_LOW) {
      matched[bestIdx] = mp;
      already.insert(mp);
      ++added;
    }
  }
  return added;
}

Sim3Correspondence correspondence(const KeyFrame& k1, int i1, const KeyFrame& k2, int i2) {
  Sim3Correspondence c;
  c.p1 = k1.T_cw * k1.points[i1]->position;
  c.p2 = k2.T_cw * k2.points[i2]->position;
  c.uv1 = {k1.keysUn[i1].pt.x, k1.keysUn[i1].pt.y};
  c.uv2 = {k2.keysUn[i2].pt.x, k2.keysUn[i2].pt.y};
  c.sigma2_1 = k1.scale->sigma2[k1.keysUn[i1].octave];
  c.sigma2_2 = k2.scale->sigma2[k2.keysUn[i2].octave];
  return c;
}

// The lowest score between kf and its covisible keyframes: a loop (or a merge) must look at least
// as similar (1 where kf has none yet).
double lowestCovisibleScore(const KeyFrame& kf) {
  double minScore = 1.0;
  for (KeyFrame* n : kf.ordered)
    if (!n->bad) minScore = std::min(minScore, Vocabulary::score(kf.bow, n->bow));
  return minScore;
}

void check(bool ok, const char* field, const char* range, double value) {
  requireOptionRange(ok, std::string("LoopClosingOptions::") + field, range, value);
}

}  // namespace

void LoopClosingOptions::validate() const {
  check(minKeyFrames >= 0, "minKeyFrames", "at least 0", minKeyFrames);
  check(keyFramesAfterLoop >= 0, "keyFramesAfterLoop", "at least 0", keyFramesAfterLoop);
  check(consistency >= 0, "consistency", "at least 0", consistency);
  check(bowRatio > 0 && bowRatio <= 1, "bowRatio", "in (0, 1]", bowRatio);
  check(minBowMatches >= 3, "minBowMatches", "at least 3", minBowMatches);
  check(ransacMinInliers >= 3, "ransacMinInliers", "at least 3", ransacMinInliers);
  check(ransacIterations >= 1, "ransacIterations", "at least 1", ransacIterations);
  check(sim3SearchRadius > 0, "sim3SearchRadius", "positive", sim3SearchRadius);
  check(minOptimizedInliers >= 3, "minOptimizedInliers", "at least 3", minOptimizedInliers);
  check(loopSearchRadius > 0, "loopSearchRadius", "positive", loopSearchRadius);
  check(minLoopMatches >= 0, "minLoopMatches", "at least 0", minLoopMatches);
  check(fuseRadius > 0, "fuseRadius", "positive", fuseRadius);
  check(essentialGraphMinWeight >= 0, "essentialGraphMinWeight", "at least 0", essentialGraphMinWeight);
  check(essentialGraphIterations >= 1, "essentialGraphIterations", "at least 1", essentialGraphIterations);
  check(globalBundleMaxChi2 > 0, "globalBundleMaxChi2", "positive", globalBundleMaxChi2);
  check(maxCorrectionDeg > 0 && maxCorrectionDeg <= 180, "maxCorrectionDeg", "in (0, 180]", maxCorrectionDeg);
  check(maxCandidateTurnDeg > 0 && maxCandidateTurnDeg <= 180, "maxCandidateTurnDeg", "in (0, 180]",
        maxCandidateTurnDeg);
  check(globalBundleIterations >= 1, "globalBundleIterations", "at least 1", globalBundleIterations);
}

// A loop found for a keyframe: the keyframe it closes with, the keyframe's pose in that keyframe's
// world (Scw: world -> camera, scaled for monocular), and the loop side's points matched to its
// keypoints, out of all the points of the loop keyframe's neighbourhood.
struct LoopClosing::Loop {
  KeyFrame* loopKF = nullptr;
  Similarity Scw;
  std::vector<MapPoint*> matched;
  std::vector<MapPoint*> loopPoints;
  int matches = 0;
};

LoopClosing::LoopClosing(Map& map, LocalMapping& mapper, FrameGate& gate, bool rgbd, bool threaded,
                         const LoopClosingOptions& options)
    : map_(map), mapper_(mapper), gate_(gate), rgbd_(rgbd), threaded_(threaded), options_(options) {
  options_.validate();
  if (threaded_) thread_ = std::thread([this] { worker(); });
}

LoopClosing::~LoopClosing() { finish(); }

void LoopClosing::insertKeyFrame(KeyFrame* kf) {
  if (!options_.enabled) return;
  {
    std::lock_guard lock(queueMutex_);
    queue_.push_back(kf);
  }
  queueCv_.notify_one();
}

void LoopClosing::runUntilIdle() {
  if (!threaded_) {
    for (;;) {
      KeyFrame* kf = nullptr;
      {
        std::lock_guard lock(queueMutex_);
        if (queue_.empty()) return;
        kf = queue_.front();
        queue_.pop_front();
      }
      process(kf);
    }
  }
  std::unique_lock lock(queueMutex_);
  idleCv_.wait(lock, [this] { return queue_.empty() && !busy_ && !gbaRunning_; });
}

void LoopClosing::finish() {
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
  if (gbaThread_.joinable()) gbaThread_.join();
}

LoopClosingStats LoopClosing::stats() const {
  std::lock_guard lock(statsMutex_);
  return stats_;
}

void LoopClosing::worker() {
  for (;;) {
    KeyFrame* kf = nullptr;
    {
      std::unique_lock lock(queueMutex_);
      queueCv_.wait(lock, [this] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) break;  // stop_
      kf = queue_.front();
      queue_.pop_front();
      busy_ = true;
    }
    process(kf);
    {
      std::lock_guard lock(queueMutex_);
      busy_ = false;
    }
    idleCv_.notify_all();
  }
  std::lock_guard lock(queueMutex_);
  busy_ = false;
  idleCv_.notify_all();
}

void LoopClosing::process(KeyFrame* kf) {
  const auto t0 = std::chrono::steady_clock::now();
  Loop loop;
  bool found = false, merge = false;
  std::size_t consistentCount = 0;
  {
    std::shared_lock lock(map_.mutex());
    // a keyframe of a map that was reset or archived after it was queued
    if (kf->bad || !map_.isActive(kf)) return;
    std::vector<KeyFrame*> consistent;
    if (detect(kf, consistent, lock)) {
      consistentCount = consistent.size();
      found = computeSim3(kf, consistent, loop, /*merging=*/false, lock);
    }
    if (!found && detectMerge(kf, consistent, lock)) {
      consistentCount += consistent.size();
      found = merge = computeSim3(kf, consistent, loop, /*merging=*/true, lock);
    }
  }
  {
    std::lock_guard lock(statsMutex_);
    stats_.keyFramesChecked++;
    stats_.candidates += consistentCount;
    if (consistentCount > 0 && !found) stats_.sim3Rejected++;
    stats_.detectMs += msSince(t0);
  }
  if (found) correct(kf, loop, merge);
}

bool LoopClosing::detect(KeyFrame* kf, std::vector<KeyFrame*>& consistent, const MapReadLock&) {
  consistent.clear();
  if (!map_.vocabulary() || kf->bow.empty()) return false;
  // ORB-SLAM2: no detection in a young map or right after a loop (the keyframe still joins the
  // place index, which Map::createKeyFrame did)
  if (map_.numKeyFrames() < static_cast<std::size_t>(options_.minKeyFrames) ||
      kf->id < lastLoopKeyFrameId_ + static_cast<std::uint64_t>(options_.keyFramesAfterLoop))
    return false;
  // the lowest score among the covisible keyframes: a loop must look at least as similar
  const std::vector<KeyFrame*> candidates =
      loopCandidatesOf(map_, *kf, lowestCovisibleScore(*kf), {}, options_.maxCandidateTurnDeg);
  return consistentCandidates(candidates, groups_, consistent);
}

bool LoopClosing::detectMerge(KeyFrame* kf, std::vector<KeyFrame*>& consistent, const MapReadLock&) {
  consistent.clear();
  if (!options_.mergeArchivedMaps || !map_.vocabulary() || kf->bow.empty() || map_.archivedKeyFrames() == 0)
    return false;
  // a young map merges as soon as its keyframes agree (the consistency rule): no minKeyFrames wait
  const std::vector<KeyFrame*> candidates = mergeCandidatesOf(map_, *kf, lowestCovisibleScore(*kf));
  return consistentCandidates(candidates, mergeGroups_, consistent);
}

bool LoopClosing::consistentCandidates(const std::vector<KeyFrame*>& candidates,
                                       std::vector<ConsistentGroup>& groups,
                                       std::vector<KeyFrame*>& consistent) const {
  consistent.clear();
  if (candidates.empty()) {
    groups.clear();
    return false;
  }
  // a candidate counts once its covisibility group has shared a keyframe with a group of the
  // keyframe before, `consistency` times in a row
  std::vector<ConsistentGroup> next;
  std::vector<char> prevTaken(groups.size(), 0);
  for (KeyFrame* cand : candidates) {
    std::set<KeyFrame*, ById> group{cand};
    for (const auto& [n, w] : cand->connections)
      if (!n->bad) group.insert(n);
    bool enough = false, consistentForSome = false;
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const auto& prev = groups[g].group;
      const bool shares =
          std::any_of(group.begin(), group.end(), [&](KeyFrame* k) { return prev.count(k) > 0; });
      if (!shares) continue;
      consistentForSome = true;
      const int c = groups[g].consistency + 1;
      if (!prevTaken[g]) {
        next.push_back({group, c});
        prevTaken[g] = 1;
      }
      if (c >= options_.consistency && !enough) {
        consistent.push_back(cand);
        enough = true;
      }
    }
    if (!consistentForSome) next.push_back({group, 0});
  }
  groups = std::move(next);
  return !consistent.empty();
}

bool LoopClosing::computeSim3(KeyFrame* kf, const std::vector<KeyFrame*>& candidates, Loop& loop,
                              bool merging, const MapReadLock&) {
  const PinholeCamera& cam = kf->rig->camera;
  BowMatchOptions bo;
  bo.nnRatio = options_.bowRatio;
  const std::vector<uint8_t> usable1 = kf->goodPointMask();
  const std::vector<float> angles1 = keypointAngles(kf->keysUn);
  for (KeyFrame* cand : candidates) {
    if (cand->bad) continue;
    const std::vector<uint8_t> usable2 = cand->goodPointMask();
    const std::vector<float> angles2 = keypointAngles(cand->keysUn);
    std::vector<int> byWord;
    if (matchByWords(kf->bowFeatures, kf->descriptors, angles1, usable1, cand->bowFeatures, cand->descriptors,
                     angles2, bo, byWord, usable2) < options_.minBowMatches)
      continue;
    std::vector<Sim3Correspondence> corr;
    std::vector<std::pair<int, int>> index;  // (keyframe keypoint, candidate keypoint) per correspondence
    for (int i = 0; i < kf->size(); ++i) {
      const int j = byWord[i];
      if (j < 0 || kf->points[i] == cand->points[j]) continue;
      corr.push_back(correspondence(*kf, i, *cand, j));
      index.emplace_back(i, j);
    }
    if (static_cast<int>(corr.size()) < options_.minBowMatches) continue;
    Sim3RansacOptions ro;
    ro.minInliers = options_.ransacMinInliers;
    ro.maxIterations = options_.ransacIterations;
    ro.fixScale = rgbd_;
    ro.seed = options_.seed * 1000003ull + kf->id * 31ull + cand->id;
    const Sim3RansacResult ransac = estimateSim3Ransac(corr, cam, ro);
    if (!ransac.found) continue;
    Similarity S12 = ransac.S12;
    // keep the RANSAC inliers, then more matches of the candidate's points through S12
    std::vector<Sim3Correspondence> kept;
    std::vector<std::pair<int, int>> keptIndex;
    std::vector<char> taken1(kf->size(), 0), taken2(cand->size(), 0);
    for (std::size_t k = 0; k < corr.size(); ++k)
      if (ransac.inlier[k]) {
        kept.push_back(corr[k]);
        keptIndex.push_back(index[k]);
        taken1[index[k].first] = taken2[index[k].second] = 1;
      }
    const ScaleInfo& sc = *kf->scale;
    std::vector<int> near;
    for (int j = 0; j < cand->size(); ++j) {
      MapPoint* mp2 = cand->points[j];
      if (!good(mp2) || taken2[j]) continue;
      const Eigen::Vector3d p1 = S12 * (cand->T_cw * mp2->position);
      if (p1.z() <= 0) continue;
      const Eigen::Vector2d uv = cam.project(p1);
      if (!inBounds(kf->rig->bounds, uv.x(), uv.y())) continue;
      const float dist = static_cast<float>(p1.norm() / S12.scale);  // in the candidate's units
      if (!mp2->inScaleRange(dist)) continue;
      const int level = sc.predictLevel(mp2->maxDistance, dist);
      kf->grid.featuresInArea(static_cast<float>(uv.x()), static_cast<float>(uv.y()),
                              options_.sim3SearchRadius * sc.scale[level], std::max(0, level - 1), level, near);
      int bestDist = 256, bestIdx = -1;
      for (int i : near) {
        if (taken1[i] || !good(kf->points[i]) || kf->points[i] == mp2) continue;
        const int d = descriptorDistance(mp2->descriptor, 0, kf->descriptors, i);
        if (d < bestDist) {
          bestDist = d;
          bestIdx = i;
        }
      }
      if (bestIdx < 0 || bestDist > OrbMatcher::TH_LOW) continue;
      taken1[bestIdx] = taken2[j] = 1;
      kept.push_back(correspondence(*kf, bestIdx, *cand, j));
      keptIndex.emplace_back(bestIdx, j);
    }
    std::vector<char> inlier(kept.size(), 1);
    Sim3OptimizeOptions so;
    so.fixScale = rgbd_;
    const int inliers = optimizeSim3(S12, kept, inlier, cam, so);
    if (inliers < options_.minOptimizedInliers) continue;

    // the candidate's neighbourhood, projected into the keyframe through the loop's pose
    loop = Loop{};
    loop.loopKF = cand;
    loop.Scw = S12 * Similarity(cand->T_cw);
    if (!merging && rotationAngle(loop.Scw.R * kf->T_cw.R.transpose()) * 180.0 / M_PI > options_.maxCorrectionDeg) {
      std::lock_guard lock(statsMutex_);
      stats_.implausibleRejected++;
      continue;  // the same appearance in another place
    }
    std::set<MapPoint*, ById> seen;
    std::vector<KeyFrame*> neighbourhood{cand};
    for (KeyFrame* n : cand->ordered)
      if (!n->bad) neighbourhood.push_back(n);
    for (KeyFrame* n : neighbourhood)
      for (MapPoint* mp : n->points)
        if (good(mp) && seen.insert(mp).second) loop.loopPoints.push_back(mp);
    loop.matched.assign(kf->size(), nullptr);
    for (std::size_t k = 0; k < kept.size(); ++k)
      if (inlier[k]) loop.matched[keptIndex[k].first] = cand->points[keptIndex[k].second];
    searchByProjection(*kf, loop.Scw, loop.loopPoints, loop.matched, options_.loopSearchRadius);
    loop.matches = static_cast<int>(std::count_if(loop.matched.begin(), loop.matched.end(), good));
    // ORB-SLAM2: the first candidate through the geometry decides
    return loop.matches >= options_.minLoopMatches;
  }
  return false;
}

void LoopClosing::correct(KeyFrame* kf, Loop& loop, bool merge) {
  const auto t0 = std::chrono::steady_clock::now();
  // an older global bundle adjustment is obsolete (stopped before the gate closes: it needs it)
  gbaAbort_ = true;
  if (gbaThread_.joinable()) gbaThread_.join();
  gbaAbort_ = false;

  LoopRecord record;
  {
    ClosedGate closed(gate_);  // tracking between two frames
    mapper_.runUntilIdle();    // and local mapping done with what it had (nothing new can come)
    MapWriteLock lock(map_.mutex());
    if (kf->bad || loop.loopKF->bad || !map_.isActive(kf)) return;
    if (merge) {
      // the archived map moves into the active world through the loop: loop.Scw is kf's pose in
      // the archived world, so W takes archived coordinates to where kf's own map has them; after
      // it the loop's pose of kf is kf's pose, and the junction is corrected as a loop
      const int which = map_.archivedMapOf(loop.loopKF);
      if (which < 0) return;
      const Similarity W = Similarity(kf->T_cw).inverse() * loop.Scw;
      const std::size_t before = map_.numKeyFrames();
      map_.mergeArchived(which, W, loop.loopKF, kf);
      loop.Scw = loop.Scw * W.inverse();
      record.merge = true;
      record.mergedKeyFrames = map_.numKeyFrames() - before;
      mergeGroups_.clear();
    } else if (!map_.isActive(loop.loopKF)) {
      return;
    }

    kf->updateConnections();
    std::vector<KeyFrame*> connected{kf};
    for (KeyFrame* n : kf->ordered)
      if (!n->bad) connected.push_back(n);
    // the corrected Sim3 of each keyframe around kf (rigidly attached to kf), and its pose before
    std::map<KeyFrame*, Similarity, ById> corrected, original;
    const SE3 Twc = kf->T_cw.inverse();
    for (KeyFrame* k : connected) {
      original[k] = Similarity(k->T_cw);
      corrected[k] = k == kf ? loop.Scw : Similarity(k->T_cw * Twc) * loop.Scw;
    }
    // their points move with them (each by the first keyframe that sees it), then the poses
    std::map<MapPoint*, KeyFrame*, ById> correctedBy;
    for (KeyFrame* k : connected) {
      const Similarity move = corrected[k].inverse() * original[k];
      for (MapPoint* mp : k->points)
        if (good(mp) && correctedBy.emplace(mp, k).second) mp->position = move * mp->position;
    }
    for (KeyFrame* k : connected) k->T_cw = corrected[k].toSE3();
    for (const auto& [mp, k] : correctedBy) mp->updateNormalAndDepth();
    for (KeyFrame* k : connected) k->updateConnections();

    // the loop's points replace their duplicates in kf, then are fused into its neighbours
    for (int i = 0; i < kf->size(); ++i) {
      MapPoint* loopMP = loop.matched[i];
      if (!good(loopMP)) continue;
      MapPoint* cur = kf->points[i];
      if (good(cur)) {
        if (cur != loopMP) {
          cur->replaceWith(loopMP);
          map_.eraseMapPoint(cur);
        }
      } else if (!loopMP->isObservedBy(kf)) {
        loopMP->addObservation(kf, i);
        kf->addPoint(loopMP, i);
        loopMP->computeDistinctiveDescriptor();
      }
    }
    FuseOptions fo;
    fo.radius = options_.fuseRadius;
    fo.reprojectionCheck = false;
    fo.givenPointWins = true;
    for (KeyFrame* k : connected)
      if (!k->bad) fusePoints(map_, k, loop.loopPoints, fo, lock);

    // the links the fusion made across the loop
    std::set<KeyFrame*, ById> connectedSet(connected.begin(), connected.end());
    std::map<KeyFrame*, std::set<KeyFrame*, ById>, ById> loopLinks;
    for (KeyFrame* k : connected) {
      if (k->bad) continue;
      const std::set<KeyFrame*, ById> before(k->ordered.begin(), k->ordered.end());
      k->updateConnections();
      for (KeyFrame* n : k->ordered)
        if (!before.count(n) && !connectedSet.count(n)) loopLinks[k].insert(n);
    }

    // the essential graph: one Sim3 per keyframe, the loop keyframe fixed
    std::vector<KeyFrame*> kfs;
    for (KeyFrame* k : map_.keyFrames())
      if (!k->bad) kfs.push_back(k);
    std::map<KeyFrame*, int, ById> vertex;
    PoseGraph graph;
    for (KeyFrame* k : kfs) {
      vertex[k] = static_cast<int>(graph.S_iw.size());
      auto it = corrected.find(k);
      graph.S_iw.push_back(it != corrected.end() ? it->second : Similarity(k->T_cw));
      graph.fixed.push_back(k == loop.loopKF);
    }
    const std::vector<Similarity> initial = graph.S_iw;
    auto before = [&](KeyFrame* k) {
      auto it = original.find(k);
      return it != original.end() ? it->second : initial[vertex.at(k)];
    };
    std::set<std::pair<std::uint64_t, std::uint64_t>> inserted;
    auto edge = [&](KeyFrame* i, KeyFrame* j, const Similarity& S_ji) {
      graph.edges.push_back({vertex.at(i), vertex.at(j), S_ji});
      inserted.insert({std::min(i->id, j->id), std::max(i->id, j->id)});
    };
    const int minW = options_.essentialGraphMinWeight;
    for (const auto& [ki, links] : loopLinks)
      for (KeyFrame* kj : links) {
        if (!vertex.count(ki) || !vertex.count(kj)) continue;
        if ((ki != kf || kj != loop.loopKF) && ki->weight(kj) < minW) continue;
        edge(ki, kj, initial[vertex.at(kj)] * initial[vertex.at(ki)].inverse());
      }
    for (KeyFrame* k : kfs) {
      const Similarity Swi = before(k).inverse();
      auto has = [&](KeyFrame* o) { return inserted.count({std::min(k->id, o->id), std::max(k->id, o->id)}) > 0; };
      if (k->parent && vertex.count(k->parent) && !has(k->parent)) edge(k, k->parent, before(k->parent) * Swi);
      for (KeyFrame* l : k->loopEdges)
        if (l->id < k->id && vertex.count(l) && !has(l)) edge(k, l, before(l) * Swi);
      for (std::size_t c = 0; c < k->ordered.size() && k->orderedWeights[c] >= minW; ++c) {
        KeyFrame* n = k->ordered[c];
        if (n == k->parent || k->children.count(n) || n->id >= k->id || !vertex.count(n) || has(n)) continue;
        edge(k, n, before(n) * Swi);
      }
    }
    PoseGraphOptions po;
    po.iterations = options_.essentialGraphIterations;
    po.fixScale = rgbd_;
    optimizePoseGraph(graph, po);
    for (KeyFrame* k : kfs) k->T_cw = graph.S_iw[vertex.at(k)].toSE3();
    for (MapPoint* mp : map_.mapPoints()) {
      if (mp->bad) continue;
      auto it = correctedBy.find(mp);
      KeyFrame* r = it != correctedBy.end() ? it->second : mp->reference;
      if (!r || !vertex.count(r)) continue;
      const int v = vertex.at(r);
      mp->position = graph.S_iw[v].inverse() * (initial[v] * mp->position);
      mp->updateNormalAndDepth();
    }
    kf->loopEdges.insert(loop.loopKF);
    loop.loopKF->loopEdges.insert(kf);

    // what the keyframe's surroundings went through, for tracking's last frames
    const Similarity finalKF = graph.S_iw[vertex.at(kf)];
    map_.addCorrection(finalKF.inverse() * original[kf]);
    record.keyFrameId = kf->id;
    record.loopKeyFrameId = loop.loopKF->id;
    record.timestamp = kf->timestamp;
    record.loopTimestamp = loop.loopKF->timestamp;
    record.matches = loop.matches;
    record.correctionMetres = (finalKF.inverse().t - original[kf].inverse().t).norm();
    record.correctionDeg = rotationAngle(finalKF.R * original[kf].R.transpose()) * 180.0 / M_PI;
    record.scale = loop.Scw.scale;
    lastLoopKeyFrameId_ = kf->id;
    groups_.clear();
  }
  const std::uint64_t index = ++loopsClosed_;
  {
    std::lock_guard lock(statsMutex_);
    stats_.loops.push_back(record);
    stats_.correctMs += msSince(t0);
  }
  startGlobalBundleAdjustment(index);
}

void LoopClosing::startGlobalBundleAdjustment(std::uint64_t loopIndex) {
  if (!options_.globalBundleAdjustment) return;
  if (!threaded_) {
    globalBundleAdjustment(loopIndex);
    return;
  }
  gbaRunning_ = true;
  gbaThread_ = std::thread([this, loopIndex] {
    globalBundleAdjustment(loopIndex);
    {
      std::lock_guard lock(queueMutex_);
      gbaRunning_ = false;
    }
    idleCv_.notify_all();
  });
}

void LoopClosing::globalBundleAdjustment(std::uint64_t loopIndex) {
  const auto t0 = std::chrono::steady_clock::now();
  BundleProblem p;
  std::vector<KeyFrame*> kfs;
  std::vector<MapPoint*> pts;
  std::map<KeyFrame*, int, ById> kfIndex;
  const PinholeCamera* cam = nullptr;
  double bf = 0;
  KeyFrame* origin = nullptr;
  std::uint64_t epoch = 0;
  {
    std::shared_lock lock(map_.mutex());
    origin = map_.origin();
    epoch = map_.epoch();
    for (KeyFrame* k : map_.keyFrames()) {
      if (k->bad) continue;
      kfIndex[k] = static_cast<int>(kfs.size());
      kfs.push_back(k);
      p.poses.push_back(k->T_cw);
      p.poseFixed.push_back(k->origin);
    }
    for (MapPoint* mp : map_.mapPoints()) {
      if (mp->bad) continue;
      const int pi = static_cast<int>(pts.size());
      bool any = false;
      for (const auto& [k, idx] : mp->observations) {
        auto it = kfIndex.find(k);
        if (it == kfIndex.end()) continue;
        const cv::KeyPoint& kp = k->keysUn[idx];
        // an observation the correction left far off (a wrong match, or one that the Sim3 of a
        // loop's two sides cannot both explain) would dominate the solve with a meaningless
        // linearization: left out (not removed; local mapping's BA judges it later)
        const Eigen::Vector3d Xc = k->T_cw * mp->position;
        if (!(Xc.z() > 0)) continue;
        const double chi2 = (k->rig->camera.project(Xc) - Eigen::Vector2d(kp.pt.x, kp.pt.y)).squaredNorm() *
                            k->scale->invSigma2[kp.octave];
        if (!(chi2 <= options_.globalBundleMaxChi2)) continue;
        p.observations.push_back({it->second, pi, {kp.pt.x, kp.pt.y}, k->uRight[idx], k->scale->invSigma2[kp.octave]});
        any = true;
      }
      if (!any) continue;
      pts.push_back(mp);
      p.points.push_back(mp->position);
    }
    if (!kfs.empty()) {
      cam = &kfs.front()->rig->camera;
      bf = kfs.front()->rig->bf;
    }
  }
  auto aborted = [&] {
    std::lock_guard lock(statsMutex_);
    stats_.globalBundleAborted++;
  };
  if (!cam || !origin || p.observations.empty()) return;
  BundleOptions bo;
  bo.firstIterations = options_.globalBundleIterations;
  bo.secondPass = false;
  bo.abort = &gbaAbort_;
  const BundleResult res = bundleAdjust(p, *cam, bf, bo);
  if (res.aborted || gbaAbort_) return aborted();

  ClosedGate closed(gate_);
  if (gbaAbort_ || loopsClosed_ != loopIndex) return aborted();
  mapper_.runUntilIdle();
  MapWriteLock lock(map_.mutex());
  if (origin->bad || map_.epoch() != epoch) return aborted();  // the map was reset, archived or merged meanwhile
  // keyframes made while it ran follow their parents in the spanning tree (ORB-SLAM2)
  std::map<KeyFrame*, SE3, ById> newPose, oldPose;
  for (std::size_t k = 0; k < kfs.size(); ++k)
    if (!kfs[k]->bad) newPose[kfs[k]] = p.poses[k];
  std::vector<KeyFrame*> stack{origin};
  std::set<KeyFrame*, ById> visited{origin};
  while (!stack.empty()) {
    KeyFrame* k = stack.back();
    stack.pop_back();
    if (!newPose.count(k)) continue;
    const SE3 Twk = k->T_cw.inverse();
    for (KeyFrame* c : k->children) {
      if (c->bad || !visited.insert(c).second) continue;
      if (!newPose.count(c)) newPose[c] = (c->T_cw * Twk) * newPose[k];
      stack.push_back(c);
    }
  }
  for (auto& [k, T] : newPose) {
    oldPose[k] = k->T_cw;
    k->T_cw = T;
  }
  std::set<MapPoint*, ById> optimized;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (!pts[i]->bad) {
      pts[i]->position = p.points[i];
      optimized.insert(pts[i]);
    }
  for (MapPoint* mp : map_.mapPoints()) {
    if (mp->bad) continue;
    if (!optimized.count(mp)) {
      KeyFrame* r = mp->reference;
      auto it = oldPose.find(r);
      if (!r || it == oldPose.end()) continue;
      mp->position = newPose[r].inverse() * (it->second * mp->position);
    }
    mp->updateNormalAndDepth();
  }
  // the correction where tracking is: at the newest keyframe
  KeyFrame* newest = nullptr;
  for (const auto& [k, T] : newPose)
    if (!newest || k->id > newest->id) newest = k;
  if (newest) map_.addCorrection(Similarity(newPose[newest].inverse() * oldPose[newest]));
  std::lock_guard slock(statsMutex_);
  stats_.globalBundleAdjustments++;
  stats_.globalBundleMs += msSince(t0);
}

}  // namespace interpslam
