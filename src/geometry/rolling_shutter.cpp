#include "geometry/rolling_shutter.hpp"

#include "geometry/se3.hpp"

namespace interpslam {

void correctRollingShutter(std::vector<cv::KeyPoint>& keysUn, const std::vector<float>& rows, int imageRows,
                           const PinholeCamera& camera, const RollingShutter& shutter, const Eigen::Vector3d& omega) {
  if (!shutter.active() || omega.squaredNorm() == 0.0) return;
  const std::size_t n = std::min(keysUn.size(), rows.size());
  for (std::size_t i = 0; i < n; ++i) {
    cv::Point2f& p = keysUn[i].pt;
    const double tau = shutter.rowTime(rows[i], imageRows);
    const Eigen::Vector3d b((p.x - camera.cx) / camera.fx, (p.y - camera.cy) / camera.fy, 1.0);
    const Eigen::Vector3d c = expSO3(-tau * omega) * b;
    if (c.z() <= 1e-6) continue;  // turned behind the camera: an absurd rate, keep the keypoint
    p.x = static_cast<float>(camera.fx * c.x() / c.z() + camera.cx);
    p.y = static_cast<float>(camera.fy * c.y() / c.z() + camera.cy);
  }
}

}  // namespace interpslam
