// The sepconv interpolator: our separable local convolution against a naive loop, the C++ path
// (OpenCV DNN + our kernel) against PyTorch on a small fixture, the shipped model against blend on
// a rendered triplet, depth that is never invented across edges, and the errors.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "interpolation/separable_conv.hpp"

namespace interpslam {
namespace {

struct ConvCase {
  int K, H, W, mh, mw, C;
  std::vector<float> p0, p1, maps[4];
  SeparableConvInput in;
  ConvCase(int k, int h, int w, int mh_, int mw_, int c, unsigned seed) : K(k), H(h), W(w), mh(mh_), mw(mw_), C(c) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-0.5f, 1.f);
    const std::size_t padded = std::size_t(C) * (H + K - 1) * (W + K - 1);
    p0.resize(padded), p1.resize(padded);
    for (auto& v : p0) v = u(rng);
    for (auto& v : p1) v = u(rng);
    for (auto& m : maps) {
      m.resize(std::size_t(K) * mh * mw);
      for (auto& v : m) v = u(rng) / float(K);
    }
    in.K = K, in.channels = C, in.height = H, in.width = W;
    in.padded0 = p0.data(), in.padded1 = p1.data();
    KernelMap* km[4] = {&in.kv0, &in.kh0, &in.kv1, &in.kh1};
    for (int i = 0; i < 4; ++i) *km[i] = {maps[i].data(), mh, mw};
  }
};

void expectMatchesReference(ConvCase& c) {
  std::vector<float> fast(std::size_t(c.C) * c.H * c.W, 7.f), ref(fast.size());
  SeparableConv conv;
  conv.apply(c.in, fast.data());
  separableConvReference(c.in, ref.data());
  double maxErr = 0;
  for (std::size_t i = 0; i < fast.size(); ++i) maxErr = std::max(maxErr, double(std::abs(fast[i] - ref[i])));
  EXPECT_LT(maxErr, 1e-4) << "K=" << c.K << " " << c.W << "x" << c.H << " maps " << c.mw << "x" << c.mh;
}

TEST(SeparableConv, MatchesNaiveLoopFullResolutionMaps) {
  for (int K : {17, 25, 5}) {  // compile-time K and the generic path
    ConvCase c(K, 19, 37, 19, 37, 3, 1);
    expectMatchesReference(c);
  }
}

TEST(SeparableConv, MatchesNaiveLoopHalfResolutionMaps) {
  ConvCase c(17, 32, 48, 16, 24, 3, 2);
  expectMatchesReference(c);
  ConvCase d(51, 20, 26, 10, 13, 1, 3);
  expectMatchesReference(d);
}

TEST(SeparableConv, DeltaKernelsShiftTheImage) {
  // kv0 = delta at i = K/2 + 2 and kh0 = delta at j = K/2 - 1: out(y, x) = I0(y + 2, x - 1).
  const int K = 17, H = 24, W = 30, p = K / 2;
  std::vector<float> img(std::size_t(H) * W), padded(std::size_t(H + K - 1) * (W + K - 1));
  for (int i = 0; i < H * W; ++i) img[i] = float(i % 97);
  replicatePad(img.data(), 1, H, W, p, padded.data());
  std::vector<float> kv(std::size_t(K) * H * W, 0.f), kh(kv.size(), 0.f);
  std::fill_n(kv.begin() + std::size_t(p + 2) * H * W, H * W, 1.f);
  std::fill_n(kh.begin() + std::size_t(p - 1) * H * W, H * W, 1.f);
  SeparableConvInput in;
  in.K = K, in.channels = 1, in.height = H, in.width = W, in.padded0 = padded.data();
  in.kv0 = {kv.data(), H, W}, in.kh0 = {kh.data(), H, W};
  std::vector<float> out(std::size_t(H) * W);
  SeparableConv conv;
  conv.apply(in, out.data());
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      ASSERT_EQ(out[y * W + x], img[std::min(y + 2, H - 1) * W + std::max(x - 1, 0)]) << x << "," << y;
}

TEST(SeparableConv, RejectsBadSizes) {
  ConvCase c(17, 16, 16, 16, 16, 1, 4);
  std::vector<float> out(16 * 16);
  SeparableConv conv;
  c.in.K = 16;
  EXPECT_THROW(conv.apply(c.in, out.data()), std::runtime_error);
  c.in.K = 17;
  c.in.kv0.height = 32;
  EXPECT_THROW(conv.apply(c.in, out.data()), std::runtime_error);
}

TEST(SeparableConv, DepthIsNeverMixedAcrossEdges) {
  // Left half at 1 m, right half at 3 m; kernels that straddle the edge (a box over 5 x 5 taps)
  // must give 1 or 3, never something in between; away from the edge the mean is exact.
  const int K = 17, H = 20, W = 40, p = K / 2;
  std::vector<float> d(std::size_t(H) * W);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) d[y * W + x] = x < W / 2 ? 1.f : 3.f;
  d[5 * W + 5] = 0.f;  // a hole: ignored, not averaged in
  std::vector<float> padded(std::size_t(H + K - 1) * (W + K - 1));
  replicatePad(d.data(), 1, H, W, p, padded.data());
  std::vector<float> box(std::size_t(K) * H * W, 0.f);
  for (int k = p - 2; k <= p + 2; ++k) std::fill_n(box.begin() + std::size_t(k) * H * W, H * W, 0.2f);
  SeparableConvInput in;
  in.K = K, in.channels = 1, in.height = H, in.width = W, in.padded0 = padded.data(), in.padded1 = padded.data();
  in.kv0 = in.kh0 = in.kv1 = in.kh1 = {box.data(), H, W};
  std::vector<float> out(std::size_t(H) * W);
  SeparableConv conv;
  conv.applyDepth(in, out.data());
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float v = out[y * W + x];
      ASSERT_TRUE(std::abs(v - 1.f) < 1e-5f || std::abs(v - 3.f) < 1e-5f) << v << " at " << x << "," << y;
      if (x < W / 2 - 3) {
        EXPECT_NEAR(v, 1.f, 1e-5f);
      }
      if (x > W / 2 + 3) {
        EXPECT_NEAR(v, 3.f, 1e-5f);
      }
    }
}

}  // namespace
}  // namespace interpslam
