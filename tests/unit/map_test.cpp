// The map layer on hand-built keyframes: observations, covisibility weights and the spanning tree,
// setBad (re-parenting, culled points, the frozen T_cp), purgeBad and clear, archive and merge.
#include <gtest/gtest.h>

#include <algorithm>

#include "map_support.hpp"

using namespace interpslam;
using test::HandBuiltMap;

namespace {

SE3 shiftedBy(double x) { return SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-x, 0, 0)); }

bool contains(const std::vector<KeyFrame*>& v, const KeyFrame* kf) {
  return std::find(v.begin(), v.end(), kf) != v.end();
}

}  // namespace

TEST(Map, TheFirstKeyFrameIsTheOriginAndIdsCount) {
  HandBuiltMap h;
  KeyFrame* a = h.keyFrame();
  KeyFrame* b = h.keyFrame();
  EXPECT_EQ(h.map.origin(), a);
  EXPECT_TRUE(a->origin);
  EXPECT_FALSE(b->origin);
  EXPECT_EQ(a->id, 0u);
  EXPECT_EQ(b->id, 1u);
  EXPECT_EQ(h.map.keyFramesCreated(), 2u);
  EXPECT_EQ(h.map.numKeyFrames(), 2u);
  MapPoint* p = h.point({{a, 0}, {b, 0}});
  EXPECT_EQ(p->id, 0u);
  EXPECT_EQ(h.map.pointsCreated(), 1u);
  EXPECT_EQ(p->firstKeyFrameId, a->id);
}

TEST(Map, ObservationsCountTwiceWithDepth) {
  HandBuiltMap mono(false), rgbd(true);
  for (HandBuiltMap* h : {&mono, &rgbd}) {
    KeyFrame* a = h->keyFrame();
    KeyFrame* b = h->keyFrame();
    MapPoint* p = h->point({{a, 3}, {b, 4}});
    EXPECT_EQ(p->numObservations, h->rgbd ? 4 : 2);
    EXPECT_TRUE(p->isObservedBy(a));
    EXPECT_EQ(p->indexIn(b), 4);
    EXPECT_EQ(p->indexIn(h->keyFrame()), -1);
    EXPECT_EQ(a->points[3], p);
    EXPECT_EQ(a->trackedPoints(0), 1);
  }
}

TEST(Map, CovisibilityWeightsAreSharedPointsKeptFromFifteenOrTheStrongest) {
  HandBuiltMap h;
  KeyFrame* a = h.keyFrame(100, SE3());
  KeyFrame* b = h.keyFrame(100, shiftedBy(0.1));
  KeyFrame* c = h.keyFrame(100, shiftedBy(0.2));
  KeyFrame* d = h.keyFrame(100, shiftedBy(0.3));
  h.shared(a, 0, b, 0, 30);    // a-b: 30
  h.shared(b, 30, c, 0, 20);   // b-c: 20
  h.shared(a, 30, c, 20, 16);  // a-c: 16
  h.shared(c, 40, d, 0, 5);    // c-d: 5, d's only neighbour
  h.shared(a, 50, d, 10, 3);   // a-d: 3
  for (KeyFrame* kf : {a, b, c, d}) kf->updateConnections();

  EXPECT_EQ(a->weight(b), 30);
  EXPECT_EQ(b->weight(a), 30);
  EXPECT_EQ(b->weight(c), 20);
  EXPECT_EQ(c->weight(a), 16);
  EXPECT_EQ(a->weight(c), 16);
  // c's ordered neighbours: by weight, descending; the weak link to d is no connection of c's own
  // (below 15) but d keeps its strongest one, which c learns
  ASSERT_GE(c->ordered.size(), 2u);
  EXPECT_EQ(c->ordered[0], b);
  EXPECT_EQ(c->ordered[1], a);
  EXPECT_EQ(c->bestCovisibles(1), std::vector<KeyFrame*>{b});
  EXPECT_EQ(d->connections.size(), 1u);
  EXPECT_EQ(d->weight(c), 5);
  EXPECT_EQ(d->weight(a), 0);
  EXPECT_EQ(c->weight(d), 5);
  EXPECT_TRUE(std::is_sorted(a->orderedWeights.rbegin(), a->orderedWeights.rend()));

  // spanning tree: each keyframe's parent is its strongest neighbour on its first update; the
  // origin has none
  EXPECT_EQ(a->parent, nullptr);
  EXPECT_EQ(b->parent, a);
  EXPECT_EQ(c->parent, b);
  EXPECT_EQ(d->parent, c);
  EXPECT_TRUE(a->children.count(b));
  EXPECT_TRUE(b->children.count(c));
}

