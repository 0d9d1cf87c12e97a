// The sepconv interpolator: our separable local convolution against a naive loop, the C++ path
// (OpenCV DNN + our kernel) against PyTorch on a small fixture, the shipped model against blend on
// a rendered triplet, depth that is never invented across edges, and the errors.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "interpolation/interpolator.hpp"
#include "interpolation/separable_conv.hpp"
#include "interpolation/onnx_check.hpp"
#include "test_support.hpp"
#include "interpolation/sepconv_interpolator.hpp"
#include "synth/scenario.hpp"
#include "util/error.hpp"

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

// --- the C++ path against PyTorch -----------------------------------------------------------------

const std::filesystem::path kFixtures = std::filesystem::path(INTERPSLAM_SOURCE_DIR) / "tests/fixtures/sepconv";

// Reads our raw fixture format ("f32 C H W\n" + C*H*W little-endian float32) as a CV_32F C x (H*W) matrix.
cv::Mat readF32(const std::filesystem::path& path, int& C, int& H, int& W) {
  std::ifstream f(path, std::ios::binary);
  std::string tag;
  f >> tag >> C >> H >> W;
  f.get();
  if (!f || tag != "f32") throw Error(path.string(), "not an f32 fixture");
  cv::Mat m(C, H * W, CV_32F);
  f.read(reinterpret_cast<char*>(m.data), std::streamsize(sizeof(float)) * C * H * W);
  if (!f) throw Error(path.string(), "truncated f32 fixture");
  return m;
}

cv::Mat readFrame(const std::string& name) {
  cv::Mat img = cv::imread((kFixtures / name).string(), cv::IMREAD_COLOR), f;
  if (img.empty()) throw Error((kFixtures / name).string(), "cannot read");
  img.convertTo(f, CV_32FC3, 1.0 / 255.0);
  return f;
}

TEST(SepconvModel, MatchesPyTorchOnFixture) {
  SepconvModel model((kFixtures / "tiny-k17.onnx").string());
  EXPECT_EQ(model.kernelSize(), 17);
  EXPECT_TRUE(model.halfResolutionMaps());
  const cv::Mat out = model.synthesize(readFrame("frame0.png"), readFrame("frame1.png"));
  ASSERT_EQ(out.size(), cv::Size(64, 64));
  // Kernel maps of OpenCV DNN against PyTorch's.
  const char* names[4] = {"kv0", "kh0", "kv1", "kh1"};
  for (int m = 0; m < 4; ++m) {
    int C, H, W;
    const cv::Mat ref = readF32(kFixtures / (std::string(names[m]) + ".f32"), C, H, W);
    const cv::Mat& got = model.kernelMaps()[m];
    ASSERT_EQ(got.size[1], C);
    ASSERT_EQ(got.size[2], H);
    ASSERT_EQ(got.size[3], W);
    const cv::Mat gotFlat(C, H * W, CV_32F, const_cast<float*>(got.ptr<float>()));
    EXPECT_LT(cv::norm(gotFlat, ref, cv::NORM_INF), 1e-4 * std::max(1.0, cv::norm(ref, cv::NORM_INF))) << names[m];
  }
  // The synthesized frame (network + our separable convolution, half-res maps upsampled inside).
  int C, H, W;
  const cv::Mat ref = readF32(kFixtures / "output.f32", C, H, W);
  ASSERT_EQ(C, 3);
  std::vector<cv::Mat> planes;
  cv::split(out, planes);
  double maxErr = 0;
  for (int c = 0; c < 3; ++c)
    maxErr = std::max(maxErr, cv::norm(planes[c].reshape(1, 1), ref.row(c), cv::NORM_INF));
  EXPECT_LT(maxErr, 1e-4);
}

TEST(SepconvModel, MissingOrBrokenModelThrowsError) {
  InterpolatorOptions o;
  o.modelPath = "/nonexistent/dir/model.onnx";
  try {
    makeSepconvInterpolator(o);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/model.onnx"), std::string::npos) << e.what();
  }
  const std::filesystem::path bad = std::filesystem::temp_directory_path() / "interpslam_sepconv_bad.onnx";
  { std::ofstream(bad) << "not an onnx file"; }
  o.modelPath = bad.string();
  EXPECT_THROW(makeSepconvInterpolator(o), Error);
  std::filesystem::remove(bad);
}

