#include "vocabulary/bow_matcher.hpp"

#include <gtest/gtest.h>

#include <random>

#include "util/error.hpp"

using namespace interpslam;

namespace {

cv::Mat randomDescriptors(int n, std::mt19937& rng) {
  cv::Mat d(n, 32, CV_8U);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < 32; ++c) d.at<uint8_t>(r, c) = static_cast<uint8_t>(rng() & 0xff);
  return d;
}

// flips `bits` distinct bits of row r
void flipBits(cv::Mat& d, int r, int bits) {
  for (int b = 0; b < bits; ++b) d.at<uint8_t>(r, b / 8) ^= static_cast<uint8_t>(1u << (b % 8));
}

}  // namespace

TEST(BowMatcher, MatchesCloseFeaturesUnderTheSameNodeOnly) {
  std::mt19937 rng(3);
  cv::Mat A = randomDescriptors(3, rng);
  cv::Mat B = A.clone();
  flipBits(B, 0, 10);
  flipBits(B, 1, 12);
  // B's row 2 is identical to A's row 2, but under another node: never compared
  FeatureVector fa{{7, {0, 1}}, {9, {2}}}, fb{{7, {1, 0}}, {11, {2}}};
  std::vector<int> m;
  EXPECT_EQ(matchByWords(fa, A, {}, {}, fb, B, {}, BowMatchOptions{}, m), 2);
  EXPECT_EQ(m, (std::vector<int>{0, 1, -1}));
}

TEST(BowMatcher, DistanceRatioUsableAndOneToOne) {
  std::mt19937 rng(5);
  cv::Mat A = randomDescriptors(4, rng);
  cv::Mat B(5, 32, CV_8U);
  A.row(0).copyTo(B.row(0));
  flipBits(B, 0, 60);  // too far: 60 > 50
  A.row(1).copyTo(B.row(1));
  flipBits(B, 1, 20);
  A.row(1).copyTo(B.row(2));
  flipBits(B, 2, 22);  // as close as row 1: the ratio test rejects feature 1
  A.row(2).copyTo(B.row(3));
  flipBits(B, 3, 5);
  A.row(2).copyTo(B.row(4));
  flipBits(B, 4, 40);  // far enough behind: feature 2 -> 3
  const FeatureVector fa{{1, {0, 1, 2, 3}}}, fb{{1, {0, 1, 2, 3, 4}}};
  std::vector<int> m;
  EXPECT_EQ(matchByWords(fa, A, {}, {}, fb, B, {}, BowMatchOptions{}, m), 1);
  EXPECT_EQ(m[0], -1);
  EXPECT_EQ(m[1], -1);
  EXPECT_EQ(m[2], 3);

  // not usable: feature 2 is not matched
  const std::vector<uint8_t> usable{1, 1, 0, 1};
  EXPECT_EQ(matchByWords(fa, A, {}, usable, fb, B, {}, BowMatchOptions{}, m), 0);
  EXPECT_EQ(m[2], -1);

  // two identical features of A: the first takes B's feature, the second gets the next closest
  cv::Mat A2(2, 32, CV_8U);
  A.row(2).copyTo(A2.row(0));
  A.row(2).copyTo(A2.row(1));
  BowMatchOptions loose;
  loose.nnRatio = 1.0f;
  EXPECT_EQ(matchByWords(FeatureVector{{1, {0, 1}}}, A2, {}, {}, fb, B, {}, loose, m), 2);
  EXPECT_EQ(m, (std::vector<int>{3, 4}));
}

TEST(BowMatcher, RotationCheckDropsInconsistentAngles) {
  std::mt19937 rng(9);
  const int n = 12;
  cv::Mat A = randomDescriptors(n, rng);
  cv::Mat B = A.clone();
  std::vector<float> angA(n), angB(n);
  std::vector<unsigned> ids(n);
  for (int i = 0; i < n; ++i) {
    ids[i] = static_cast<unsigned>(i);
    angA[i] = 10.f * static_cast<float>(i);
    angB[i] = angA[i] + 30.f;  // the image turned by 30 degrees
  }
  angB[4] += 150.f;  // one match disagrees
  const FeatureVector fa{{2, ids}}, fb{{2, ids}};
  std::vector<int> m;
  EXPECT_EQ(matchByWords(fa, A, angA, {}, fb, B, angB, BowMatchOptions{}, m), n - 1);
  EXPECT_EQ(m[4], -1);
  BowMatchOptions noCheck;
  noCheck.checkOrientation = false;
  EXPECT_EQ(matchByWords(fa, A, angA, {}, fb, B, angB, noCheck, m), n);
}

TEST(BowMatcher, RejectsIndicesOutsideTheDescriptors) {
  std::mt19937 rng(1);
  cv::Mat A = randomDescriptors(2, rng);
  std::vector<int> m;
  EXPECT_THROW(matchByWords(FeatureVector{{1, {5}}}, A, {}, {}, FeatureVector{{1, {0}}}, A, {}, {}, m), Error);
  cv::Mat wrong(2, 16, CV_8U, cv::Scalar(0));
  EXPECT_THROW(matchByWords(FeatureVector{}, wrong, {}, {}, FeatureVector{}, A, {}, {}, m), Error);
}