TEST(Map, SetBadReParentsTheChildrenAndForgetsTheKeyFrame) {
  HandBuiltMap h;
  KeyFrame* a = h.keyFrame(100, SE3());
  KeyFrame* b = h.keyFrame(100, shiftedBy(0.1));
  KeyFrame* c = h.keyFrame(100, shiftedBy(0.2));
  KeyFrame* d = h.keyFrame(100, shiftedBy(0.3));
  // tree a <- b <- {c, d}; among the candidates c sees a most (17), d then c (19) more than a (16)
  h.shared(a, 0, b, 0, 40);
  h.shared(b, 40, c, 0, 30);
  h.shared(b, 70, d, 0, 25);
  h.shared(a, 40, c, 30, 16);
  h.shared(c, 50, d, 30, 18);
  h.shared(a, 60, d, 50, 15);
  MapPoint* onlyB = h.point({{b, 99}});
  MapPoint* all = h.point({{a, 95}, {b, 95}, {c, 95}, {d, 95}});
  MapPoint* ab = a->points[0];
  for (KeyFrame* kf : {a, b, c, d}) kf->updateConnections();
  ASSERT_EQ(c->parent, b);
  ASSERT_EQ(d->parent, b);
  const SE3 T_cw = b->T_cw, T_parent = a->T_cw;

  b->setBad();
  EXPECT_TRUE(b->bad);
  EXPECT_TRUE(b->culled);  // it had a parent: the trajectory follows T_cp
  EXPECT_TRUE(b->T_cp.t.isApprox((T_cw * T_parent.inverse()).t));
  // c goes to a (its only link among the candidates), then d to c (18 > 15)
  EXPECT_EQ(c->parent, a);
  EXPECT_EQ(d->parent, c);
  EXPECT_TRUE(a->children.count(c));
  EXPECT_FALSE(a->children.count(b));
  EXPECT_TRUE(c->children.count(d));
  EXPECT_TRUE(b->children.empty());
  // no neighbour keeps a connection to it, and its points forget it
  for (KeyFrame* kf : {a, c, d}) EXPECT_EQ(kf->weight(b), 0) << kf->id;
  EXPECT_TRUE(b->connections.empty());
  for (MapPoint* mp : b->points) EXPECT_EQ(mp, nullptr);
  EXPECT_FALSE(all->isObservedBy(b));
  EXPECT_FALSE(all->bad);  // still seen by a, c and d
  EXPECT_EQ(all->numObservations, 3);
  EXPECT_TRUE(onlyB->bad);  // left with no observation
  EXPECT_TRUE(ab->bad);     // left with one observation: culled (2 or fewer)
  EXPECT_EQ(a->points[0], nullptr);

  // the origin is never set bad
  a->setBad();
  EXPECT_FALSE(a->bad);
}

TEST(Map, PurgeBadDropsWhatTurnedBadAndClearForgetsEverything) {
  HandBuiltMap h;
  KeyFrame* a = h.keyFrame();
  KeyFrame* b = h.keyFrame(100, shiftedBy(0.1));
  KeyFrame* c = h.keyFrame(100, shiftedBy(0.2));
  h.shared(a, 0, b, 0, 20);
  h.shared(b, 20, c, 0, 20);
  h.shared(a, 20, c, 20, 20);
  for (KeyFrame* kf : {a, b, c}) kf->updateConnections();
  EXPECT_EQ(h.map.numMapPoints(), 60u);
  b->setBad();
  EXPECT_EQ(h.map.numKeyFrames(), 3u);  // flagged, still in the active set
  h.map.purgeBad();
  EXPECT_EQ(h.map.numKeyFrames(), 2u);
  EXPECT_FALSE(contains(h.map.keyFrames(), b));
  EXPECT_EQ(h.map.numMapPoints(), 20u);  // the a-b and b-c points were culled with b

  h.map.clear();
  EXPECT_EQ(h.map.numKeyFrames(), 0u);
  EXPECT_EQ(h.map.numMapPoints(), 0u);
  EXPECT_EQ(h.map.origin(), nullptr);
  EXPECT_TRUE(a->bad);
  EXPECT_TRUE(c->bad);
  // objects stay allocated and ids keep counting; the next keyframe is the new origin
  EXPECT_EQ(h.map.keyFramesCreated(), 3u);
  KeyFrame* e = h.keyFrame();
  EXPECT_EQ(e->id, 3u);
  EXPECT_EQ(h.map.origin(), e);
  EXPECT_TRUE(e->origin);
}

