#include <gtest/gtest.h>

#include <algorithm>
#include <bitset>
#include <cmath>
#include <cstring>
#include <random>
#include <set>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "features/descriptor_distance.hpp"
#include "features/orb_extractor.hpp"
#include "features/orb_matcher.hpp"
#include "util/error.hpp"

using namespace interpslam;

namespace {

// A textured grey test image: random filled rectangles, circles and lines over a gradient, plus
// noise and a light blur. Fixed seed.
cv::Mat texturedImage(int w = 640, int h = 480, uint64_t seed = 7) {
  cv::RNG rng(seed);
  cv::Mat img(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at<uint8_t>(y, x) = static_cast<uint8_t>(60 + (x + y) * 100 / (w + h));
  for (int i = 0; i < 450; ++i) {
    const int shape = rng.uniform(0, 3);
    const cv::Scalar colour(rng.uniform(0, 256));
    const cv::Point c(rng.uniform(0, w), rng.uniform(0, h));
    if (shape == 0) {
      const cv::Point d(rng.uniform(4, 40), rng.uniform(4, 40));
      cv::rectangle(img, c - d, c + d, colour, cv::FILLED);
    } else if (shape == 1) {
      cv::circle(img, c, rng.uniform(3, 30), colour, cv::FILLED, cv::LINE_AA);
    } else {
      const cv::Point d(rng.uniform(-40, 40), rng.uniform(-40, 40));
      cv::line(img, c, c + d, colour, rng.uniform(1, 4), cv::LINE_AA);
    }
  }
  cv::Mat noise(h, w, CV_8UC1);
  rng.fill(noise, cv::RNG::NORMAL, 0, 4);
  cv::Mat noisy;
  cv::add(img, noise, noisy);
  cv::GaussianBlur(noisy, img, cv::Size(3, 3), 0.8);
  return img;
}

struct Extracted {
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
};

Extracted extractOurs(const cv::Mat& img, const OrbSettings& s = {}) {
  OrbExtractor ex(s);
  Extracted e;
  ex.extract(img, e.kps, e.desc);
  return e;
}

Extracted extractOpenCv(const cv::Mat& img, const OrbSettings& s = {}) {
  auto orb = cv::ORB::create(s.nFeatures, static_cast<float>(s.scaleFactor), s.nLevels, 31, 0, 2,
                             cv::ORB::HARRIS_SCORE, 31, s.iniThFAST);
  Extracted e;
  orb->detectAndCompute(img, cv::noArray(), e.kps, e.desc);
  return e;
}

struct MatchQuality {
  int matches = 0;
  int correct = 0;
};

// Matches a against b and counts matches whose positions agree with the map f (a -> b) within
// tol pixels (scaled by the level of the keypoint in a).
template <class F>
MatchQuality matchQuality(const Extracted& a, const Extracted& b, F f, float tol = 3.f,
                          bool checkOrientation = true) {
  BruteForceOptions opt;
  opt.maxDistance = OrbMatcher::TH_HIGH - 20;
  opt.nnRatio = 0.8f;
  opt.checkOrientation = checkOrientation;
  auto m = OrbMatcher::matchBruteForce(a.kps, a.desc, b.kps, b.desc, opt);
  MatchQuality q;
  q.matches = static_cast<int>(m.size());
  for (const auto& d : m) {
    const cv::Point2f p = f(a.kps[d.queryIdx].pt);
    const float s = std::pow(1.2f, static_cast<float>(a.kps[d.queryIdx].octave));
    if (cv::norm(p - b.kps[d.trainIdx].pt) <= tol * s) ++q.correct;
  }
  return q;
}

int bitwiseHamming(const uint8_t* a, const uint8_t* b) {
  int d = 0;
  for (int i = 0; i < 32; ++i)
    for (int k = 0; k < 8; ++k) d += ((a[i] >> k) & 1) != ((b[i] >> k) & 1);
  return d;
}

}  // namespace

TEST(OrbExtractor, ReturnsAboutNFeaturesSpreadOverTheImage) {
  const cv::Mat img = texturedImage();
  const Extracted e = extractOurs(img);
  ASSERT_EQ(e.desc.rows, static_cast<int>(e.kps.size()));
  EXPECT_EQ(e.desc.cols, 32);
  EXPECT_EQ(e.desc.type(), CV_8U);
  EXPECT_LE(e.kps.size(), 1000u);
  EXPECT_GE(e.kps.size(), 900u);

  int cells[4][4] = {};
  std::set<int> octaves;
  for (const auto& kp : e.kps) {
    ASSERT_GE(kp.pt.x, 0.f);
    ASSERT_GE(kp.pt.y, 0.f);
    ASSERT_LT(kp.pt.x, img.cols);
    ASSERT_LT(kp.pt.y, img.rows);
    ++cells[std::min(3, static_cast<int>(kp.pt.y * 4 / img.rows))][std::min(3, static_cast<int>(kp.pt.x * 4 / img.cols))];
    octaves.insert(kp.octave);
    EXPECT_GE(kp.angle, 0.f);
    EXPECT_LT(kp.angle, 360.f);
    EXPECT_NEAR(kp.size, 31.f * std::pow(1.2f, static_cast<float>(kp.octave)), 1e-3f);
  }
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) EXPECT_GT(cells[r][c], 10) << "cell " << r << "," << c;
  EXPECT_GE(octaves.size(), 7u);
}

