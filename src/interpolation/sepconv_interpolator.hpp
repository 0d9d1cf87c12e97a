#pragma once
// The adaptive separable convolution interpolator of the paper (Sec. III, sepconv-slomo, Niklaus
// et al. 2017): an ONNX encoder-decoder run with OpenCV DNN predicts four 1-D kernels per pixel
// (kv0, kh0, kv1, kh1, size K); the separable local convolution (separable_conv.hpp) is ours.
//
// The model: models/sepconv-slim-k17.onnx (shipped; widths /4, K = 17, kernel maps at half
// resolution, trained by tools/train_sepconv.py) or any file of tools/export_onnx.py, e.g. the
// published K = 51 weights converted (full-resolution maps). Input "frames" (1, 6, H, W): the two
// frames BGR in [0, 1]; the graph is fully convolutional, so every image size runs at its own
// resolution, replicate-padded on the right/bottom to a multiple of 32 (no resizing).
//
// Large motion. A kernel of size K moves content by at most K/2 pixels (8 px at K = 17); fast
// rotation moves it 50+ px. With a camera and a rotation hint R_10 (x_1 = R_10 x_0) both frames are
// first warped by rotation-only homographies into the view rotated t of the way,
// H_t0 = K R_t0 K^-1 with R_t0 = exp(t log R_10) and H_t1 = K R_t0 R_10^T K^-1; pixels a warp leaves
// without source take the other warped frame's; the network then only has to bridge the residual
// (parallax, hint error). Without a hint the network sees the raw pair: at most ~K/2 px of motion
// to the middle can be bridged, beyond that the result is a blur (use the flow interpolator there,
// or pass the hint). Measured (tools/README.md): the pre-alignment is worth +10..14 dB on fast
// synthetic rotation; the shipped network, trained for 30 CPU-minutes only, is no better than a
// cross-fade of the same (aligned) inputs yet.
//
// Time t: the network synthesizes the middle of its two inputs; t enters through the
// pre-alignment (the t-view). Without a hint, t is ignored (the midpoint is returned).
//
// Depth (RGB-D: both depths given): warped like the images (nearest neighbour, z corrected for the
// rotation: z_t = z (R_t0 K^-1 x).z), then filtered by the same per-pixel kernels with
// SeparableConv::applyDepth: a kernel-weighted mean of the valid depths under the significant taps
// where they agree within 3 %, the heaviest tap's depth where they straddle a depth edge (never an
// invented in-between depth), 0 where none is valid.
//
// Not thread-safe: one instance per thread (it keeps the network and scratch buffers).
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "interpolation/interpolator.hpp"

namespace interpslam {

// The network plus our separable convolution on float frames (the part the unit test compares
// against PyTorch).
class SepconvModel {
 public:
  // Loads and checks the ONNX file (a 64x64 trial run gives K and the map resolution); throws
  // Error naming the file when it is missing or cannot be loaded.
  explicit SepconvModel(const std::string& onnxPath);
  ~SepconvModel();
  SepconvModel(const SepconvModel&) = delete;
  SepconvModel& operator=(const SepconvModel&) = delete;

  const std::string& path() const { return path_; }
  int kernelSize() const { return K_; }
  bool halfResolutionMaps() const { return halfRes_; }

  // frame0/frame1: CV_32FC3, BGR in [0, 1], same size, a multiple of 32 in both dimensions.
  // Runs the network (keeps the kernel maps) and the separable convolution; returns CV_32FC3.
  cv::Mat synthesize(const cv::Mat& frame0, const cv::Mat& frame1);
  // Depth (CV_32F, 0 = unknown) of the same size through the kernel maps of the last synthesize().
  cv::Mat synthesizeDepth(const cv::Mat& depth0, const cv::Mat& depth1);
  // The kernel maps of the last synthesize(): kv0, kh0, kv1, kh1, each a (1, K, h, w) blob.
  const std::vector<cv::Mat>& kernelMaps() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
  int K_ = 0;
  bool halfRes_ = true;
};

// The model file used when InterpolatorOptions::modelPath is empty: models/sepconv-slim-k17.onnx
// searched in $INTERPSLAM_MODEL_DIR, then ../models, ../../models, ../../../models beside the
// executable, then ./models and ../models from the current directory. Empty when not found.
std::string findDefaultSepconvModel();

class SepconvInterpolator : public Interpolator {
 public:
  explicit SepconvInterpolator(const InterpolatorOptions& options);
  std::string name() const override { return "sepconv"; }
  InterpolationOutput interpolate(const InterpolationInput& in) override;
  SepconvModel& model() { return *model_; }

 private:
  std::unique_ptr<SepconvModel> model_;
  int threads_ = 0;
};

// Loads the model (options.modelPath, or the one shipped in models/); throws Error naming the file
// when it cannot be loaded.
std::unique_ptr<Interpolator> makeSepconvInterpolator(const InterpolatorOptions& options);

}  // namespace interpslam
