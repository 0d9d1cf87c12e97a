// Frame interpolators against the exact midpoint renders of the synthetic scenarios.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "features/orb_extractor.hpp"
#include "features/orb_matcher.hpp"
#include "interpolation/blend_interpolator.hpp"
#include "interpolation/flow_interpolator.hpp"
#include "interpolation/interpolator.hpp"
#include "interpolation/rotation_detector.hpp"
#include "synth/scenario.hpp"
#include "test_support.hpp"
#include "util/error.hpp"

namespace interpslam {
namespace {

// spin at 320x240 (f = 262.5 px): frames 40..67 turn at `rate` rad/frame, frames 0..39 at 0.01.
constexpr int kFastFrame = 50;
constexpr int kSlowFrame = 20;

const Scenario& spin(double rate = 0.10) {
  static std::vector<std::pair<double, std::unique_ptr<Scenario>>> cache;
  for (auto& [r, s] : cache)
    if (r == rate) return *s;
  ScenarioOptions o;
  o.frames = 70;
  o.width = 320;
  o.height = 240;
  o.rate = rate;
  o.seed = 3;
  cache.emplace_back(rate, std::make_unique<Scenario>(ScenarioKind::Spin, o));
  return *cache.back().second;
}

// R_10 with x_1 = R_10 x_0 between the camera poses at s0 and s1.
Eigen::Matrix3d relativeRotation(const Scenario& sc, double s0, double s1) {
  return sc.poseAt(s1).R.transpose() * sc.poseAt(s0).R;
}

struct Triple {
  RenderedImage a, b, mid;
};

Triple renderTriple(const Scenario& sc, int i, double t = 0.5) {
  return {sc.renderAt(i), sc.renderAt(i + 1), sc.renderAt(i + t)};
}

// PSNR over the image without a thin border (content entering the view there is not interpolable).
double psnr(const cv::Mat& a, const cv::Mat& b, int border = 4) {
  const cv::Rect r(border, border, a.cols - 2 * border, a.rows - 2 * border);
  return cv::PSNR(a(r), b(r));
}

InterpolationInput inputOf(const Triple& tr, double t, bool colour = true, bool depth = false) {
  InterpolationInput in;
  in.image0 = colour ? tr.a.colour : tr.a.grey;
  in.image1 = colour ? tr.b.colour : tr.b.grey;
  if (depth) {
    in.depth0 = tr.a.depth;
    in.depth1 = tr.b.depth;
  }
  in.t = t;
  return in;
}

struct Psnrs {
  double blend, disOnly, flow, flowHint;  // disOnly: flow without any pre-alignment
};

Psnrs comparePsnr(const Scenario& sc, int i) {
  const Triple tr = renderTriple(sc, i);
  InterpolationInput in = inputOf(tr, 0.5);
  BlendInterpolator blend;
  FlowInterpolator flow;
  Psnrs p;
  p.blend = psnr(blend.interpolate(in).image, tr.mid.colour);
  p.flow = psnr(flow.interpolate(in).image, tr.mid.colour);
  FlowInterpolatorOptions plain;
  plain.globalShift = false;
  p.disOnly = psnr(FlowInterpolator(plain).interpolate(in).image, tr.mid.colour);
  in.camera = &sc.camera();
  in.R_10 = relativeRotation(sc, i, i + 1);
  p.flowHint = psnr(flow.interpolate(in).image, tr.mid.colour);
  std::printf("spin rate %.2f frame %d (%.3f rad/frame): PSNR blend %.2f dB, DIS alone %.2f dB, flow %.2f dB, "
              "flow+hint %.2f dB\n",
              sc.rate(), i, std::acos(std::clamp((in.R_10->trace() - 1) / 2, -1.0, 1.0)), p.blend, p.disOnly, p.flow,
              p.flowHint);
  return p;
}

TEST(Interpolation, FlowBeatsBlendAtFastRotation) {
  const Psnrs p = comparePsnr(spin(), kFastFrame);
  EXPECT_GT(p.flow, p.blend + 5.0) << "fast part: flow " << p.flow << " dB vs blend " << p.blend << " dB";
  EXPECT_GT(p.flowHint, p.blend + 5.0) << "fast part: flow+hint " << p.flowHint << " dB vs blend " << p.blend;
  EXPECT_GT(p.flow, 26.0) << "fast part: flow " << p.flow << " dB";
}

TEST(Interpolation, FlowBeatsBlendAtSlowRotation) {
  const Psnrs p = comparePsnr(spin(), kSlowFrame);
  EXPECT_GT(p.flow, p.blend + 3.0) << "slow part: flow " << p.flow << " dB vs blend " << p.blend << " dB";
  EXPECT_GT(p.flow, 30.0) << "slow part: flow " << p.flow << " dB";
}

TEST(Interpolation, RotationHintKeepsVeryFastRotationAccurate) {
  // 0.20 rad/frame: about 52 px at 320x240 (105 px at 640x480)
  const Psnrs p = comparePsnr(spin(0.20), kFastFrame);
  EXPECT_GT(p.flowHint, p.blend + 5.0) << "0.2 rad/frame: flow+hint " << p.flowHint << " dB vs blend " << p.blend;
  EXPECT_GT(p.flow, p.blend + 5.0) << "0.2 rad/frame: flow (global shift) " << p.flow << " dB vs blend " << p.blend;
  // DIS alone loses track of a 50 px motion; either pre-alignment recovers it
  EXPECT_GT(p.flowHint, p.disOnly + 5.0) << "hint " << p.flowHint << " dB vs DIS alone " << p.disOnly;
  EXPECT_GT(p.flow, p.disOnly + 5.0) << "global shift " << p.flow << " dB vs DIS alone " << p.disOnly;
}

TEST(Interpolation, RotationMidpointAtLargeRotation) {
  // the middle view of a rotation is K exp(0.5 log R) K^-1, not the linear midpoint of K R K^-1
  for (double rate : {0.10, 0.20}) {
    const Scenario& sc = spin(rate);
    const Triple tr = renderTriple(sc, kFastFrame);
    InterpolationInput in = inputOf(tr, 0.5);
    in.camera = &sc.camera();
    in.R_10 = relativeRotation(sc, kFastFrame, kFastFrame + 1);
    FlowInterpolatorOptions rot, lin;
    rot.rotationMidpoint = true;
    lin.rotationMidpoint = false;
    const double linear = psnr(FlowInterpolator(lin).interpolate(in).image, tr.mid.colour);
    const double rotational = psnr(FlowInterpolator(rot).interpolate(in).image, tr.mid.colour);
    in.t = 0.25;
    const RenderedImage quarter = sc.renderAt(kFastFrame + 0.25);
    const double linearQ = psnr(FlowInterpolator(lin).interpolate(in).image, quarter.colour);
    const double rotationalQ = psnr(FlowInterpolator(rot).interpolate(in).image, quarter.colour);
    std::printf("%.2f rad/frame: PSNR at t = 0.5 linear %.2f dB, rotational %.2f dB; at t = 0.25 %.2f / %.2f dB\n", rate,
                linear, rotational, linearQ, rotationalQ);
    // measured: +2.2 / +1.6 dB at 0.10 rad/frame, +4.9 / +4.6 dB at 0.20
    const double gain = rate > 0.15 ? 3.0 : 1.0;
    EXPECT_GT(rotational, linear + gain) << rate;
    EXPECT_GT(rotationalQ, linearQ + gain) << rate;
  }
}

TEST(Interpolation, AWrongRotationHintIsCorrected) {
  // where a turn stops the motion model still predicts it: the hint is wrong by a whole frame's
  // rotation. The shift remaining after the hinted pre-alignment corrects it.
  for (int i : {kSlowFrame, kFastFrame}) {
    const Scenario& sc = spin();
    const Triple tr = renderTriple(sc, i);
    InterpolationInput in = inputOf(tr, 0.5);
    in.camera = &sc.camera();
    const Eigen::Matrix3d R = relativeRotation(sc, i, i + 1);
    const Eigen::Matrix3d wrong = Eigen::AngleAxisd(0.10, Eigen::Vector3d::UnitY()).toRotationMatrix() * R;
    FlowInterpolator flow;
    in.R_10 = R;
    const double right = psnr(flow.interpolate(in).image, tr.mid.colour);
    in.R_10 = wrong;
    const double corrected = psnr(flow.interpolate(in).image, tr.mid.colour);
    FlowInterpolatorOptions hintOnly;
    hintOnly.globalShift = false;
    const double uncorrected = psnr(FlowInterpolator(hintOnly).interpolate(in).image, tr.mid.colour);
    const double blend = psnr(BlendInterpolator().interpolate(in).image, tr.mid.colour);
    std::printf("frame %d, hint off by 0.10 rad: PSNR %.2f dB corrected, %.2f dB uncorrected, %.2f dB right hint, "
                "%.2f dB blend\n", i, corrected, uncorrected, right, blend);
    EXPECT_GT(corrected, right - 2.0) << "frame " << i;
    EXPECT_GT(corrected, uncorrected + 3.0) << "frame " << i;
    EXPECT_GT(corrected, blend + 3.0) << "frame " << i;
  }
}

TEST(Interpolation, RotationHomographyMapsView0ToView1) {
  const Scenario& sc = spin();
  const Triple tr = renderTriple(sc, kFastFrame);
  const Eigen::Matrix3d R = relativeRotation(sc, kFastFrame, kFastFrame + 1);
  auto residual = [&](const Eigen::Matrix3d& Rh) {
    const Eigen::Matrix3d H = rotationHomography(sc.camera(), Rh, tr.a.grey.size());
    cv::Mat Hcv(3, 3, CV_64F), warped, valid;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Hcv.at<double>(r, c) = H(r, c);
    // warped(x) = image1(H x): image1 seen from view 0
    cv::warpPerspective(tr.b.grey, warped, Hcv, tr.a.grey.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                        cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::warpPerspective(cv::Mat(tr.b.grey.size(), CV_8U, cv::Scalar(255)), valid, Hcv, tr.a.grey.size(),
                        cv::INTER_NEAREST | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::Mat diff;
    cv::absdiff(tr.a.grey, warped, diff);
    return cv::mean(diff, valid)[0];
  };
  const double right = residual(R), none = residual(Eigen::Matrix3d::Identity()), wrong = residual(R.transpose());
  EXPECT_LT(right, 0.5 * none) << "H = K R_10 K^-1: " << right << " grey levels vs unaligned " << none;
  EXPECT_LT(right, 0.5 * wrong) << "H = K R_10 K^-1: " << right << " vs the inverse rotation " << wrong;
  // the image centre moves by about f * angle
  const Eigen::Matrix3d H = rotationHomography(sc.camera(), R, tr.a.grey.size());
  const Eigen::Vector3d c = H * Eigen::Vector3d(sc.camera().cx, sc.camera().cy, 1.0);
  const double shift = std::hypot(c.x() / c.z() - sc.camera().cx, c.y() / c.z() - sc.camera().cy);
  EXPECT_NEAR(shift, sc.camera().fx * std::tan(0.10), 3.0);
  // a camera of another resolution is scaled to the image
  const PinholeCamera big = sc.camera().scaled(2.0);
  const Eigen::Matrix3d Hs = rotationHomography(big, R, tr.a.grey.size());
  EXPECT_LT((Hs / Hs(2, 2) - H / H(2, 2)).norm(), 1e-6);
}

TEST(Interpolation, GreyImagesWork) {
  const Triple tr = renderTriple(spin(), kFastFrame);
  FlowInterpolator flow;
  BlendInterpolator blend;
  const InterpolationInput in = inputOf(tr, 0.5, false);
  const InterpolationOutput f = flow.interpolate(in);
  ASSERT_EQ(f.image.type(), CV_8UC1);
  EXPECT_TRUE(f.depth.empty());
  const double pf = psnr(f.image, tr.mid.grey), pb = psnr(blend.interpolate(in).image, tr.mid.grey);
  EXPECT_GT(pf, pb + 5.0) << "grey: flow " << pf << " dB vs blend " << pb << " dB";
}

TEST(Interpolation, BlendReproducesTheFormula) {
  cv::Mat a(37, 53, CV_8UC3), b(37, 53, CV_8UC3);
  cv::randu(a, 0, 256);
  cv::randu(b, 0, 256);
  cv::Mat da(a.size(), CV_32F, cv::Scalar(1.0f)), db(a.size(), CV_32F, cv::Scalar(2.0f));
  BlendInterpolator blend;
  for (double t : {0.1, 0.3, 0.5, 0.77}) {
    InterpolationInput in;
    in.image0 = a;
    in.image1 = b;
    in.depth0 = da;
    in.depth1 = db;
    in.t = t;
    const InterpolationOutput out = blend.interpolate(in);
    ASSERT_EQ(out.image.type(), CV_8UC3);
    int worst = 0;
    for (int y = 0; y < a.rows; ++y)
      for (int x = 0; x < a.cols; ++x)
        for (int c = 0; c < 3; ++c) {
          const double expect = (1 - t) * a.at<cv::Vec3b>(y, x)[c] + t * b.at<cv::Vec3b>(y, x)[c];
          worst = std::max(worst, static_cast<int>(std::ceil(std::abs(out.image.at<cv::Vec3b>(y, x)[c] - expect) - 0.5)));
        }
    EXPECT_EQ(worst, 0) << "t = " << t;
    ASSERT_EQ(out.depth.type(), CV_32F);
    EXPECT_EQ(out.depth.at<float>(5, 5), t < 0.5 ? 1.0f : 2.0f) << "t = " << t << ": depth of the nearer frame";
  }
  InterpolationInput mono;
  mono.image0 = a;
  mono.image1 = b;
  EXPECT_TRUE(blend.interpolate(mono).depth.empty());
}

struct DepthStats {
  double validFraction = 0, trueValidFraction = 0, medianRel = 0, badFraction = 0, edgeBadFraction = 0;
};

DepthStats depthStats(const cv::Mat& est, const cv::Mat& truth) {
  DepthStats s;
  std::vector<double> rel;
  int valid = 0, trueValid = 0, bad = 0, edge = 0, edgeBad = 0;
  // depth edges of the truth: neighbours differing by > 10 %
  cv::Mat lo, hi;
  cv::erode(truth, lo, cv::Mat());
  cv::dilate(truth, hi, cv::Mat());
  for (int y = 0; y < est.rows; ++y)
    for (int x = 0; x < est.cols; ++x) {
      const float e = est.at<float>(y, x), g = truth.at<float>(y, x);
      if (g > 0) ++trueValid;
      if (!(e > 0)) continue;
      ++valid;
      const double r = g > 0 ? std::abs(e - g) / g : 1.0;
      rel.push_back(r);
      const bool isEdge = hi.at<float>(y, x) > 1.1f * lo.at<float>(y, x);
      if (r > 0.2) ++bad;
      if (isEdge) {
        ++edge;
        if (r > 0.2) ++edgeBad;
      }
    }
  const double n = static_cast<double>(est.total());
  s.validFraction = valid / n;
  s.trueValidFraction = trueValid / n;
  if (!rel.empty()) {
    std::nth_element(rel.begin(), rel.begin() + rel.size() / 2, rel.end());
    s.medianRel = rel[rel.size() / 2];
  }
  s.badFraction = valid ? static_cast<double>(bad) / valid : 0.0;
  s.edgeBadFraction = edge ? static_cast<double>(edgeBad) / edge : 0.0;
  return s;
}

TEST(Interpolation, FlowDepthMatchesTheTrueMidpointDepth) {
  for (int frame : {kFastFrame, kSlowFrame}) {
    const Triple tr = renderTriple(spin(), frame);
    FlowInterpolator flow;
    const InterpolationOutput out = flow.interpolate(inputOf(tr, 0.5, true, true));
    ASSERT_EQ(out.depth.type(), CV_32F);
    ASSERT_EQ(out.depth.size(), tr.mid.depth.size());
    const DepthStats s = depthStats(out.depth, tr.mid.depth);
    std::printf("frame %d depth: valid %.1f%% (truth %.1f%%), median rel. error %.2f%%, > 20%% off: %.2f%% "
                "(at depth edges %.1f%%)\n",
                frame, 100 * s.validFraction, 100 * s.trueValidFraction, 100 * s.medianRel, 100 * s.badFraction,
                100 * s.edgeBadFraction);
    EXPECT_GT(s.validFraction, 0.85 * s.trueValidFraction) << "frame " << frame << ": too little depth";
    EXPECT_LT(s.medianRel, 0.05) << "frame " << frame;
    EXPECT_LT(s.badFraction, 0.02) << "frame " << frame << ": depth > 20% off at " << 100 * s.badFraction << "%";
    EXPECT_LT(s.edgeBadFraction, 0.10) << "frame " << frame << ": depth > 20% off at depth edges";
    // the blend's depth (the nearer frame's, unchanged) is further from the midpoint at the fast part
    if (frame == kFastFrame) {
      BlendInterpolator blend;
      const DepthStats b = depthStats(blend.interpolate(inputOf(tr, 0.5, true, true)).depth, tr.mid.depth);
      std::printf("  blend depth: median rel. error %.2f%%, > 20%% off: %.2f%%\n", 100 * b.medianRel, 100 * b.badFraction);
      EXPECT_LT(s.medianRel, b.medianRel) << "flow " << s.medianRel << " vs blend " << b.medianRel;
    }
  }
}

// FlowInterpolatorOptions::workScale 2: motion, visibility and sample positions at half size, the
// full-size images sampled through them. The image and its depth stay close to full size's.
TEST(Interpolation, HalfSizeKeepsTheImageAndDepthOfFullSize) {
  const Scenario& sc = spin();
  for (int frame : {kFastFrame, kSlowFrame}) {
    const Triple tr = renderTriple(sc, frame);
    InterpolationInput in = inputOf(tr, 0.5, true, true);
    in.camera = &sc.camera();
    in.R_10 = relativeRotation(sc, frame, frame + 1);
    FlowInterpolatorOptions half;
    half.workScale = 2;
    const InterpolationOutput full = FlowInterpolator().interpolate(in);
    const InterpolationOutput h = FlowInterpolator(half).interpolate(in);
    ASSERT_EQ(h.image.size(), tr.mid.colour.size());
    ASSERT_EQ(h.image.type(), tr.mid.colour.type());
    ASSERT_EQ(h.depth.size(), tr.mid.depth.size());
    ASSERT_EQ(h.depth.type(), CV_32F);
    const double pFull = psnr(full.image, tr.mid.colour), pHalf = psnr(h.image, tr.mid.colour);
    const double pBlend = psnr(BlendInterpolator().interpolate(in).image, tr.mid.colour);
    const DepthStats dFull = depthStats(full.depth, tr.mid.depth), dHalf = depthStats(h.depth, tr.mid.depth);
    std::printf("frame %d: PSNR full size %.2f dB, half size %.2f dB, blend %.2f dB; depth valid %.1f%% / %.1f%%, "
                "> 20%% off %.2f%% / %.2f%%\n",
                frame, pFull, pHalf, pBlend, 100 * dFull.validFraction, 100 * dHalf.validFraction,
                100 * dFull.badFraction, 100 * dHalf.badFraction);
    EXPECT_GT(pHalf, pFull - 1.0) << "frame " << frame;
    EXPECT_GT(pHalf, pBlend + 3.0) << "frame " << frame;
    EXPECT_GT(dHalf.validFraction, 0.85 * dHalf.trueValidFraction) << "frame " << frame;
    EXPECT_LT(dHalf.medianRel, 0.05) << "frame " << frame;
    EXPECT_LT(dHalf.badFraction, 0.03) << "frame " << frame;
  }
  // an odd size (KITTI's 1241 px): the half size is rounded up and the positions follow it
  {
    const Triple tr = renderTriple(sc, kFastFrame);
    const cv::Rect odd(0, 0, 301, 219);
    const cv::Mat a = tr.a.colour(odd).clone(), b = tr.b.colour(odd).clone(), mid = tr.mid.colour(odd).clone();
    InterpolationInput in = inputOf(tr, 0.5);
    in.image0 = a;
    in.image1 = b;
    FlowInterpolatorOptions half;
    half.workScale = 2;
    const double pFull = psnr(FlowInterpolator().interpolate(in).image, mid);
    const double pHalf = psnr(FlowInterpolator(half).interpolate(in).image, mid);
    std::printf("301x219: PSNR full size %.2f dB, half size %.2f dB\n", pFull, pHalf);
    EXPECT_GT(pHalf, pFull - 1.5);  // 1.0 dB lower measured; positions as for an even size: 4.0 dB lower
  }
  // under 64 px either way it works at full size
  const Triple tr = renderTriple(sc, kFastFrame);
  InterpolationInput small = inputOf(tr, 0.5);
  const cv::Rect roi(0, 0, 80, 60);
  small.image0 = tr.a.colour(roi).clone();
  small.image1 = tr.b.colour(roi).clone();
  FlowInterpolatorOptions half;
  half.workScale = 2;
  FlowInterpolatorOptions fullOptions;
  EXPECT_EQ(cv::norm(FlowInterpolator(half).interpolate(small).image, FlowInterpolator(fullOptions).interpolate(small).image,
                     cv::NORM_INF),
            0.0);
  FlowInterpolatorOptions bad;
  bad.workScale = 3;
  EXPECT_THROW(FlowInterpolator{bad}, Error);
}

// A textured foreground square (depth 1 m) moving 12 px over a textured background (3 m) moving 4 px:
// the output depth must be 1 or 3 (or unknown), never in between, and follow the true motion.
TEST(Interpolation, FlowDepthIsNotInventedAtDepthEdges) {
  const int W = 240, H = 160;
  cv::Mat bg(H, W + 40, CV_8UC1), fg(60, 60, CV_8UC1);
  cv::theRNG().state = 7;
  cv::randu(bg, 0, 256);
  cv::randu(fg, 0, 256);
  cv::GaussianBlur(bg, bg, cv::Size(0, 0), 1.5);
  cv::GaussianBlur(fg, fg, cv::Size(0, 0), 1.5);
  cv::normalize(bg, bg, 0, 255, cv::NORM_MINMAX);
  cv::normalize(fg, fg, 0, 255, cv::NORM_MINMAX);
  auto frame = [&](int step, cv::Mat& img, cv::Mat& depth) {  // step 0, 1, 2: s = 0, 0.5, 1
    img = bg(cv::Rect(20 - 2 * step, 0, W, H)).clone();
    depth = cv::Mat(H, W, CV_32F, cv::Scalar(3.0f));
    const cv::Rect box(90 + 6 * step, 50, 60, 60);
    fg.copyTo(img(box));
    depth(box).setTo(1.0f);
  };
  cv::Mat i0, d0, im, dm, i1, d1;
  frame(0, i0, d0);
  frame(1, im, dm);
  frame(2, i1, d1);
  InterpolationInput in;
  in.image0 = i0;
  in.image1 = i1;
  in.depth0 = d0;
  in.depth1 = d1;
  FlowInterpolator flow;
  const InterpolationOutput out = flow.interpolate(in);
  int invented = 0, unknown = 0, wrong = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const float d = out.depth.at<float>(y, x), g = dm.at<float>(y, x);
      if (d == 0.f) {
        ++unknown;
        continue;
      }
      if (std::abs(d - 1.f) > 0.05f && std::abs(d - 3.f) > 0.15f) ++invented;
      else if (std::abs(d - g) > 0.2f * g) ++wrong;
    }
  const double n = W * H;
  const double pImage = psnr(out.image, im), pBlend = psnr(BlendInterpolator().interpolate(in).image, im);
  std::printf("depth edges: invented %d, unknown %.1f%%, wrong surface %.2f%%; PSNR flow %.2f vs blend %.2f dB\n",
              invented, 100 * unknown / n, 100 * wrong / n, pImage, pBlend);
  EXPECT_EQ(invented, 0) << "depths between the foreground (1 m) and the background (3 m)";
  EXPECT_LT(unknown / n, 0.05);
  EXPECT_LT(wrong / n, 0.02) << "foreground/background depth at the wrong place";
  EXPECT_GT(pImage, pBlend + 5.0);
}

TEST(Interpolation, IntermediateTimesAreOrdered) {
  const Scenario& sc = spin();
  const RenderedImage a = sc.renderAt(kFastFrame), b = sc.renderAt(kFastFrame + 1);
  const RenderedImage q1 = sc.renderAt(kFastFrame + 0.25), q3 = sc.renderAt(kFastFrame + 0.75);
  FlowInterpolator flow;
  InterpolationInput in;
  in.image0 = a.colour;
  in.image1 = b.colour;
  in.t = 0.25;
  const cv::Mat o1 = flow.interpolate(in).image.clone();
  in.t = 0.75;
  const cv::Mat o3 = flow.interpolate(in).image.clone();
  const double p11 = psnr(o1, q1.colour), p13 = psnr(o1, q3.colour), p33 = psnr(o3, q3.colour), p31 = psnr(o3, q1.colour);
  std::printf("t=0.25: %.2f dB vs truth 0.25, %.2f vs 0.75; t=0.75: %.2f vs 0.75, %.2f vs 0.25\n", p11, p13, p33, p31);
  EXPECT_GT(p11, p13 + 5.0);
  EXPECT_GT(p33, p31 + 5.0);
  EXPECT_GT(p11, 26.0);
  EXPECT_GT(p33, 26.0);
  EXPECT_LT(std::abs(p11 - p33), 3.0) << "t = 0.25 and 0.75 should be about equally good";
}

TEST(Interpolation, FlowsOfAPairAreReusedWithTheSameOutput) {
  // the synthesized frames between one real pair share its flows (pairKey): each output is the
  // one computed from scratch, bit for bit, and only the first call estimates the flows
  const Scenario& sc = spin();
  for (int scale : {1, 2})
  for (bool depth : {false, true})
    for (bool hint : {false, true}) {
      SCOPED_TRACE("work scale " + std::to_string(scale));
      FlowInterpolatorOptions o;
      o.workScale = scale;
      const Triple tr = renderTriple(sc, kFastFrame);
      InterpolationInput in = inputOf(tr, 0.25, true, depth);
      if (hint) {
        in.camera = &sc.camera();
        in.R_10 = relativeRotation(sc, kFastFrame, kFastFrame + 1);
      }
      FlowInterpolator fresh(o), cached(o);
      for (double t : {0.25, 0.5, 0.75}) {
        in.t = t;
        in.pairKey = 0;
        const InterpolationOutput a = fresh.interpolate(in);
        EXPECT_FALSE(fresh.lastTimings().reused);
        in.pairKey = 7;
        const InterpolationOutput b = cached.interpolate(in);
        EXPECT_EQ(cached.lastTimings().reused, t != 0.25) << "t " << t;
        EXPECT_EQ(cv::norm(a.image, b.image, cv::NORM_INF), 0.0) << "depth " << depth << " hint " << hint << " t " << t;
        if (depth) {
          EXPECT_EQ(cv::norm(a.depth, b.depth, cv::NORM_INF), 0.0);
        }
      }
      // another key (the next pair) estimates again
      in.pairKey = 8;
      const Triple next = renderTriple(sc, kFastFrame + 1);
      in.image0 = next.a.colour;
      in.image1 = next.b.colour;
      if (depth) {
        in.depth0 = next.a.depth;
        in.depth1 = next.b.depth;
      }
      const cv::Mat b = cached.interpolate(in).image.clone();
      EXPECT_FALSE(cached.lastTimings().reused);
      in.pairKey = 0;
      EXPECT_EQ(cv::norm(fresh.interpolate(in).image, b, cv::NORM_INF), 0.0);
    }
}

TEST(Interpolation, OrbMatchesThroughTheMidpointExceedDirectMatches) {
  // the paper's Fig. 4: at a fast turn A->MID and MID->B each match more than A->B (real frames
  // with motion blur and noise, as a camera turning at 0.10 rad/frame sees them)
  ScenarioOptions o;
  o.frames = 70;
  o.seed = 3;
  o.blurSamples = 5;
  o.noiseSigma = 2.0;
  const Scenario sc(ScenarioKind::Spin, o);  // 640x480
  const RenderedImage a = sc.renderFrame(kFastFrame), b = sc.renderFrame(kFastFrame + 1);
  InterpolationInput in;
  in.image0 = a.grey;
  in.image1 = b.grey;
  FlowInterpolator flow;
  const cv::Mat mid = flow.interpolate(in).image;
  OrbExtractor extractor;
  std::vector<cv::KeyPoint> ka, kb, km;
  cv::Mat da, db, dm;
  extractor.extract(a.grey, ka, da);
  extractor.extract(b.grey, kb, db);
  extractor.extract(mid, km, dm);
  const std::size_t ab = OrbMatcher::matchBruteForce(ka, da, kb, db).size();
  const std::size_t am = OrbMatcher::matchBruteForce(ka, da, km, dm).size();
  const std::size_t mb = OrbMatcher::matchBruteForce(km, dm, kb, db).size();
  std::printf("ORB matches at 0.10 rad/frame (640x480, blur, noise): A->B %zu, A->MID %zu, MID->B %zu\n", ab, am, mb);
  EXPECT_GT(am, ab + ab / 10) << "A->MID " << am << " vs A->B " << ab;
  EXPECT_GT(mb, ab + ab / 10) << "MID->B " << mb << " vs A->B " << ab;
}

TEST(Interpolation, ValidationErrors) {
  cv::Mat a(20, 30, CV_8UC3, cv::Scalar(1, 2, 3));
  auto base = [&] {
    InterpolationInput in;
    in.image0 = a;
    in.image1 = a.clone();
    return in;
  };
  auto expectError = [&](const InterpolationInput& in, const std::string& fragment) {
    for (const char* name : {"blend", "flow"}) {
      auto interp = makeInterpolator(name);
      try {
        interp->interpolate(in);
        ADD_FAILURE() << name << ": no error for " << fragment;
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << name << ": " << e.what();
      }
    }
  };
  EXPECT_NO_THROW(validateInterpolationInput(base()));
  InterpolationInput in = base();
  in.image1 = cv::Mat();
  expectError(in, "image1 is empty");
  in = base();
  in.image1 = cv::Mat(21, 30, CV_8UC3);
  expectError(in, "differ in size or type");
  in = base();
  in.image1 = cv::Mat(20, 30, CV_8UC1);
  expectError(in, "differ in size or type");
  in = base();
  in.image0 = cv::Mat(20, 30, CV_16UC1);
  in.image1 = cv::Mat(20, 30, CV_16UC1);
  expectError(in, "CV_8UC1 or CV_8UC3");
  for (double t : {0.0, 1.0, -0.1, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    in = base();
    in.t = t;
    expectError(in, "t must be in (0, 1)");
  }
  in = base();
  in.depth0 = cv::Mat(20, 30, CV_32F, cv::Scalar(1.0f));
  expectError(in, "both depth maps or neither");
  in.depth1 = cv::Mat(20, 30, CV_16U);
  expectError(in, "depth must be CV_32FC1");
  in.depth1 = cv::Mat(10, 30, CV_32F);
  expectError(in, "depth must be CV_32FC1");

  EXPECT_THROW(makeInterpolator("nearest"), Error);
  try {
    makeInterpolator("nearest");
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("blend, flow or sepconv"), std::string::npos) << e.what();
  }
  // sepconv either loads or fails clearly (never a silent fallback to another interpolator)
  try {
    auto s = makeInterpolator("sepconv");
    EXPECT_EQ(s->name(), "sepconv");
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("sepconv", 0), 0u) << e.what();
  }
  EXPECT_EQ(makeInterpolator("blend")->name(), "blend");
  EXPECT_EQ(makeInterpolator("flow")->name(), "flow");
  EXPECT_EQ(interpolatorNames(), (std::vector<std::string>{"blend", "flow", "sepconv"}));
}

TEST(Interpolation, TinyAndUniformImages) {
  // nothing to track: flow must still return a sane image (the blend, as the flow is zero)
  FlowInterpolator flow;
  InterpolationInput in;
  in.image0 = cv::Mat(24, 32, CV_8UC1, cv::Scalar(100));
  in.image1 = cv::Mat(24, 32, CV_8UC1, cv::Scalar(200));
  in.t = 0.25;
  const cv::Mat out = flow.interpolate(in).image;
  double lo, hi;
  cv::minMaxLoc(out, &lo, &hi);
  EXPECT_NEAR(lo, 125, 1);
  EXPECT_NEAR(hi, 125, 1);
}

TEST(InterpolationCli, WritesFrameDepthAndMatchesFigure) {
  test::TempDir dir("interp");
  const Scenario& sc = spin();
  const Triple tr = renderTriple(sc, kFastFrame);
  const auto A = dir / "a.png", B = dir / "b.png", DA = dir / "da.png", DB = dir / "db.png";
  ASSERT_TRUE(cv::imwrite(A.string(), tr.a.colour));
  ASSERT_TRUE(cv::imwrite(B.string(), tr.b.colour));
  cv::Mat d16;
  tr.a.depth.convertTo(d16, CV_16U, 5000.0);
  ASSERT_TRUE(cv::imwrite(DA.string(), d16));
  tr.b.depth.convertTo(d16, CV_16U, 5000.0);
  ASSERT_TRUE(cv::imwrite(DB.string(), d16));
  const auto mid = dir / "mid.png", dm = dir / "dm.png", fig = dir / "matches.png";
  const test::CommandResult r =
      test::runCli("interp '" + A.string() + "' '" + B.string() + "' --out '" + mid.string() + "' --depth-a '" +
                   DA.string() + "' --depth-b '" + DB.string() + "' --depth-out '" + dm.string() + "' --matches '" +
                   fig.string() + "'");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("ORB matches: A->B"), std::string::npos) << r.output;
  const cv::Mat m = cv::imread(mid.string(), cv::IMREAD_COLOR);
  ASSERT_EQ(m.size(), tr.a.colour.size());
  EXPECT_GT(psnr(m, tr.mid.colour), 26.0);
  const cv::Mat d = cv::imread(dm.string(), cv::IMREAD_ANYDEPTH);
  ASSERT_EQ(d.type(), CV_16UC1);
  EXPECT_GT(cv::countNonZero(d), static_cast<int>(0.8 * d.total()));
  const cv::Mat f = cv::imread(fig.string(), cv::IMREAD_COLOR);
  EXPECT_EQ(f.cols, 4 * tr.a.colour.cols);
  EXPECT_EQ(f.rows, 2 * tr.a.colour.rows);