TEST(OrbExtractor, ScalesAndFeaturesPerLevelFollowTheSettings) {
  OrbSettings s;
  s.nFeatures = 1000;
  s.nLevels = 8;
  s.scaleFactor = 1.2;
  OrbExtractor ex(s);
  ASSERT_EQ(ex.scaleFactors().size(), 8u);
  int sum = 0;
  for (int l = 0; l < 8; ++l) {
    const float sc = std::pow(1.2f, static_cast<float>(l));
    EXPECT_NEAR(ex.scaleFactors()[l], sc, 1e-4f * sc);
    EXPECT_NEAR(ex.inverseScaleFactors()[l], 1.f / sc, 1e-5f);
    EXPECT_NEAR(ex.levelSigma2()[l], sc * sc, 1e-4f * sc * sc);
    EXPECT_NEAR(ex.inverseLevelSigma2()[l], 1.f / (sc * sc), 1e-5f);
    sum += ex.featuresPerLevel()[l];
    if (l > 0 && l < 7) {
      const double ratio = static_cast<double>(ex.featuresPerLevel()[l]) / ex.featuresPerLevel()[l - 1];
      EXPECT_NEAR(ratio, 1 / 1.2, 0.02);
    }
  }
  EXPECT_EQ(sum, 1000);
  EXPECT_EQ(ex.featuresPerLevel()[0], 217);  // 1000 * (1 - 1/1.2) / (1 - 1.2^-8), rounded
}

TEST(OrbExtractor, IsDeterministic) {
  const cv::Mat img = texturedImage();
  OrbExtractor ex;
  Extracted a, b, c;
  ex.extract(img, a.kps, a.desc);
  ex.extract(img, b.kps, b.desc);  // buffers reused
  OrbExtractor other;
  other.extract(img, c.kps, c.desc);
  for (const Extracted* x : {&b, &c}) {
    ASSERT_EQ(a.kps.size(), x->kps.size());
    for (size_t i = 0; i < a.kps.size(); ++i) {
      EXPECT_EQ(a.kps[i].pt, x->kps[i].pt);
      EXPECT_EQ(a.kps[i].angle, x->kps[i].angle);
      EXPECT_EQ(a.kps[i].octave, x->kps[i].octave);
      EXPECT_EQ(a.kps[i].response, x->kps[i].response);
    }
    ASSERT_EQ(a.desc.size(), x->desc.size());
    EXPECT_EQ(0, std::memcmp(a.desc.data, x->desc.data, a.desc.total()));
  }
}

TEST(OrbExtractor, ColourInputGivesTheGreyResult) {
  const cv::Mat grey = texturedImage();
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  const Extracted a = extractOurs(grey), b = extractOurs(bgr);
  ASSERT_EQ(a.kps.size(), b.kps.size());
  EXPECT_EQ(0, std::memcmp(a.desc.data, b.desc.data, a.desc.total()));
}

TEST(OrbExtractor, PatternIsFixedAndInsideThePatch) {
  const auto& pat = orbPattern();
  uint64_t h = 1469598103934665603ull;  // FNV-1a over the pattern bytes
  for (const auto& p : pat) {
    EXPECT_LE(p.x1 * p.x1 + p.y1 * p.y1, 225);
    EXPECT_LE(p.x2 * p.x2 + p.y2 * p.y2, 225);
    EXPECT_FALSE(p.x1 == p.x2 && p.y1 == p.y2);
    for (int8_t v : {p.x1, p.y1, p.x2, p.y2}) {
      h ^= static_cast<uint8_t>(v);
      h *= 1099511628211ull;
    }
  }
  // Changing the pattern invalidates every trained vocabulary: this value must never change.
  EXPECT_EQ(h, 0x5bee825d6e1fa536ull) << "pattern hash 0x" << std::hex << h;
}

