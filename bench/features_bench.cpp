// ORB extraction and matching timings at 640x480 with 1000 features, on a synthetic textured
// image; cv::ORB on the same image for comparison.
#include <benchmark/benchmark.h>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "features/orb_extractor.hpp"
#include "features/orb_matcher.hpp"

using namespace interpslam;

namespace {

cv::Mat texturedImage(int w, int h, uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat img(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) img.at<uint8_t>(y, x) = static_cast<uint8_t>(60 + (x + y) * 100 / (w + h));
  for (int i = 0; i < 450; ++i) {
    const cv::Scalar colour(rng.uniform(0, 256));
    const cv::Point c(rng.uniform(0, w), rng.uniform(0, h));
    switch (rng.uniform(0, 3)) {
      case 0: {
        const cv::Point d(rng.uniform(4, 40), rng.uniform(4, 40));
        cv::rectangle(img, c - d, c + d, colour, cv::FILLED);
        break;
      }
      case 1:
        cv::circle(img, c, rng.uniform(3, 30), colour, cv::FILLED, cv::LINE_AA);
        break;
      default: {
        const cv::Point d(rng.uniform(-40, 40), rng.uniform(-40, 40));
        cv::line(img, c, c + d, colour, rng.uniform(1, 4), cv::LINE_AA);
      }
    }
  }
  cv::Mat noise(h, w, CV_8UC1), noisy;
  rng.fill(noise, cv::RNG::NORMAL, 0, 4);
  cv::add(img, noise, noisy);
  cv::GaussianBlur(noisy, img, cv::Size(3, 3), 0.8);
  return img;
}

const cv::Mat& image() {
  static const cv::Mat img = texturedImage(640, 480, 7);
  return img;
}

const cv::Mat& shiftedImage() {
  static const cv::Mat img = [] {
    cv::Mat out;
    const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 5, 0, 1, -3);
    cv::warpAffine(image(), out, M, image().size(), cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
    return out;
  }();
  return img;
}

void BM_OrbExtract(benchmark::State& state) {
  OrbExtractor ex;
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  for (auto _ : state) {
    ex.extract(image(), kps, desc);
    benchmark::DoNotOptimize(desc.data);
  }
  state.counters["keypoints"] = static_cast<double>(kps.size());
}
BENCHMARK(BM_OrbExtract)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CvOrbDetectAndCompute(benchmark::State& state) {
  auto orb = cv::ORB::create(1000, 1.2f, 8, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31, 20);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  for (auto _ : state) {
    orb->detectAndCompute(image(), cv::noArray(), kps, desc);
    benchmark::DoNotOptimize(desc.data);
  }
  state.counters["keypoints"] = static_cast<double>(kps.size());
}
BENCHMARK(BM_CvOrbDetectAndCompute)->Unit(benchmark::kMillisecond)->UseRealTime();

struct Pair {
  OrbExtractor ex;
  OrbFeatures a, b;
  FeatureGrid gridB;
  ProjectionQuery query;
};

Pair& pair() {
  static Pair p = [] {
    Pair q;
    PinholeCamera cam;
    q.a = q.ex.extract(image(), cam);
    q.b = q.ex.extract(shiftedImage(), cam);
    q.gridB.build(q.b.keypointsUn, undistortedImageBounds(cam));
    q.query.descriptors = q.a.descriptors;
    for (const auto& kp : q.a.keypointsUn) {
      q.query.positions.push_back(kp.pt + cv::Point2f(5.f, -3.f));
      q.query.octaves.push_back(kp.octave);
      q.query.angles.push_back(kp.angle);
    }
    return q;
  }();
  return p;
}

void BM_SearchByProjection(benchmark::State& state) {
  Pair& p = pair();
  ProjectionSearchOptions opt;
  opt.radius = static_cast<float>(state.range(0));
  opt.levelsAbove = 1;
  opt.checkOrientation = true;
  std::vector<int> matches;
  int n = 0;
  for (auto _ : state) {
    n = OrbMatcher::searchByProjection(p.query, p.gridB, p.b.descriptors, p.ex.scaleFactors(), opt, matches);
    benchmark::DoNotOptimize(matches.data());
  }
  state.counters["points"] = static_cast<double>(p.query.positions.size());
  state.counters["matches"] = n;
}
BENCHMARK(BM_SearchByProjection)->Arg(7)->Arg(15)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FeatureGridBuild(benchmark::State& state) {
  Pair& p = pair();
  FeatureGrid g;
  for (auto _ : state) {
    g.build(p.b.keypointsUn, cv::Rect2f(0, 0, 640, 480));
    benchmark::DoNotOptimize(&g);
  }
}
BENCHMARK(BM_FeatureGridBuild)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SearchForInitialization(benchmark::State& state) {
  Pair& p = pair();
  std::vector<int> m12;
  int n = 0;
  for (auto _ : state) {
    std::vector<cv::Point2f> prev;
    prev.reserve(p.a.keypointsUn.size());
    for (const auto& kp : p.a.keypointsUn) prev.push_back(kp.pt);
    n = OrbMatcher::searchForInitialization(p.a.keypointsUn, p.a.descriptors, p.gridB, p.b.descriptors, prev, m12);
    benchmark::DoNotOptimize(m12.data());
  }
  state.counters["matches"] = n;
}
BENCHMARK(BM_SearchForInitialization)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MatchBruteForce(benchmark::State& state) {
  Pair& p = pair();
  size_t n = 0;
  for (auto _ : state) {
    auto m = OrbMatcher::matchBruteForce(p.a.keypoints, p.a.descriptors, p.b.keypoints, p.b.descriptors);
    n = m.size();
    benchmark::DoNotOptimize(m.data());
  }
  state.counters["matches"] = static_cast<double>(n);
}
BENCHMARK(BM_MatchBruteForce)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CvBruteForceKnn(benchmark::State& state) {
  Pair& p = pair();
  cv::BFMatcher bf(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> knn;
  for (auto _ : state) {
    bf.knnMatch(p.a.descriptors, p.b.descriptors, knn, 2);
    benchmark::DoNotOptimize(knn.data());
  }
}
BENCHMARK(BM_CvBruteForceKnn)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