  // blend, another t, grey output
  const test::CommandResult rb = test::runCli("interp '" + A.string() + "' '" + B.string() + "' --out '" +
                                              (dir / "b25.png").string() + "' --interpolator blend --t 0.25");
  EXPECT_EQ(rb.exitCode, 0) << rb.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "b25.png"));
  // no temporary files left behind
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(InterpolationCli, BadInputExitsWithCode2) {
  test::TempDir dir("interp-bad");
  const auto A = dir / "a.png", small = dir / "small.png";
  ASSERT_TRUE(cv::imwrite(A.string(), cv::Mat(48, 64, CV_8UC3, cv::Scalar(10, 20, 30))));
  ASSERT_TRUE(cv::imwrite(small.string(), cv::Mat(24, 64, CV_8UC3, cv::Scalar(10, 20, 30))));
  const std::string out = " --out '" + (dir / "o.png").string() + "'";
  auto run = [&](const std::string& args, const std::string& fragment) {
    const test::CommandResult r = test::runCli("interp " + args);
    EXPECT_EQ(r.exitCode, 2) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(fragment), std::string::npos) << args << "\n" << r.output;
  };
  run("'" + A.string() + "' '" + (dir / "missing.png").string() + "'" + out, "missing.png: image B: no such file");
  run("'" + A.string() + "' '" + small.string() + "'" + out, "small.png: image B is 64x24");
  run("'" + A.string() + "' '" + A.string() + "'" + out + " --t 1.5", "--t must be in (0, 1)");
  run("'" + A.string() + "' '" + A.string() + "'" + out + " --interpolator magic", "unknown interpolator 'magic'");
  run("'" + A.string() + "' '" + A.string() + "'" + out + " --depth-a x.png", "go together");
  run("'" + A.string() + "' '" + A.string() + "'" + out + " --rotation 0.1,0,0", "--rotation needs --settings");
  EXPECT_FALSE(std::filesystem::exists(dir / "o.png"));
}

}  // namespace
}  // namespace interpslam

