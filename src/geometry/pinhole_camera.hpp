#pragma once
// Pinhole camera with OpenCV/ORB-SLAM2 radial-tangential distortion (k1 k2 p1 p2 k3).
// project/unproject work on undistorted pixel coordinates; undistortPoints maps raw image
// coordinates to undistorted ones.
#include <array>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace interpslam {

struct PinholeCamera {
  double fx = 500, fy = 500, cx = 320, cy = 240;
  std::array<double, 5> dist{0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3
  int width = 640, height = 480;

  Eigen::Matrix3d K() const;
  cv::Mat cvK() const;          // 3x3 CV_64F
  cv::Mat cvDistortion() const;  // 1x5 CV_64F (k1 k2 p1 p2 k3)
  bool hasDistortion() const;

  Eigen::Vector2d project(const Eigen::Vector3d& Xc) const {
    return {fx * Xc.x() / Xc.z() + cx, fy * Xc.y() / Xc.z() + cy};
  }
  Eigen::Vector3d unproject(const Eigen::Vector2d& uv, double depth) const {
    return {(uv.x() - cx) / fx * depth, (uv.y() - cy) / fy * depth, depth};
  }
  bool inImage(const Eigen::Vector2d& uv) const {
    return uv.x() >= 0 && uv.y() >= 0 && uv.x() < width && uv.y() < height;
  }
  // Raw (distorted) pixel coordinates -> undistorted pixel coordinates. Identity without distortion.
  std::vector<cv::Point2f> undistortPoints(const std::vector<cv::Point2f>& raw) const;
  // Undistorted pixel coordinates -> raw (distorted) ones, the model applied forward (the inverse
  // of undistortPoints). Identity without distortion.
  Eigen::Vector2d distortPoint(const Eigen::Vector2d& undistorted) const;
  // Scales intrinsics for an image resized by factor s (s = new/old).
  PinholeCamera scaled(double s) const;
};

}  // namespace interpslam