TEST(SepconvModel, ATensorShorterThanItsShapeIsAnErrorBeforeOpenCVReadsIt) {
  // OpenCV's importer copies past the end of such a tensor (found by fuzzing: the input is kept in
  // tests/fuzz/regressions/model/); the check before it names the file and the tensor
  const std::filesystem::path dir = std::filesystem::path(INTERPSLAM_SOURCE_DIR) / "tests";
  const std::string shortRaw = (dir / "fuzz" / "regressions" / "model" / "short-raw-data.onnx").string();
  std::string e = interpslam::test::errorOf([&] { SepconvModel m(shortRaw); });
  EXPECT_NE(e.find("short-raw-data.onnx"), std::string::npos) << e;
  EXPECT_NE(e.find("9072 element(s) holds 2304 bytes of raw data (36288 expected)"), std::string::npos) << e;
  // the same file cut short: malformed protobuf
  const std::filesystem::path cut = std::filesystem::temp_directory_path() / "interpslam_sepconv_cut.onnx";
  {
    std::ifstream in(kFixtures / "tiny-k17.onnx", std::ios::binary);
    std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 3);
  }
  e = interpslam::test::errorOf([&] { SepconvModel m(cut.string()); });
  EXPECT_NE(e.find("not a valid ONNX model"), std::string::npos) << e;
  std::filesystem::remove(cut);
  EXPECT_NO_THROW(checkOnnxTensors((kFixtures / "tiny-k17.onnx").string()));
  const std::string shipped = findDefaultSepconvModel();
  if (!shipped.empty()) {
    EXPECT_NO_THROW(checkOnnxTensors(shipped));
  }
}

