#include "geometry/pinhole_camera.hpp"

#include <cmath>
#include <opencv2/calib3d.hpp>

namespace interpslam {

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d K;
  K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return K;
}

cv::Mat PinholeCamera::cvK() const { return (cv::Mat_<double>(3, 3) << fx, 0, cx, 0, fy, cy, 0, 0, 1); }

cv::Mat PinholeCamera::cvDistortion() const {
  return (cv::Mat_<double>(1, 5) << dist[0], dist[1], dist[2], dist[3], dist[4]);
}

bool PinholeCamera::hasDistortion() const {
  for (double d : dist)
    if (d != 0.0) return true;
  return false;
}

std::vector<cv::Point2f> PinholeCamera::undistortPoints(const std::vector<cv::Point2f>& raw) const {
  if (!hasDistortion() || raw.empty()) return raw;
  std::vector<cv::Point2f> out;
  cv::Mat K = cvK();
  cv::undistortPoints(raw, out, K, cvDistortion(), cv::noArray(), K);
  return out;
}

Eigen::Vector2d PinholeCamera::distortPoint(const Eigen::Vector2d& u) const {
  if (!hasDistortion()) return u;
  const double x = (u.x() - cx) / fx, y = (u.y() - cy) / fy;
  const double r2 = x * x + y * y;
  const auto [k1, k2, p1, p2, k3] = dist;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x);
  const double yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y;
  return {fx * xd + cx, fy * yd + cy};
}

PinholeCamera PinholeCamera::scaled(double s) const {
  PinholeCamera c = *this;
  c.fx *= s;
  c.fy *= s;
  c.cx = (cx + 0.5) * s - 0.5;
  c.cy = (cy + 0.5) * s - 0.5;
  c.width = static_cast<int>(std::lround(width * s));
  c.height = static_cast<int>(std::lround(height * s));
  return c;
}

}  // namespace interpslam