namespace interpslam {

TEST(RotationFromImages, MeasuresPanAndTiltWhereTheMotionModelIsWrong) {
  // what a retry uses at a sudden onset or stop: the rotation between two real frames measured
  // from the images; a fast spin frame (about 0.1 rad of yaw), a tilted pose, and no motion
  const Scenario& sc = spin(0.10);
  const Eigen::Matrix3d fast = relativeRotation(sc, kFastFrame, kFastFrame + 1);
  ASSERT_GT(rotationAngle(fast), 0.08);
  RenderedImage a = sc.renderAt(kFastFrame), b = sc.renderAt(kFastFrame + 1);
  auto est = rotationFromImageShift(a.colour, b.colour, sc.camera());
  ASSERT_TRUE(est);
  EXPECT_LT(rotationAngle(est->transpose() * fast), 0.2 * rotationAngle(fast))
      << "true " << rotationAngle(fast) << " rad, estimated " << rotationAngle(*est);

  // pan and tilt together: the second view turned about the camera's x and y axes
  const SE3 T0 = sc.poseAt(kSlowFrame);
  const Eigen::Matrix3d R_01 = expSO3(Eigen::Vector3d(0.04, -0.07, 0));  // x_0 = R_01 x_1
  const SE3 T1 = T0 * SE3(R_01, Eigen::Vector3d::Zero());
  RenderedImage c = sc.renderPose(T0), d = sc.renderPose(T1);
  est = rotationFromImageShift(c.colour, d.colour, sc.camera());
  ASSERT_TRUE(est);
  const Eigen::Matrix3d truth = R_01.transpose();
  EXPECT_LT(rotationAngle(est->transpose() * truth), 0.2 * rotationAngle(truth))
      << "true " << rotationAngle(truth) << " rad, estimated " << rotationAngle(*est);

  est = rotationFromImageShift(c.colour, c.colour, sc.camera());
  ASSERT_TRUE(est);
  EXPECT_LT(rotationAngle(*est), 0.002);
  EXPECT_FALSE(rotationFromImageShift(c.colour, cv::Mat(), sc.camera()));
}

}  // namespace interpslam