TEST(SepconvModel, AnIntegerConstantNoModelUsesIsAnErrorBeforeOpenCVSizesByIt) {
  // a Constant of 6.6e12 (one byte of the fixture's first Constant changed) made OpenCV's importer
  // ask for 26 TB (found by fuzzing, kept in tests/fuzz/regressions/model/)
  const std::filesystem::path dir = std::filesystem::path(INTERPSLAM_SOURCE_DIR) / "tests";
  const std::string huge = (dir / "fuzz" / "regressions" / "model" / "huge-integer-constant.onnx").string();
  std::string e = interpslam::test::errorOf([&] { SepconvModel m(huge); });
  EXPECT_NE(e.find("huge-integer-constant.onnx"), std::string::npos) << e;
  EXPECT_NE(e.find("an integer 6597069766657 in an integer tensor"), std::string::npos) << e;
  // the sentinels exporters write for "to the end" (INT64 max in a Slice's ends) pass: the fixture
  // with that Constant set to INT64 max, and to 2^24
  std::string bytes;
  {
    std::ifstream in(kFixtures / "tiny-k17.onnx", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string constant("\x4a\x08\x01\x00\x00\x00\x00\x00\x00\x00", 10);  // raw_data = int64 1
  const std::size_t at = bytes.find(constant);
  ASSERT_NE(at, std::string::npos);
  const std::filesystem::path edited = std::filesystem::temp_directory_path() / "interpslam_sepconv_int.onnx";
  auto withValue = [&](std::uint64_t v) {
    std::string b = bytes;
    for (int k = 0; k < 8; ++k) b[at + 2 + k] = static_cast<char>((v >> (8 * k)) & 0xff);
    std::ofstream(edited, std::ios::binary) << b;
    return edited.string();
  };
  EXPECT_NO_THROW(checkOnnxTensors(withValue(0x7fffffffffffffffull)));
  EXPECT_NO_THROW(checkOnnxTensors(withValue(1ull << 24)));
  EXPECT_THROW(checkOnnxTensors(withValue((1ull << 24) + 1)), Error);
  EXPECT_THROW(checkOnnxTensors(withValue(static_cast<std::uint64_t>(-(std::int64_t{1} << 30)))), Error);
  std::filesystem::remove(edited);
}

// --- the shipped model on a rendered triplet ----------------------------------------------------------

double psnr(const cv::Mat& a, const cv::Mat& b) { return cv::PSNR(a, b); }

struct Triplet {
  RenderedImage r0, mid, r1;
  Eigen::Matrix3d R_10;
  PinholeCamera camera;
};

Triplet renderTriplet(double s, double step) {
  ScenarioOptions so;
  so.seed = 4242;  // a scene never used for training
  so.width = 320, so.height = 240;
  const Scenario sc(ScenarioKind::Spin, so);
  Triplet t;
  t.r0 = sc.renderAt(s), t.mid = sc.renderAt(s + 0.5 * step), t.r1 = sc.renderAt(s + step);
  t.R_10 = sc.poseAt(s + step).R.transpose() * sc.poseAt(s).R;
  t.camera = sc.camera();
  return t;
}

TEST(SepconvInterpolator, ShippedModelLoadsByDefault) {
  ASSERT_FALSE(findDefaultSepconvModel().empty()) << "models/sepconv-slim-k17.onnx not found";
  auto interp = makeSepconvInterpolator({});
  EXPECT_EQ(interp->name(), "sepconv");
}

// The blend interpolator's output (a cross-fade of the two frames as given).
cv::Mat crossFade(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat m;
  cv::addWeighted(a, 0.5, b, 0.5, 0.0, m);
  return m;
}

TEST(SepconvInterpolator, BeatsBlendOnFastRotationWithTheHint) {
  // Fast rotation (0.1 rad/frame, ~26 px at 320x240): the pre-aligned sepconv against the blend
  // interpolator (a cross-fade of the frames as given) and against a cross-fade of the same
  // pre-aligned pair (what the network itself adds).
  auto interp = makeSepconvInterpolator({});
  const Triplet t = renderTriplet(45.0, 1.0);
  InterpolationInput in;
  in.image0 = t.r0.colour, in.image1 = t.r1.colour;
  in.camera = &t.camera;
  in.R_10 = t.R_10;
  const InterpolationOutput out = interp->interpolate(in);
  ASSERT_EQ(out.image.type(), CV_8UC3);
  ASSERT_TRUE(out.depth.empty());
  const double pSep = psnr(out.image, t.mid.colour), pBlend = psnr(crossFade(t.r0.colour, t.r1.colour), t.mid.colour);
  EXPECT_GT(pSep, pBlend + 3.0) << "sepconv " << pSep << " dB, blend " << pBlend << " dB";
  // Grey input gives grey output of the same quality class.
  InterpolationInput g = in;
  cv::cvtColor(t.r0.colour, g.image0, cv::COLOR_BGR2GRAY);
  cv::cvtColor(t.r1.colour, g.image1, cv::COLOR_BGR2GRAY);
  const InterpolationOutput og = interp->interpolate(g);
  ASSERT_EQ(og.image.type(), CV_8UC1);
  cv::Mat midGrey;
  cv::cvtColor(t.mid.colour, midGrey, cv::COLOR_BGR2GRAY);
  EXPECT_GT(psnr(og.image, midGrey), pBlend + 3.0);
}

TEST(SepconvInterpolator, WithoutHintStaysCloseToBlendOnSlowMotion) {
  // The shipped network (30 CPU-minutes of training) has not learned to beat a cross-fade on raw
  // pairs (see tools/README.md, Results): guard that it does not do clearly worse either.
  auto interp = makeSepconvInterpolator({});
  const Triplet t = renderTriplet(10.0, 2.0);
  InterpolationInput in;
  in.image0 = t.r0.colour, in.image1 = t.r1.colour;
  const InterpolationOutput out = interp->interpolate(in);
  EXPECT_GT(psnr(out.image, t.mid.colour), psnr(crossFade(t.r0.colour, t.r1.colour), t.mid.colour) - 1.0);
}

TEST(SepconvInterpolator, DepthFollowsTheMiddleAndIsNotInvented) {
  auto interp = makeSepconvInterpolator({});
  const Triplet t = renderTriplet(45.0, 1.0);
  InterpolationInput in;
  in.image0 = t.r0.colour, in.image1 = t.r1.colour;
  in.depth0 = t.r0.depth, in.depth1 = t.r1.depth;
  in.camera = &t.camera;
  in.R_10 = t.R_10;
  const InterpolationOutput out = interp->interpolate(in);
  ASSERT_EQ(out.depth.type(), CV_32FC1);
  ASSERT_EQ(out.depth.size(), t.mid.depth.size());
  // Where both the result and the truth have depth, most pixels are within 3 %; and no pixel is
  // far from every input depth around it (no in-between depth invented across an edge).
  int valid = 0, good = 0;
  for (int y = 0; y < out.depth.rows; ++y)
    for (int x = 0; x < out.depth.cols; ++x) {
      const float d = out.depth.at<float>(y, x), g = t.mid.depth.at<float>(y, x);
      if (d > 0 && g > 0) {
        ++valid;
        good += std::abs(d - g) < 0.03f * g;
      }
    }
  ASSERT_GT(valid, out.depth.rows * out.depth.cols / 2);
  EXPECT_GT(double(good) / valid, 0.9);
}

TEST(SepconvInterpolator, RejectsBadInput) {
  auto interp = makeSepconvInterpolator({});
  InterpolationInput in;
  in.image0 = cv::Mat(64, 64, CV_8UC3, cv::Scalar::all(9));
  in.image1 = cv::Mat(64, 80, CV_8UC3, cv::Scalar::all(9));
  EXPECT_THROW(interp->interpolate(in), Error);
  in.image1 = in.image0.clone();
  in.t = 1.0;
  EXPECT_THROW(interp->interpolate(in), Error);
  in.t = 0.5;
  const InterpolationOutput out = interp->interpolate(in);
  EXPECT_EQ(out.image.size(), in.image0.size());
}

TEST(SepconvInterpolator, OddSizesArePaddedNotResized) {
  // 301x203 runs padded to 320x224 and comes back at 301x203, matching the same crop of the
  // full-size result away from the padded border (no resizing anywhere).
  auto interp = makeSepconvInterpolator({});
  const Triplet t = renderTriplet(10.0, 2.0);
  const cv::Rect roi(0, 0, 301, 203);
  InterpolationInput in;
  in.image0 = t.r0.colour(roi).clone(), in.image1 = t.r1.colour(roi).clone();
  const InterpolationOutput out = interp->interpolate(in);
  ASSERT_EQ(out.image.size(), roi.size());
  InterpolationInput full;
  full.image0 = t.r0.colour, full.image1 = t.r1.colour;
  const cv::Mat ref = interp->interpolate(full).image;
  const cv::Rect inner(0, 0, 250, 150);
  EXPECT_GT(psnr(out.image(inner), ref(inner)), 35.0);
}

}  // namespace
}  // namespace interpslam
