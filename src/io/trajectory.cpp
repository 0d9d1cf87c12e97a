#include "io/trajectory.hpp"

#include <cstdio>
#include <fstream>

#include "util/atomic_file.hpp"
#include "util/error.hpp"
#include "util/parse.hpp"

namespace interpslam {

namespace fs = std::filesystem;

TrajectoryFormat parseTrajectoryFormat(const std::string& name) {
  if (name == "tum") return TrajectoryFormat::Tum;
  if (name == "kitti") return TrajectoryFormat::Kitti;
  throw Error("unknown trajectory format '" + name + "' (expected tum or kitti)");
}

namespace {

struct DataLine {
  int lineNo;
  std::vector<double> values;
};

// Reads the non-comment, non-empty lines of a numeric text file; every field must be a finite number.
std::vector<DataLine> readNumericLines(const fs::path& path) {
  if (!fs::exists(path)) throw Error(path.string(), "file not found");
  if (fs::is_directory(path)) throw Error(path.string(), "is a directory, expected a file");
  std::ifstream in(path);
  if (!in) throw Error(path.string(), "cannot open for reading");
  std::vector<DataLine> out;
  std::string line;
  int lineNo = 0;
  while (std::getline(in, line)) {
    ++lineNo;
    auto t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    DataLine dl{lineNo, {}};
    for (const auto& tok : splitWhitespace(t)) {
      auto v = parseFinite(tok);
      if (!v) throw Error(path.string(), lineNo, "'" + tok + "' is not a finite number");
      dl.values.push_back(*v);
    }
    out.push_back(std::move(dl));
  }
  if (in.bad()) throw Error(path.string(), "read error");
  return out;
}

void checkIncreasing(const fs::path& path, double prev, double cur, int lineNo) {
  if (cur == prev) throw Error(path.string(), lineNo, "duplicate timestamp " + std::to_string(cur));
  if (cur < prev) throw Error(path.string(), lineNo, "timestamps not sorted (" + std::to_string(cur) +
                                                         " after " + std::to_string(prev) + ")");
}

}  // namespace

Trajectory readTumTrajectory(const fs::path& path) {
  Trajectory traj;
  for (const auto& dl : readNumericLines(path)) {
    const auto& v = dl.values;
    if (v.size() != 8)
      throw Error(path.string(), dl.lineNo,
                  "expected 8 fields 't tx ty tz qx qy qz qw', got " + std::to_string(v.size()));
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (q.norm() < 1e-6) throw Error(path.string(), dl.lineNo, "zero quaternion");
    if (!traj.empty()) checkIncreasing(path, traj.back().timestamp, v[0], dl.lineNo);
    traj.push_back({v[0], SE3::fromQuaternion(q, {v[1], v[2], v[3]})});
  }
  if (traj.empty()) throw Error(path.string(), "no poses (empty trajectory)");
  return traj;
}

std::vector<double> readTimestamps(const fs::path& path) {
  std::vector<double> ts;
  for (const auto& dl : readNumericLines(path)) {
    if (dl.values.size() != 1)
      throw Error(path.string(), dl.lineNo, "expected one timestamp, got " + std::to_string(dl.values.size()) + " fields");
    if (!ts.empty()) checkIncreasing(path, ts.back(), dl.values[0], dl.lineNo);
    ts.push_back(dl.values[0]);
  }
  if (ts.empty()) throw Error(path.string(), "no timestamps (empty file)");
  return ts;
}

Trajectory readKittiTrajectory(const fs::path& path, const std::optional<fs::path>& times) {
  std::vector<double> ts;
  if (times) ts = readTimestamps(*times);
  Trajectory traj;
  for (const auto& dl : readNumericLines(path)) {
    const auto& v = dl.values;
    if (v.size() != 12)
      throw Error(path.string(), dl.lineNo, "expected 12 fields (3x4 pose), got " + std::to_string(v.size()));
    Eigen::Matrix<double, 3, 4> M;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = v[r * 4 + c];
    if (std::abs(M.leftCols<3>().determinant() - 1.0) > 0.05)
      throw Error(path.string(), dl.lineNo, "rotation part is not a rotation (det != 1)");
    double stamp = static_cast<double>(traj.size());
    if (times) {
      if (traj.size() >= ts.size())
        throw Error(path.string(), dl.lineNo, "more poses than timestamps in " + times->string());
      stamp = ts[traj.size()];
    }
    traj.push_back({stamp, SE3::fromMatrix(M)});
  }
  if (traj.empty()) throw Error(path.string(), "no poses (empty trajectory)");
  return traj;
}

Trajectory readTrajectory(const fs::path& path, std::optional<TrajectoryFormat> format,
                          const std::optional<fs::path>& kittiTimes) {
  if (!format) {
    auto lines = readNumericLines(path);
    if (lines.empty()) throw Error(path.string(), "no poses (empty trajectory)");
    std::size_t n = lines.front().values.size();
    if (n == 8) format = TrajectoryFormat::Tum;
    else if (n == 12) format = TrajectoryFormat::Kitti;
    else
      throw Error(path.string(), lines.front().lineNo,
                  "cannot tell the format: " + std::to_string(n) + " fields (TUM has 8, KITTI 12)");
  }
  return *format == TrajectoryFormat::Tum ? readTumTrajectory(path) : readKittiTrajectory(path, kittiTimes);
}

void writeTumTrajectory(const fs::path& path, const Trajectory& traj) {
  AtomicFile f(path);
  auto& o = f.stream();
  char buf[256];
  for (const auto& p : traj) {
    Eigen::Quaterniond q = p.T_wc.quaternion();
    std::snprintf(buf, sizeof buf, "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n", p.timestamp, p.T_wc.t.x(),
                  p.T_wc.t.y(), p.T_wc.t.z(), q.x(), q.y(), q.z(), q.w());
    o << buf;
  }
  f.commit();
}

void writeKittiTrajectory(const fs::path& path, const Trajectory& traj) {
  AtomicFile f(path);
  auto& o = f.stream();
  char buf[64];
  for (const auto& p : traj) {
    auto M = p.T_wc.matrix3x4();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        std::snprintf(buf, sizeof buf, "%.9e", M(r, c));
        o << buf << ((r == 2 && c == 3) ? '\n' : ' ');
      }
  }
  f.commit();
}

void writeTrajectory(const fs::path& path, const Trajectory& traj, TrajectoryFormat format) {
  if (format == TrajectoryFormat::Tum) writeTumTrajectory(path, traj);
  else writeKittiTrajectory(path, traj);
}

void writeTimestamps(const fs::path& path, const Trajectory& traj) {
  AtomicFile f(path);
  char buf[64];
  for (const auto& p : traj) {
    std::snprintf(buf, sizeof buf, "%.6e\n", p.timestamp);
    f.stream() << buf;
  }
  f.commit();
}

}  // namespace interpslam
