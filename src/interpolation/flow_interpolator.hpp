#pragma once
// Optical-flow frame interpolation, the embedded default (no weights to ship).
//
// 1. Motion: dense flow both ways with OpenCV's DIS on grey images, F01 (image0(x) ~ image1(x +
//    F01(x))) and F10. DIS is coarse-to-fine itself but loses track beyond ~30 px (measured on the
//    synthetic spin room: 52 px at 0.2 rad/frame gives a worse frame than the blend), so each image
//    is first pre-aligned to the other's view by a homography H that maps a pixel of view 0 to
//    view 1: the rotation homography K R_10 K^-1 when the tracker passes a camera and a rotation
//    hint R_10 (x_1 = R_10 x_0; rotationHomography()), corrected by the global shift that remains
//    between the hinted view and image1 (phase correlation on ~160 px copies, when it exceeds
//    minGlobalShift: a hint from the motion model is wrong by the whole change of motion where a
//    turn starts or stops); without a hint, that global shift alone. DIS then estimates only the
//    residual and the two are composed: F01(x) = H(x + r01(x)) - x, F10(z) = H^-1(z + r10(z)) - z.
// 2. Occlusion: forward-backward check, a pixel of image0 is consistent when
//    |F01(x) + F10(x + F01(x))| <= consistencyPx + consistencyRel * |F01(x)| (and likewise for
//    image1); an inconsistent pixel is treated as not visible in the other image.
// 3. Flow at time t by forward splatting: each pixel x0 of image0 is splatted to the 2x2 pixels
//    around x0 + t F01(x0), each pixel x1 of image1 to those around x1 + (1 - t) F10(x1), each
//    into its own z-buffer. The z-key is the depth when depth is given (nearer wins; no depth =
//    sky = farthest), else the forward-backward error (the occluded, inconsistent pixel loses).
// 4. Per target pixel: when both splats agree (same surface: depths within depthSameRel, or
//    F01 ~ -F10 without depth) the image0 sample at x - t F01 and the image1 sample at
//    x - (1 - t) F10 are blended with weights (1 - t) and t; when they disagree the nearer (the more
//    consistent) wins alone; with one source, that image is sampled and the other one too only if
//    the source pixel is consistent (visible in both). Holes (no splat) take the flow of the
//    nearest covered pixel and blend both images. Samples are bilinear (cv::remap); a sample that
//    falls outside its image gets weight 0.
// 5. Depth (when both inputs have it): each visible side's depth is sampled at the same positions,
//    but only where its four bilinear neighbours all have valid depth and agree within
//    depthAgreeRel (so no depth is invented across depth edges); both valid and within
//    depthSameRel: the (1 - t, t) weighted mean (this follows the change of z along the motion),
//    else the nearer. Target pixels with no splat (holes) or no agreeing sample get 0 (unknown).
//
// One object keeps scratch buffers and a DIS instance: do not call interpolate() from two threads
// at once (use one interpolator per thread). The warps run in parallel (TBB).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>

#include "geometry/pinhole_camera.hpp"
#include "interpolation/interpolator.hpp"

