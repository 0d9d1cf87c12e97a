// The map's place index (Map::setVocabulary, placeIndex) and ORB-SLAM2's relocalization candidate
// rule (slam/place_recognition) on hand-built keyframes: each "place" is a set of descriptors from
// its own clusters, so the expected answer is known.
#include <gtest/gtest.h>

#include <random>

#include "map/map.hpp"
#include "slam/place_recognition.hpp"
#include "vocabulary/vocabulary.hpp"

using namespace interpslam;

namespace {

constexpr int kPlaces = 4, kPerPlace = 60;

// Cluster centres: kPlaces x 3 random descriptors; a place's features are noisy copies of its own.
struct Places {
  std::vector<cv::Mat> centres;
  std::mt19937 rng{11};
  Places() {
    for (int c = 0; c < kPlaces * 3; ++c) {
      cv::Mat d(1, 32, CV_8U);
      for (int b = 0; b < 32; ++b) d.at<uint8_t>(0, b) = static_cast<uint8_t>(rng() & 0xff);
      centres.push_back(d);
    }
  }
  cv::Mat descriptors(int place) {
    cv::Mat out(kPerPlace, 32, CV_8U);
    for (int i = 0; i < kPerPlace; ++i) {
      centres[place * 3 + i % 3].copyTo(out.row(i));
      for (int f = 0; f < 6; ++f) out.at<uint8_t>(i, rng() % 32) ^= static_cast<uint8_t>(1u << (rng() % 8));
    }
    return out;
  }
};

struct Fixture {
  ScaleInfo scale;
  CameraRig rig;
  Fixture() {
    scale.scale = scale.invScale = scale.sigma2 = scale.invSigma2 = std::vector<float>(8, 1.f);
    rig.camera.fx = rig.camera.fy = 500;
    rig.camera.cx = 160;
    rig.camera.cy = 120;
    rig.camera.width = 320;
    rig.camera.height = 240;
    rig.bounds = cv::Rect2f(0, 0, 320, 240);
  }
  Frame frame(std::uint64_t id, const cv::Mat& descriptors) {
    OrbFeatures f;
    for (int i = 0; i < descriptors.rows; ++i) {
      cv::KeyPoint k(static_cast<float>(5 * (i % 60)), static_cast<float>(4 * (i / 60) + 10), 31.f, 0.f, 0.f, 0);
      f.keypoints.push_back(k);
    }
    f.keypointsUn = f.keypoints;
    f.descriptors = descriptors;
    return Frame(id, static_cast<double>(id), false, f, cv::Mat(), &scale, &rig);
  }
};

std::shared_ptr<const Vocabulary> vocabularyOf(Places& p) {
  std::vector<cv::Mat> training;
  for (int r = 0; r < 3; ++r)
    for (int pl = 0; pl < kPlaces; ++pl) training.push_back(p.descriptors(pl));
  return std::make_shared<const Vocabulary>(Vocabulary::train(training, 4, 3, 1));
}

}  // namespace

TEST(PlaceIndex, KeyFramesJoinAndLeaveWithTheMap) {
  Places places;
  Fixture fx;
  Map map;
  map.setVocabulary(vocabularyOf(places));
  std::vector<KeyFrame*> kfs;
  for (int pl = 0; pl < kPlaces; ++pl) kfs.push_back(map.createKeyFrame(fx.frame(pl, places.descriptors(pl))));
  EXPECT_EQ(map.placeIndex().size(), static_cast<std::size_t>(kPlaces));
  for (KeyFrame* kf : kfs) {
    EXPECT_FALSE(kf->bow.empty());
    EXPECT_FALSE(kf->bowFeatures.empty());
    EXPECT_EQ(map.keyFrameById(kf->id), kf);
  }
  EXPECT_EQ(map.keyFrameById(99), nullptr);

  // a new view of place 2 finds the keyframe of place 2 first
  BowVector query;
  FeatureVector unused;
  map.vocabulary()->transform(places.descriptors(2), query, unused, KeyFrame::kBowLevelsUp);
  std::vector<KeyFrame*> c = relocalizationCandidatesOf(map, query);
  ASSERT_FALSE(c.empty());
  EXPECT_EQ(c.front(), kfs[2]);

  // culled (bad, then purged) and erased keyframes leave the index; candidates skip bad ones at once
  kfs[2]->bad = true;
  for (KeyFrame* k : relocalizationCandidatesOf(map, query)) EXPECT_NE(k, kfs[2]);
  map.purgeBad();
  EXPECT_EQ(map.placeIndex().size(), static_cast<std::size_t>(kPlaces - 1));
  EXPECT_FALSE(map.placeIndex().contains(kfs[2]->id));
  map.eraseKeyFrame(kfs[1]);
  EXPECT_FALSE(map.placeIndex().contains(kfs[1]->id));
  map.clear();
  EXPECT_EQ(map.placeIndex().size(), 0u);
  EXPECT_TRUE(relocalizationCandidatesOf(map, query).empty());
}

