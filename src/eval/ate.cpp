#include "eval/ate.hpp"

#include <cstdio>
#include <numbers>

#include "util/error.hpp"

namespace interpslam {

AlignMode parseAlignMode(const std::string& name) {
  if (name == "se3") return AlignMode::Se3;
  if (name == "sim3") return AlignMode::Sim3;
  if (name == "none") return AlignMode::None;
  throw Error("unknown alignment '" + name + "' (expected se3, sim3 or none)");
}

const char* alignModeName(AlignMode mode) {
  switch (mode) {
    case AlignMode::Se3: return "se3";
    case AlignMode::Sim3: return "sim3";
    case AlignMode::None: return "none";
  }
  return "?";
}

Trajectory applySimilarity(const Similarity& S, const Trajectory& traj) {
  Trajectory out;
  out.reserve(traj.size());
  for (const auto& p : traj) out.push_back({p.timestamp, SE3(S.R * p.T_wc.R, S * p.T_wc.t)});
  return out;
}

AteResult computeAte(const Trajectory& gt, const Trajectory& est, const std::vector<Association>& matches,
                     AlignMode mode) {
  if (matches.empty()) throw Error("ATE: no associated pose pairs between ground truth and estimate");
  AteResult r;
  r.mode = mode;
  r.matches = matches;
  std::vector<Eigen::Vector3d> src, dst;
  src.reserve(matches.size());
  dst.reserve(matches.size());
  for (const auto& m : matches) {
    if (m.first >= gt.size() || m.second >= est.size()) throw Error("ATE: association index out of range");
    dst.push_back(gt[m.first].T_wc.t);
    src.push_back(est[m.second].T_wc.t);
  }
  if (mode != AlignMode::None) r.alignment = alignUmeyama(src, dst, mode == AlignMode::Sim3);
  r.scale = r.alignment.scale;
  r.alignedEstimate = applySimilarity(r.alignment, est);
  r.errors.reserve(matches.size());
  r.timestamps.reserve(matches.size());
  for (std::size_t k = 0; k < matches.size(); ++k) {
    r.errors.push_back((dst[k] - r.alignment * src[k]).norm());
    r.timestamps.push_back(gt[matches[k].first].timestamp);
    const Eigen::Matrix3d E = gt[matches[k].first].T_wc.R.transpose() * r.alignment.R * est[matches[k].second].T_wc.R;
    r.rotationErrorsDeg.push_back(rotationAngle(E) * 180.0 / std::numbers::pi);
  }
  r.stats = computeErrorStats(r.errors);
  r.rotationDeg = computeErrorStats(r.rotationErrorsDeg);
  return r;
}

AteResult computeAte(const Trajectory& gt, const Trajectory& est, AlignMode mode, double maxDiff) {
  auto matches = associate(gt, est, maxDiff);
  if (matches.empty() && !gt.empty() && !est.empty()) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "no timestamps match within max-diff %g s (ground truth %.6f..%.6f, estimate %.6f..%.6f)",
                  maxDiff, gt.front().timestamp, gt.back().timestamp, est.front().timestamp,
                  est.back().timestamp);
    throw Error(buf);
  }
  return computeAte(gt, est, matches, mode);
}

}  // namespace interpslam
