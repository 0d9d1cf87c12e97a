#pragma once
// CPU ray caster for the synthetic scenes. One ray per pixel through the pixel centre (pixel (x, y)
// has its centre at image coordinates (x, y), as PinholeCamera::project assumes); the camera has
// no distortion. Per frame, each quad that faces the camera is clipped to the near plane and its
// screen bounding rectangle is binned into 16x16-pixel tiles, so a pixel tests only the quads that
// can cover it. Rows of tiles run in parallel (TBB). Textures are sampled trilinearly with the mip
// level chosen from the pixel footprint z * texelsPerMetre / (f * max(|cos incidence|, 0.2)).
#include <vector>

#include <opencv2/core.hpp>

#include "geometry/pinhole_camera.hpp"
#include "geometry/se3.hpp"
#include "synth/scene.hpp"

namespace interpslam {

struct RenderedImage {
  cv::Mat colour;  // CV_8UC3, BGR
  cv::Mat grey;    // CV_8UC1
  cv::Mat depth;   // CV_32F, metres, z in the camera frame, 0 where nothing is hit (sky)
};

class Renderer {
 public:
  // The scene must outlive the renderer.
  explicit Renderer(const Scene& scene) : scene_(&scene) {}

  // Renders from the camera pose T_wc (camera to world; camera x right, y down, z forward).
  // colour (optional): CV_32FC3, BGR in 0..255 (not clamped); depth (optional): CV_32F metres.
  void render(const SE3& T_wc, const PinholeCamera& camera, cv::Mat* colour, cv::Mat* depth) const;
  // A rolling shutter: row y seen from rowPoses[y] (one pose per image row; one pose: as above).
  void render(const std::vector<SE3>& rowPoses, const PinholeCamera& camera, cv::Mat* colour, cv::Mat* depth) const;

  // Convenience: 8-bit colour, grey and depth.
  RenderedImage renderImage(const SE3& T_wc, const PinholeCamera& camera) const;

  const Scene& scene() const { return *scene_; }

 private:
  void renderRows(const std::vector<SE3>& rowPoses, const PinholeCamera& camera, cv::Mat* colour, cv::Mat* depth) const;
  const Scene* scene_;
};

// 8-bit colour (rounded, saturated) and grey from a float colour image.
RenderedImage toRenderedImage(const cv::Mat& colourF, const cv::Mat& depth);

}  // namespace interpslam
