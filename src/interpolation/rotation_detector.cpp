#include "interpolation/rotation_detector.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace interpslam {

double relativeRotation(const SE3& T_cw_prev, const SE3& T_cw_cur) {
  return rotationAngle(T_cw_cur.R * T_cw_prev.R.transpose());
}

std::optional<Eigen::Matrix3d> rotationFromImageShift(const cv::Mat& image0, const cv::Mat& image1,
                                                      const PinholeCamera& camera) {
  if (image0.empty() || image1.empty() || image0.size() != image1.size()) return std::nullopt;
  auto grey = [](const cv::Mat& in) {
    cv::Mat g;
    if (in.channels() == 3) cv::cvtColor(in, g, cv::COLOR_BGR2GRAY);
    else if (in.channels() == 4) cv::cvtColor(in, g, cv::COLOR_BGRA2GRAY);
    else g = in;
    return g;
  };
  cv::Mat a = grey(image0), b = grey(image1);
  const cv::Size size = a.size();
  const int levels = std::max(0, static_cast<int>(std::floor(std::log2(std::max(size.width, size.height) / 160.0))));
  for (int l = 0; l < levels; ++l) {
    cv::pyrDown(a, a);
    cv::pyrDown(b, b);
  }
  cv::Mat fa, fb, window;
  a.convertTo(fa, CV_32F);
  b.convertTo(fb, CV_32F);
  cv::createHanningWindow(window, fa.size(), CV_32F);
  const cv::Point2d shift = cv::phaseCorrelate(fa, fb, window) * std::ldexp(1.0, levels);  // x1 = x0 + shift
  if (!std::isfinite(shift.x) || !std::isfinite(shift.y)) return std::nullopt;
  PinholeCamera c = camera;
  if (c.width > 0 && c.width != size.width) c = c.scaled(static_cast<double>(size.width) / c.width);
  const double yaw = std::atan(shift.x / c.fx), tilt = -std::atan(shift.y / c.fy);
  return Eigen::Matrix3d(expSO3(Eigen::Vector3d(0, yaw, 0)) * expSO3(Eigen::Vector3d(tilt, 0, 0)));
}

}  // namespace interpslam
