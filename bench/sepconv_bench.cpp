// The separable local convolution at 640x480, 3 channels, two inputs: the threaded, vectorized
// kernel (full- and half-resolution kernel maps) against the naive reference loop. Counters:
// GMAC/s with (K^2 + K) multiply-adds per pixel, channel and input. Then the whole interpolator
// and the network + kernel on float frames with the shipped model.
#include <random>
#include <vector>

#include <Eigen/Geometry>
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include "interpolation/separable_conv.hpp"
#include "interpolation/sepconv_interpolator.hpp"

namespace {

struct Problem {
  int K, H, W, mh, mw;
  std::vector<float> p0, p1, maps[4], out;
  interpslam::SeparableConvInput in;

  Problem(int k, int h, int w, bool half) : K(k), H(h), W(w), mh(half ? h / 2 : h), mw(half ? w / 2 : w) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    const std::size_t padded = std::size_t(3) * (H + K - 1) * (W + K - 1);
    p0.resize(padded), p1.resize(padded);
    for (auto& v : p0) v = u(rng);
    for (auto& v : p1) v = u(rng);
    for (auto& m : maps) {
      m.resize(std::size_t(K) * mh * mw);
      for (auto& v : m) v = u(rng) / float(K);
    }
    out.resize(std::size_t(3) * H * W);
    in.K = K, in.channels = 3, in.height = H, in.width = W;
    in.padded0 = p0.data(), in.padded1 = p1.data();
    interpslam::KernelMap* km[4] = {&in.kv0, &in.kh0, &in.kv1, &in.kh1};
    for (int i = 0; i < 4; ++i) *km[i] = {maps[i].data(), mh, mw};
  }
  double macs() const { return 2.0 * 3.0 * H * W * (double(K) * K + K); }
};

void BM_SeparableConv(benchmark::State& state) {
  Problem p(int(state.range(0)), 480, 640, state.range(1) != 0);
  interpslam::SeparableConv conv;
  for (auto _ : state) {
    conv.apply(p.in, p.out.data());
    benchmark::DoNotOptimize(p.out.data());
  }
  state.counters["GMAC/s"] = benchmark::Counter(p.macs() * 1e-9 * double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SeparableConv)->ArgsProduct({{17, 25}, {0, 1}})->ArgNames({"K", "half"})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SeparableConvDepth(benchmark::State& state) {
  Problem p(17, 480, 640, true);
  p.in.channels = 1;
  interpslam::SeparableConv conv;
  for (auto _ : state) {
    conv.applyDepth(p.in, p.out.data());
    benchmark::DoNotOptimize(p.out.data());
  }
}
BENCHMARK(BM_SeparableConvDepth)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SeparableConvNaive(benchmark::State& state) {
  // The naive loop on a 160x120 crop (the full frame takes many seconds); GMAC/s is comparable.
  Problem p(int(state.range(0)), 120, 160, true);
  for (auto _ : state) {
    interpslam::separableConvReference(p.in, p.out.data());
    benchmark::DoNotOptimize(p.out.data());
  }
  state.counters["GMAC/s"] = benchmark::Counter(p.macs() * 1e-9 * double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SeparableConvNaive)->Arg(17)->Arg(25)->ArgName("K")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

// The whole interpolator at 640x480 with the shipped model (network in OpenCV DNN + our kernel),
// with and without the rotation pre-alignment and depth; skipped when the model is not found.
namespace {

void BM_SepconvInterpolator(benchmark::State& state) {
  const std::string model = interpslam::findDefaultSepconvModel();
  if (model.empty()) {
    state.SkipWithError("models/sepconv-slim-k17.onnx not found");
    return;
  }
  interpslam::InterpolatorOptions o;
  o.modelPath = model;
  interpslam::SepconvInterpolator interp(o);
  cv::Mat a(480, 640, CV_8UC3), b(480, 640, CV_8UC3);
  cv::randu(a, 0, 255);
  cv::randu(b, 0, 255);
  interpslam::PinholeCamera cam;
  cam.fx = cam.fy = 525, cam.cx = 319.5, cam.cy = 239.5;
  interpslam::InterpolationInput in;
  in.image0 = a, in.image1 = b;
  if (state.range(0)) {
    in.camera = &cam;
    in.R_10 = Eigen::Matrix3d(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()));
  }
  cv::Mat d0(480, 640, CV_32F), d1(480, 640, CV_32F);
  if (state.range(1)) {  // RGB-D: depth through the same kernels
    cv::randu(d0, 1.f, 4.f);
    cv::randu(d1, 1.f, 4.f);
    in.depth0 = d0, in.depth1 = d1;
  }
  interp.interpolate(in);  // warm-up
  for (auto _ : state) benchmark::DoNotOptimize(interp.interpolate(in).image.data);
}
BENCHMARK(BM_SepconvInterpolator)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"prealign", "depth"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// SepconvModel::synthesize at 640x480: OpenCV DNN forward + the separable convolution.
void BM_SepconvNetwork(benchmark::State& state) {
  const std::string model = interpslam::findDefaultSepconvModel();
  if (model.empty()) {
    state.SkipWithError("models/sepconv-slim-k17.onnx not found");
    return;
  }
  interpslam::SepconvModel m(model);
  cv::Mat a(480, 640, CV_32FC3), b(480, 640, CV_32FC3);
  cv::randu(a, 0.f, 1.f);
  cv::randu(b, 0.f, 1.f);
  m.synthesize(a, b);
  // network + kernel; the kernel alone is BM_SeparableConv/K:17/half:1
  for (auto _ : state) benchmark::DoNotOptimize(m.synthesize(a, b).data);
}
BENCHMARK(BM_SepconvNetwork)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
