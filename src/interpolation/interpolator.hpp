#pragma once
// Frame interpolators share one small interface: two images (+ depth when present) and a time
// t in (0, 1) in, one image (+ depth) out. Implementations: `blend` (cross-fade, the ablation
// baseline), `flow` (dense optical flow both ways, the embedded default) and `sepconv` (the
// adaptive separable convolution network of the paper).
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "geometry/pinhole_camera.hpp"

namespace interpslam {

struct InterpolationInput {
  cv::Mat image0, image1;  // same size and type: CV_8UC1 or CV_8UC3 (BGR)
  cv::Mat depth0, depth1;  // CV_32F metres, or empty (monocular)
  double t = 0.5;          // 0 -> image0, 1 -> image1
  // Optional hints from the tracker: the camera and the predicted rotation from camera 0 to
  // camera 1 (x_1 = R_10 x_0), which an interpolator may use to pre-align large rotations
  // (homography K R K^-1) before its own motion estimation.
  const PinholeCamera* camera = nullptr;
  std::optional<Eigen::Matrix3d> R_10;
  // Nonzero: the caller promises that every call with this key passes the same images, depths,
  // camera and hint, only another t (the synthesized frames between one real pair), so an
  // interpolator may reuse the motion it estimated for the pair (flow: the flows both ways and
  // their consistency; the output is identical to computing them again). 0: nothing is reused.
  std::uint64_t pairKey = 0;
};

struct InterpolationOutput {
  cv::Mat image;  // same size and type as the inputs
  cv::Mat depth;  // CV_32F metres (0 = unknown) when both input depths were given, else empty
};

class Interpolator {
 public:
  virtual ~Interpolator() = default;
  virtual std::string name() const = 0;
  // Throws interpslam::Error for inputs of different sizes/types or t outside (0, 1).
  virtual InterpolationOutput interpolate(const InterpolationInput& in) = 0;
};

struct InterpolatorOptions {
  std::string modelPath;  // sepconv: ONNX file (empty: the model shipped in models/)
  int threads = 0;        // 0: library default
  int flowWorkScale = 1;  // flow: FlowInterpolatorOptions::workScale (1 full size, 2 half size)
};

// "blend" | "flow" | "sepconv"; throws Error for an unknown name (or a sepconv model that cannot be loaded).
std::unique_ptr<Interpolator> makeInterpolator(const std::string& name, const InterpolatorOptions& options = {});
const std::vector<std::string>& interpolatorNames();

// Checks what every interpolator requires of its input (throws Error).
void validateInterpolationInput(const InterpolationInput& in);

}  // namespace interpslam