TEST(OrbExtractor, RotationBy90DegreesStillMatches) {
  const cv::Mat img = texturedImage();
  cv::Mat rot;
  cv::rotate(img, rot, cv::ROTATE_90_CLOCKWISE);  // (x, y) -> (h - 1 - y, x)
  const Extracted a = extractOurs(img), b = extractOurs(rot);
  const float h = static_cast<float>(img.rows);
  const auto q = matchQuality(a, b, [h](cv::Point2f p) { return cv::Point2f(h - 1 - p.y, p.x); });
  EXPECT_GE(q.correct, 300) << q.matches;
  EXPECT_GE(q.correct, 0.9 * q.matches);

  // The orientations differ by 90 degrees for the correct matches.
  BruteForceOptions opt;
  auto m = OrbMatcher::matchBruteForce(a.kps, a.desc, b.kps, b.desc, opt);
  int near90 = 0;
  for (const auto& d : m) {
    float diff = std::fmod(b.kps[d.trainIdx].angle - a.kps[d.queryIdx].angle + 720.f, 360.f);
    if (std::fabs(diff - 90.f) < 10.f) ++near90;
  }
  EXPECT_GE(near90, 0.9 * static_cast<double>(m.size()));
}

TEST(OrbExtractor, ScaledImageStillMatches) {
  const cv::Mat img = texturedImage();
  cv::Mat big;
  cv::resize(img, big, cv::Size(), 1.2, 1.2, cv::INTER_LINEAR);
  const Extracted a = extractOurs(img), b = extractOurs(big);
  const auto q = matchQuality(a, b, [](cv::Point2f p) { return (p + cv::Point2f(0.5f, 0.5f)) * 1.2f - cv::Point2f(0.5f, 0.5f); });
  EXPECT_GE(q.correct, 250) << q.matches;
  EXPECT_GE(q.correct, 0.9 * q.matches);
}

TEST(OrbExtractor, ComparableToOpenCvOrb) {
  const cv::Mat img = texturedImage();
  cv::Mat rot;
  cv::rotate(img, rot, cv::ROTATE_90_CLOCKWISE);
  const float h = static_cast<float>(img.rows);
  auto f = [h](cv::Point2f p) { return cv::Point2f(h - 1 - p.y, p.x); };
  const Extracted ours = extractOurs(img), oursRot = extractOurs(rot);
  const Extracted cvo = extractOpenCv(img), cvoRot = extractOpenCv(rot);
  const auto qo = matchQuality(ours, oursRot, f);
  const auto qc = matchQuality(cvo, cvoRot, f);
  // "Distinctive": keypoints whose best match in the rotated image is the right one.
  std::cout << "ours: " << ours.kps.size() << " keypoints, rotation matches " << qo.correct << "/" << qo.matches
            << "; cv::ORB: " << cvo.kps.size() << " keypoints, rotation matches " << qc.correct << "/"
            << qc.matches << "\n";
  EXPECT_GE(ours.kps.size(), 0.9 * static_cast<double>(cvo.kps.size()));
  EXPECT_GE(qo.correct, 0.7 * qc.correct);
}

TEST(OrbExtractor, BadInputThrows) {
  OrbExtractor ex;
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  EXPECT_THROW(ex.extract(cv::Mat(), kps, desc), Error);
  EXPECT_THROW(ex.extract(cv::Mat(100, 100, CV_32F, cv::Scalar(0)), kps, desc), Error);
  OrbSettings s;
  s.nFeatures = 0;
  EXPECT_THROW(OrbExtractor{s}, Error);
  s = {};
  s.scaleFactor = 1.0;
  EXPECT_THROW(OrbExtractor{s}, Error);
  s = {};
  s.nLevels = 0;
  EXPECT_THROW(OrbExtractor{s}, Error);
  // Too small for the border: no keypoints, no error.
  ex.extract(cv::Mat(30, 30, CV_8UC1, cv::Scalar(0)), kps, desc);
  EXPECT_TRUE(kps.empty());
  EXPECT_EQ(desc.rows, 0);
}