namespace interpslam {

struct FlowInterpolatorOptions {
  int disPreset = cv::DISOpticalFlow::PRESET_FAST;  // PRESET_ULTRAFAST | PRESET_FAST | PRESET_MEDIUM
  bool useRotationHint = true;       // pre-align with H = K R_10 K^-1 when camera and R_10 are given
  double minHintAngle = 0.005;       // rad: smaller hinted rotations are not pre-aligned
  bool globalShift = true;           // pre-align by the global shift (phase correlation), after the hint if any
  double minGlobalShift = 4.0;       // pixels: smaller global shifts are left to DIS
  double consistencyPx = 1.0;        // forward-backward threshold, pixels ...
  double consistencyRel = 0.05;      // ... plus this fraction of the flow length
  double depthAgreeRel = 0.05;       // bilinear depth neighbours must agree within this fraction
  double depthSameRel = 0.10;        // two depths within this fraction are the same surface
  // With a rotation hint (not corrected by a global shift): each pixel goes to time t along the
  // fractional rotation K exp(t log R) K^-1 plus t of its residual flow, instead of linearly along
  // the flow (the linear midpoint of a rotation is up to 6 px off at the image edge at 0.2 rad).
  bool rotationMidpoint = true;
  // 1: every step at the images' size. 2: steps 1-4 (flow, occlusion, splatting, sample positions)
  // at half the size (images averaged down, depths sampled), then the sample positions and weights
  // upsampled and the full-size images (and depths) sampled through them (step 5): about a third of
  // the cost, the texture of the output still at full size. Images under 64 px either way: 1.
  int workScale = 1;
};

// The homography of a pure rotation x_1 = R_10 x_0: H = K R_10 K^-1 maps a pixel of view 0 to the
// pixel of view 1 that sees the same direction. K is scaled when the image size differs from the
// camera's (width/height 0: used as is); distortion is ignored.
Eigen::Matrix3d rotationHomography(const PinholeCamera& camera, const Eigen::Matrix3d& R_10, cv::Size imageSize);

// Milliseconds spent in the steps of the last interpolate() call.
struct FlowTimings {
  double flow = 0;     // grey conversion, pre-alignment, DIS both ways, consistency (0 when reused)
  double splat = 0;    // the two splats
  double decide = 0;   // per-pixel visibility and sample positions
  double fill = 0;     // hole filling (nearest covered pixel)
  double compose = 0;  // bilinear sampling, blending, depth
  double total = 0;
  bool reused = false; // the pair's flows were reused (InterpolationInput::pairKey)
};

class FlowInterpolator : public Interpolator {
 public:
  explicit FlowInterpolator(FlowInterpolatorOptions options = {});
  std::string name() const override { return "flow"; }
  InterpolationOutput interpolate(const InterpolationInput& in) override;

  // Step 1 alone: F01 and F10 (CV_32FC2, pixels) of a validated input.
  void estimateFlows(const InterpolationInput& in, cv::Mat& f01, cv::Mat& f10);

  const FlowInterpolatorOptions& options() const { return options_; }
  const FlowTimings& lastTimings() const { return timings_; }

 private:
  // Steps 1-4 at the input's size: map0_, map1_ (sample positions), weights_, holes_; the timings
  // but compose and total.
  void buildMaps(const InterpolationInput& in);
  // Step 5: the images (and depths) of `in` sampled at map0/map1 (CV_32FC2, in's size), blended.
  InterpolationOutput compose(const InterpolationInput& in, const cv::Mat& map0, const cv::Mat& map1,
                              const cv::Mat& weights, const cv::Mat& holes);
  std::optional<Eigen::Matrix3d> priorHomography(const InterpolationInput& in);
  // The global shift between image0 (warped into view 1 by H when given) and image1, full-size
  // pixels; none below minGlobalShift.
  std::optional<cv::Point2d> globalShift(const std::optional<Eigen::Matrix3d>& H);

  FlowInterpolatorOptions options_;
  cv::Ptr<cv::DISOpticalFlow> dis_;
  cv::Mat grey0_, grey1_, warped_, residual_, small0_, small1_, window_;
  cv::Mat f01_, f10_, err0_, err1_;
  std::vector<std::uint64_t> z0_, z1_;  // z-buffers of the splats: (priority bits << 32) | source index
  cv::Mat map0_, map1_, weights_, flowT_, holes_, dist_, labels_, sample0_, sample1_;
  FlowTimings timings_;
  cv::Mat g01_, g10_;             // effective flows at time t (rotationMidpoint)
  bool priorIsRotation_ = false;  // the last prior was the rotation hint alone (no shift correction)
  std::uint64_t flowsKey_ = 0;    // pairKey of the pair whose flows f01_, f10_, err0_, err1_ hold (0: none)
  // workScale 2: the half-size inputs (of pair smallKey_) and the upsampled positions and weights
  cv::Mat small0c_, small1c_, smallDepth0_, smallDepth1_, fullMap0_, fullMap1_, fullWeights_, fullHoles_;
  std::uint64_t smallKey_ = 0;
};

}  // namespace interpslam