TEST(PlaceIndex, WithoutAVocabularyNothingIsIndexed) {
  Places places;
  Fixture fx;
  Map map;
  KeyFrame* kf = map.createKeyFrame(fx.frame(0, places.descriptors(0)));
  EXPECT_TRUE(kf->bow.empty());
  EXPECT_EQ(map.placeIndex().size(), 0u);
  BowVector any{{0, 1.0}};
  EXPECT_TRUE(relocalizationCandidatesOf(map, any).empty());
}

TEST(PlaceIndex, LoopCandidatesAreNeitherTheKeyFrameNorItsCovisiblesAndScoreAtLeastTheMinimum) {
  Places places;
  Fixture fx;
  Map map;
  map.setVocabulary(vocabularyOf(places));
  // two keyframes of place 1 (an old view and the current one), one of every other place
  KeyFrame* old1 = map.createKeyFrame(fx.frame(0, places.descriptors(1)));
  KeyFrame* place0 = map.createKeyFrame(fx.frame(1, places.descriptors(0)));
  KeyFrame* place2 = map.createKeyFrame(fx.frame(2, places.descriptors(2)));
  KeyFrame* current = map.createKeyFrame(fx.frame(3, places.descriptors(1)));
  std::vector<KeyFrame*> c = loopCandidatesOf(map, *current, 0.0);
  ASSERT_FALSE(c.empty());
  EXPECT_EQ(c.front(), old1);
  for (KeyFrame* k : c) EXPECT_NE(k, current);
  // a covisible neighbour is never a loop candidate (it is the local map, not a loop)
  current->addConnection(old1, 40);
  for (KeyFrame* k : loopCandidatesOf(map, *current, 0.0)) EXPECT_NE(k, old1);
  current->eraseConnection(old1);
  // no keyframe scores above 1: nothing is a candidate
  EXPECT_TRUE(loopCandidatesOf(map, *current, 1.01).empty());
  // the old view of place 1 as seen heading the other way (the same facades in another place):
  // no candidate within a 60-degree turn, still one without the limit
  const SE3 facing = old1->T_cw;
  Eigen::Matrix3d half;
  half << -1, 0, 0, 0, 1, 0, 0, 0, -1;
  old1->T_cw = SE3(facing.R * half, facing.t);
  for (KeyFrame* k : loopCandidatesOf(map, *current, 0.0, {}, 60.0)) EXPECT_NE(k, old1);
  ASSERT_FALSE(loopCandidatesOf(map, *current, 0.0, {}, 180.0).empty());
  EXPECT_EQ(loopCandidatesOf(map, *current, 0.0, {}, 180.0).front(), old1);
  old1->T_cw = facing;
  EXPECT_EQ(loopCandidatesOf(map, *current, 0.0, {}, 60.0).front(), old1);
  (void)place0;
  (void)place2;
}

TEST(PlaceIndex, AnArchivedMapIsAMergeCandidateNotARelocalizationOne) {
  Places places;
  Fixture fx;
  Map map;
  map.setVocabulary(vocabularyOf(places));
  KeyFrame* old1 = map.createKeyFrame(fx.frame(0, places.descriptors(1)));
  KeyFrame* old2 = map.createKeyFrame(fx.frame(1, places.descriptors(2)));
  map.archive();
  EXPECT_EQ(map.placeIndex().size(), 0u);
  EXPECT_EQ(map.archiveIndex().size(), 2u);
  KeyFrame* current = map.createKeyFrame(fx.frame(2, places.descriptors(1)));
  KeyFrame* other = map.createKeyFrame(fx.frame(3, places.descriptors(3)));
  BowVector query;
  FeatureVector unused;
  map.vocabulary()->transform(places.descriptors(1), query, unused, KeyFrame::kBowLevelsUp);
  // tracking relocalizes in the active map only; loop closing finds the archived view of place 1
  for (KeyFrame* k : relocalizationCandidatesOf(map, query)) EXPECT_TRUE(map.isActive(k)) << k->id;
  std::vector<KeyFrame*> c = mergeCandidatesOf(map, *current, 0.0);
  ASSERT_FALSE(c.empty());
  EXPECT_EQ(c.front(), old1);
  for (KeyFrame* k : c) EXPECT_FALSE(map.isActive(k));
  EXPECT_TRUE(mergeCandidatesOf(map, *current, 1.01).empty());
  // merged back, the archive is empty and its keyframes are loop material like any other
  map.mergeArchived(0, Similarity(), old1, current);
  EXPECT_EQ(map.archiveIndex().size(), 0u);
  EXPECT_TRUE(mergeCandidatesOf(map, *current, 0.0).empty());
  EXPECT_EQ(map.placeIndex().size(), 4u);
  EXPECT_EQ(loopCandidatesOf(map, *current, 0.0).front(), old1);
  (void)old2;
  (void)other;
}