TEST(OrbExtractor, UndistortedKeypoints) {
  const cv::Mat img = texturedImage();
  OrbExtractor ex;
  PinholeCamera cam;
  OrbFeatures plain = ex.extract(img, cam);
  ASSERT_EQ(plain.keypoints.size(), plain.keypointsUn.size());
  for (size_t i = 0; i < plain.keypoints.size(); ++i) EXPECT_EQ(plain.keypoints[i].pt, plain.keypointsUn[i].pt);
  EXPECT_EQ(undistortedImageBounds(cam), cv::Rect2f(0, 0, 640, 480));

  cam.dist = {-0.2, 0.05, 0.001, -0.001, 0.0};
  OrbFeatures f = ex.extract(img, cam);
  std::vector<cv::Point2f> raw;
  for (const auto& kp : f.keypoints) raw.push_back(kp.pt);
  const auto un = cam.undistortPoints(raw);
  ASSERT_EQ(f.keypointsUn.size(), un.size());
  for (size_t i = 0; i < un.size(); ++i) {
    EXPECT_EQ(f.keypointsUn[i].pt, un[i]);
    EXPECT_EQ(f.keypointsUn[i].octave, f.keypoints[i].octave);
  }
  const cv::Rect2f b = undistortedImageBounds(cam);
  EXPECT_GT(b.width, 0.f);
  EXPECT_GT(b.height, 0.f);
}

TEST(DescriptorDistance, MatchesBitByBitReference) {
  std::mt19937 gen(3);
  std::uniform_int_distribution<int> byte(0, 255);
  cv::Mat a(50, 32, CV_8U), b(50, 32, CV_8U);
  for (int r = 0; r < 50; ++r)
    for (int c = 0; c < 32; ++c) {
      a.at<uint8_t>(r, c) = static_cast<uint8_t>(byte(gen));
      b.at<uint8_t>(r, c) = static_cast<uint8_t>(r < 5 ? a.at<uint8_t>(r, c) : byte(gen));
    }
  for (int r = 0; r < 50; ++r) {
    EXPECT_EQ(descriptorDistance(a, r, b, r), bitwiseHamming(a.ptr<uint8_t>(r), b.ptr<uint8_t>(r)));
    EXPECT_EQ(descriptorDistance(a.ptr<uint8_t>(r), a.ptr<uint8_t>(r)), 0);
  }
  cv::Mat zero(1, 32, CV_8U, cv::Scalar(0)), ones(1, 32, CV_8U, cv::Scalar(255));
  EXPECT_EQ(descriptorDistance(zero, 0, ones, 0), 256);
  EXPECT_EQ(descriptorDistance(a, 7, b, 7), static_cast<int>(cv::norm(a.row(7), b.row(7), cv::NORM_HAMMING)));
}

TEST(FeatureGrid, ReturnsExactlyTheKeypointsInTheWindow) {
  std::mt19937 gen(11);
  std::uniform_real_distribution<float> ux(-5.f, 645.f), uy(-5.f, 485.f), ur(0.f, 80.f);
  std::uniform_int_distribution<int> oct(0, 7);
  std::vector<cv::KeyPoint> kps(2000);
  for (auto& kp : kps) {
    kp.pt = {ux(gen), uy(gen)};
    kp.octave = oct(gen);
  }
  const FeatureGrid grid(kps, cv::Rect2f(0, 0, 640, 480));
  ASSERT_EQ(grid.size(), 2000);
  for (int t = 0; t < 300; ++t) {
    const float x = ux(gen), y = uy(gen), r = ur(gen);
    int minL = 0, maxL = -1;
    if (t % 3 == 1) {
      minL = oct(gen);
      maxL = minL + 1;
    } else if (t % 3 == 2) {
      minL = oct(gen);
    }
    std::vector<int> expected;
    for (int i = 0; i < static_cast<int>(kps.size()); ++i) {
      if (kps[i].octave < minL || (maxL >= 0 && kps[i].octave > maxL)) continue;
      if (std::fabs(kps[i].pt.x - x) <= r && std::fabs(kps[i].pt.y - y) <= r) expected.push_back(i);
    }
    EXPECT_EQ(grid.featuresInArea(x, y, r, minL, maxL), expected) << x << " " << y << " " << r;
  }
}

