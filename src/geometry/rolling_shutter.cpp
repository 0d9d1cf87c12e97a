#include "geometry/rolling_shutter.hpp"

#include <algorithm>
#include <cmath>

#include "geometry/se3.hpp"

namespace interpslam {

void correctRollingShutter(std::vector<cv::KeyPoint>& keysUn, const std::vector<float>& rows, int imageRows,
                           const PinholeCamera& camera, const RollingShutter& shutter, const Eigen::Vector3d& omega) {
  if (!shutter.active() || omega.squaredNorm() == 0.0) return;
  const std::size_t n = std::min(keysUn.size(), rows.size());
  for (std::size_t i = 0; i < n; ++i) {
    cv::Point2f& p = keysUn[i].pt;
    const double tau = shutter.rowTime(rows[i], imageRows);
    const Eigen::Vector3d c = expSO3(-tau * omega) * camera.unproject({p.x, p.y}, 1.0);
    if (c.z() <= 1e-6) continue;  // turned behind the camera: an absurd rate, keep the keypoint
    const Eigen::Vector2d q = camera.project(c);
    p = cv::Point2f(static_cast<float>(q.x()), static_cast<float>(q.y()));
  }
}

void ReadoutEstimator::addFrame(const std::vector<Observation>& obs, const Eigen::Vector3d& omega, int imageRows,
                                const PinholeCamera& camera, double minRate) {
  if (imageRows <= 0 || omega.norm() < minRate || obs.size() < 20) return;
  Eigen::Matrix<double, 7, 7> A = Eigen::Matrix<double, 7, 7>::Zero();
  Eigen::Matrix<double, 7, 1> g = Eigen::Matrix<double, 7, 1>::Zero();
  const double huber = std::sqrt(5.991);
  for (const Observation& o : obs) {
    if (o.Xc.z() <= 1e-6) continue;
    const double iz = 1.0 / o.Xc.z();
    const Eigen::Vector2d r = o.uv - camera.project(o.Xc);
    // the projection's Jacobian in the camera frame, and in the pose (left perturbation:
    // Xc' = Xc + dtheta x Xc + dt)
    Eigen::Matrix<double, 2, 3> Jpi;
    Jpi << camera.fx * iz, 0, -camera.fx * o.Xc.x() * iz * iz, 0, camera.fy * iz, -camera.fy * o.Xc.y() * iz * iz;
    Eigen::Matrix3d skew;
    skew << 0, -o.Xc.z(), o.Xc.y(), o.Xc.z(), 0, -o.Xc.x(), -o.Xc.y(), o.Xc.x(), 0;
    Eigen::Matrix<double, 2, 7> J;
    J.block<2, 3>(0, 0) = Jpi * skew;  // -(d p / d theta) = Jpi [Xc]x, as the residual's sign
    J.block<2, 3>(0, 3) = -Jpi;
    // d uv / d readout: the bearing c of the corrected keypoint turns by -omega * (row offset / rows)
    const Eigen::Vector3d c = camera.unproject(o.uv, 1.0);
    Eigen::Matrix<double, 2, 3> Jc;
    Jc << camera.fx, 0, -camera.fx * c.x(), 0, camera.fy, -camera.fy * c.y();
    const double rowFactor = (o.row - 0.5 * (imageRows - 1)) / imageRows;
    J.block<2, 1>(0, 6) = Jc * (-omega.cross(c)) * rowFactor;
    // robust weight (Huber at the 95 % chi-square bound of 2 dof)
    const double e = std::sqrt(o.weight) * r.norm();
    const double w = o.weight * (e <= huber ? 1.0 : huber / e);
    A += w * J.transpose() * J;
    g -= w * J.transpose() * r;
  }
  const Eigen::Matrix<double, 6, 6> App = A.block<6, 6>(0, 0);
  Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(App);
  if (ldlt.info() != Eigen::Success) return;
  const Eigen::Matrix<double, 6, 1> Apl = A.block<6, 1>(0, 6);
  const double a = A(6, 6) - Apl.dot(ldlt.solve(Apl));
  const double b = g(6) - Apl.dot(ldlt.solve(g.head<6>()));
  if (!(a > 0) || !std::isfinite(a) || !std::isfinite(b)) return;
  steps_.emplace_back(b / a, a);
}

double ReadoutEstimator::estimate(double current, double maxReadout, double maxStep) const {
  if (steps_.empty()) return current;
  std::vector<std::pair<double, double>> sorted = steps_;
  std::sort(sorted.begin(), sorted.end());
  double total = 0;
  for (const auto& s : sorted) total += s.second;
  double below = 0, median = sorted.back().first;
  for (const auto& [step, information] : sorted) {
    below += information;
    if (below >= 0.5 * total) {
      median = step;
      break;
    }
  }
  return std::clamp(current + std::clamp(median, -maxStep, maxStep), 0.0, maxReadout);
}

}  // namespace interpslam
