#pragma once
// Trajectories: timestamped T_wc poses. Read and written in TUM format ("t tx ty tz qx qy qz qw",
// '#' comments) and KITTI format (12 numbers of the 3x4 row-major T_wc a line, no timestamps:
// they come from a times.txt or are the line index).
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "geometry/se3.hpp"

namespace interpslam {

struct StampedPose {
  double timestamp = 0.0;
  SE3 T_wc;
};
using Trajectory = std::vector<StampedPose>;

enum class TrajectoryFormat { Tum, Kitti };
TrajectoryFormat parseTrajectoryFormat(const std::string& name);  // "tum" | "kitti"; throws Error

// Reading validates: every malformed line (wrong field count, not a number, NaN/inf, zero
// quaternion) is an Error naming file and line; timestamps must be strictly increasing; an empty
// trajectory is an Error. Quaternions are normalized.
Trajectory readTumTrajectory(const std::filesystem::path& path);
// Timestamps come from `times` (one per line, KITTI times.txt) when given, else the line index.
Trajectory readKittiTrajectory(const std::filesystem::path& path,
                               const std::optional<std::filesystem::path>& times = std::nullopt);
// Reads either format; with no format given it is detected from the first data line (8 fields:
// TUM, 12: KITTI).
Trajectory readTrajectory(const std::filesystem::path& path,
                          std::optional<TrajectoryFormat> format = std::nullopt,
                          const std::optional<std::filesystem::path>& kittiTimes = std::nullopt);

// Timestamps in a plain list (KITTI times.txt); strictly increasing, finite.
std::vector<double> readTimestamps(const std::filesystem::path& path);

// Writers are atomic (temp file then rename).
void writeTumTrajectory(const std::filesystem::path& path, const Trajectory& traj);
void writeKittiTrajectory(const std::filesystem::path& path, const Trajectory& traj);
void writeTrajectory(const std::filesystem::path& path, const Trajectory& traj, TrajectoryFormat format);
void writeTimestamps(const std::filesystem::path& path, const Trajectory& traj);

}  // namespace interpslam