TEST(RotationHistogram, KeepsThreeLargestBinsAndDropsWeakOnes) {
  EXPECT_EQ(RotationHistogram::bin(0.f), 0);
  EXPECT_EQ(RotationHistogram::bin(5.9f), 0);
  EXPECT_EQ(RotationHistogram::bin(-5.9f), 0);
  EXPECT_EQ(RotationHistogram::bin(12.f), 1);
  EXPECT_EQ(RotationHistogram::bin(-12.f), 29);
  EXPECT_EQ(RotationHistogram::bin(360.f + 24.f), 2);

  RotationHistogram h;
  int id = 0;
  for (int i = 0; i < 100; ++i) h.add(90.f + 0.01f * i, 88.f, id++);  // bin 0: ids 0..99
  for (int i = 0; i < 30; ++i) h.add(10.f, 0.f, id++);                 // bin 1: ids 100..129
  for (int i = 0; i < 15; ++i) h.add(0.f, 10.f, id++);                 // bin 29: ids 130..144
  for (int i = 0; i < 5; ++i) h.add(180.f, 0.f, id++);                 // bin 15: ids 145..149
  const auto top = h.topBins();
  EXPECT_EQ(top, (std::array<int, 3>{0, 1, 29}));
  std::vector<int> expected{145, 146, 147, 148, 149};
  EXPECT_EQ(h.inconsistent(), expected);

  // Second and third bins under 0.1 x the first are dropped too.
  RotationHistogram g;
  for (int i = 0; i < 100; ++i) g.add(0.f, 0.f, i);
  for (int i = 0; i < 9; ++i) g.add(100.f, 0.f, 100 + i);
  for (int i = 0; i < 5; ++i) g.add(200.f, 0.f, 200 + i);
  EXPECT_EQ(g.topBins(), (std::array<int, 3>{0, -1, -1}));
  EXPECT_EQ(g.inconsistent().size(), 14u);
  RotationHistogram k;
  for (int i = 0; i < 100; ++i) k.add(0.f, 0.f, i);
  for (int i = 0; i < 20; ++i) k.add(100.f, 0.f, 100 + i);
  for (int i = 0; i < 5; ++i) k.add(200.f, 0.f, 200 + i);
  EXPECT_EQ(k.topBins()[2], -1);
  EXPECT_EQ(k.inconsistent().size(), 5u);
}