TEST(Map, AnArchivedMapLeavesTheActiveSetsAndMergesBackThroughASimilarity) {
  HandBuiltMap h;
  KeyFrame* a = h.keyFrame();
  KeyFrame* b = h.keyFrame(100, shiftedBy(0.1));
  KeyFrame* c = h.keyFrame(100, shiftedBy(0.2));
  h.shared(a, 0, b, 0, 20);
  h.shared(b, 20, c, 0, 20);
  for (KeyFrame* kf : {a, b, c}) kf->updateConnections();
  ASSERT_EQ(b->parent, a);
  ASSERT_EQ(c->parent, b);
  MapPoint* p = a->points[0];
  p->position = {0.3, -0.2, 2.0};
  const std::uint64_t epoch = h.map.epoch();

  h.map.archive();
  // gone from the active map, still good, in archived map 0; a new active map starts
  EXPECT_EQ(h.map.numKeyFrames(), 0u);
  EXPECT_EQ(h.map.numMapPoints(), 0u);
  EXPECT_EQ(h.map.origin(), nullptr);
  EXPECT_GT(h.map.epoch(), epoch);
  EXPECT_FALSE(a->bad || b->bad || c->bad || p->bad);
  EXPECT_FALSE(h.map.isActive(b));
  EXPECT_EQ(h.map.archivedMaps(), 1u);
  EXPECT_EQ(h.map.archivedMapOf(c), 0);
  KeyFrame* d = h.keyFrame(100, shiftedBy(5.0));
  KeyFrame* e = h.keyFrame(100, shiftedBy(5.1));
  EXPECT_EQ(h.map.origin(), d);
  EXPECT_TRUE(d->origin);
  EXPECT_EQ(h.map.archivedMapOf(d), -1);
  e->parent = d;
  d->children.insert(e);

  // merged back through W (archived world -> active world), re-rooted at c, hung from e
  const Similarity W(2.0, expSO3({0.0, 0.3, 0.1}), {1.0, 2.0, 3.0});
  const Eigen::Vector3d centreB = b->cameraCenter(), pointP = p->position;
  const Eigen::Matrix3d Rb = b->T_cw.R;
  const Eigen::Vector3d pInA = a->T_cw * p->position;
  h.map.mergeArchived(0, W, c, e);
  EXPECT_EQ(h.map.numKeyFrames(), 5u);
  EXPECT_EQ(h.map.numMapPoints(), 40u);
  EXPECT_TRUE(h.map.isActive(a));
  EXPECT_EQ(h.map.archivedMapOf(a), -1);
  EXPECT_EQ(h.map.origin(), d);  // the active map's origin stays the fixed one
  EXPECT_FALSE(a->origin);
  // points move by W, camera centres too, orientations turn by W's rotation (scale leaves them)
  EXPECT_LT((p->position - W * pointP).norm(), 1e-12);
  EXPECT_LT((b->cameraCenter() - W * centreB).norm(), 1e-12);
  EXPECT_LT((b->T_cw.R - Rb * W.R.transpose()).norm(), 1e-12);
  // the point still projects where it did in a (a similarity moves the scene and the cameras alike)
  const Eigen::Vector3d inA = a->T_cw * p->position;
  EXPECT_LT((inA.head<2>() / inA.z() - pInA.head<2>() / pInA.z()).norm(), 1e-12);
  // the tree: e <- c <- b <- a (the path from c up to the old root reversed)
  EXPECT_EQ(c->parent, e);
  EXPECT_TRUE(e->children.count(c));
  EXPECT_EQ(b->parent, c);
  EXPECT_TRUE(c->children.count(b));
  EXPECT_EQ(a->parent, b);
  EXPECT_TRUE(b->children.count(a));
  EXPECT_FALSE(a->children.count(b));
  EXPECT_FALSE(b->children.count(c));
}

TEST(Map, ReplacingAPointMovesItsObservations) {
  HandBuiltMap h;
  KeyFrame* a = h.keyFrame();
  KeyFrame* b = h.keyFrame(100, shiftedBy(0.1));
  KeyFrame* c = h.keyFrame(100, shiftedBy(0.2));
  MapPoint* p = h.point({{a, 0}, {b, 0}});
  MapPoint* q = h.point({{c, 5}});
  p->replaceWith(q);
  EXPECT_TRUE(p->bad);
  EXPECT_EQ(p->resolve(), q);
  EXPECT_TRUE(q->isObservedBy(a));
  EXPECT_TRUE(q->isObservedBy(b));
  EXPECT_EQ(a->points[0], q);
  EXPECT_EQ(q->numObservations, 3);
}

TEST(Map, CorrectionsComposeInOrderFromAGivenCount) {
  Map map;
  EXPECT_EQ(map.corrections(), 0u);
  const Similarity a(2.0, expSO3({0, 0.3, 0}), {1, 0, 0}), b(0.5, expSO3({0.1, 0, 0}), {0, 2, 0});
  map.addCorrection(a);
  map.addCorrection(b);
  EXPECT_EQ(map.corrections(), 2u);
  const Eigen::Vector3d p(0.3, -0.2, 1.5);
  EXPECT_LT((map.correctionSince(0) * p - b * (a * p)).norm(), 1e-12);
  EXPECT_LT((map.correctionSince(1) * p - b * p).norm(), 1e-12);
  EXPECT_LT((map.correctionSince(2) * p - p).norm(), 1e-12);
}