namespace {

struct ShiftedPair {
  Extracted a, b;
  cv::Point2f shift;
};

ShiftedPair shiftedPair(float dx, float dy) {
  const cv::Mat img = texturedImage();
  cv::Mat shifted;
  const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::warpAffine(img, shifted, M, img.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  return {extractOurs(img), extractOurs(shifted), {dx, dy}};
}

}  // namespace

TEST(OrbMatcher, SearchByProjectionFindsShiftedPoints) {
  const ShiftedPair p = shiftedPair(7.f, -4.f);
  OrbExtractor ex;
  ProjectionQuery q;
  q.descriptors = p.a.desc;
  std::mt19937 gen(5);
  std::uniform_real_distribution<float> noise(-1.5f, 1.5f);
  for (const auto& kp : p.a.kps) {
    q.positions.push_back(kp.pt + p.shift + cv::Point2f(noise(gen), noise(gen)));
    q.octaves.push_back(kp.octave);
    q.angles.push_back(kp.angle);
  }
  const FeatureGrid grid(p.b.kps, cv::Rect2f(0, 0, 640, 480));
  ProjectionSearchOptions opt;
  opt.radius = 4.f;
  opt.levelsBelow = 1;
  opt.levelsAbove = 1;
  opt.checkOrientation = true;
  std::vector<int> matches;
  const int n = OrbMatcher::searchByProjection(q, grid, p.b.desc, ex.scaleFactors(), opt, matches);
  ASSERT_EQ(matches.size(), p.a.kps.size());
  int correct = 0, counted = 0;
  std::set<int> used;
  for (size_t i = 0; i < matches.size(); ++i) {
    if (matches[i] < 0) continue;
    ++counted;
    EXPECT_TRUE(used.insert(matches[i]).second) << "keypoint matched twice";
    const float tol = 2.f * ex.scaleFactors()[p.a.kps[i].octave];
    if (cv::norm(p.a.kps[i].pt + p.shift - p.b.kps[matches[i]].pt) <= tol) ++correct;
  }
  EXPECT_EQ(n, counted);
  // The quadtree picks the strongest keypoint per node, so a shift changes some of the picks: about
  // 60% of the keypoints repeat (ORB-SLAM2 trades this for the even spread).
  EXPECT_GE(n, 450);
  EXPECT_GE(correct, 0.95 * n);

  // Nothing to match where all keypoints are unavailable.
  std::vector<uint8_t> none(p.b.kps.size(), 0);
  EXPECT_EQ(OrbMatcher::searchByProjection(q, grid, p.b.desc, ex.scaleFactors(), opt, matches, none), 0);

  // Points predicted far away from their keypoints find nothing right.
  ProjectionQuery far = q;
  for (auto& pos : far.positions) pos += cv::Point2f(60.f, 0.f);
  OrbMatcher::searchByProjection(far, grid, p.b.desc, ex.scaleFactors(), opt, matches);
  int wrongButFound = 0;
  for (int m : matches) wrongButFound += m >= 0;
  EXPECT_LT(wrongButFound, n / 10);
}

TEST(OrbMatcher, RotationCheckDropsInconsistentMatches) {
  const ShiftedPair p = shiftedPair(3.f, 2.f);
  OrbExtractor ex;
  ProjectionQuery q;
  q.descriptors = p.a.desc;
  for (const auto& kp : p.a.kps) {
    q.positions.push_back(kp.pt + p.shift);
    q.octaves.push_back(kp.octave);
    q.angles.push_back(kp.angle);
  }
  // A tenth of the points claim orientations 30..330 degrees off, spread over the bins: the histogram
  // must drop (nearly) all of them.
  for (size_t i = 0; i < q.angles.size(); i += 10)
    q.angles[i] = std::fmod(q.angles[i] + 30.f + static_cast<float>((i * 37) % 300), 360.f);
  const FeatureGrid grid(p.b.kps, cv::Rect2f(0, 0, 640, 480));
  ProjectionSearchOptions opt;
  opt.radius = 3.f;
  std::vector<int> without, with;
  const int n0 = OrbMatcher::searchByProjection(q, grid, p.b.desc, ex.scaleFactors(), opt, without);
  opt.checkOrientation = true;
  const int n1 = OrbMatcher::searchByProjection(q, grid, p.b.desc, ex.scaleFactors(), opt, with);
  EXPECT_LT(n1, n0);
  int corruptedKept = 0, corruptedBefore = 0;
  for (size_t i = 0; i < q.angles.size(); i += 10) {
    corruptedBefore += without[i] >= 0;
    corruptedKept += with[i] >= 0;
  }
  EXPECT_GT(corruptedBefore, 20);
  EXPECT_LE(corruptedKept, 0.15 * corruptedBefore);
  // Every kept match is in one of the three kept bins.
  RotationHistogram hist;
  for (size_t i = 0; i < with.size(); ++i)
    if (with[i] >= 0) hist.add(q.angles[i], grid.angle(with[i]), static_cast<int>(i));
  EXPECT_TRUE(hist.inconsistent().empty());
  // Consistent matches survive.
  EXPECT_GE(n1, 0.8 * (n0 - corruptedBefore));
}

TEST(OrbMatcher, SearchForInitializationAndBruteForce) {
  const ShiftedPair p = shiftedPair(-9.f, 6.f);
  const FeatureGrid grid(p.b.kps, cv::Rect2f(0, 0, 640, 480));
  std::vector<cv::Point2f> prev;
  for (const auto& kp : p.a.kps) prev.push_back(kp.pt);
  std::vector<int> m12;
  const int n = OrbMatcher::searchForInitialization(p.a.kps, p.a.desc, grid, p.b.desc, prev, m12, 100.f);
  int correct = 0, level0 = 0;
  for (size_t i = 0; i < m12.size(); ++i) {
    level0 += p.a.kps[i].octave == 0;
    if (m12[i] < 0) continue;
    EXPECT_EQ(p.a.kps[i].octave, 0);
    EXPECT_EQ(prev[i], p.b.kps[m12[i]].pt);
    if (cv::norm(p.a.kps[i].pt + p.shift - p.b.kps[m12[i]].pt) <= 2.f) ++correct;
  }
  EXPECT_GE(n, 0.5 * level0);
  EXPECT_GE(correct, 0.95 * n);

  auto bf = OrbMatcher::matchBruteForce(p.a.kps, p.a.desc, p.b.kps, p.b.desc);
  int bfCorrect = 0;
  std::set<int> used;
  for (const auto& d : bf) {
    EXPECT_TRUE(used.insert(d.trainIdx).second);
    EXPECT_LE(d.distance, OrbMatcher::TH_LOW);
    if (cv::norm(p.a.kps[d.queryIdx].pt + p.shift - p.b.kps[d.trainIdx].pt) <= 3.f * std::pow(1.2f, p.a.kps[d.queryIdx].octave))
      ++bfCorrect;
  }
  EXPECT_GE(bf.size(), 400u);
  EXPECT_GE(bfCorrect, 0.97 * static_cast<double>(bf.size()));
}
