#pragma once
// Dataset readers: each yields timestamped frames lazily (an image is read only when asked for).
// Layouts: TUM RGB-D, KITTI odometry, EuRoC MAV, and a plain folder of images at a frame rate.
// Opening checks the index files (timestamps strictly increasing, referenced files present) so
// that bad input is reported before any work starts; load() checks each image (readable, size).
#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "io/trajectory.hpp"

namespace interpslam {

enum class DatasetFormat { Tum, Kitti, Euroc, Folder };
DatasetFormat parseDatasetFormat(const std::string& name);  // tum|kitti|euroc|folder; throws Error
std::string toString(DatasetFormat f);

struct FrameData {
  std::size_t index = 0;
  double timestamp = 0.0;
  cv::Mat image;  // as stored: CV_8UC3 (BGR, as OpenCV reads) or CV_8UC1
  cv::Mat depth;  // CV_32F metres (0 = no depth); empty when the dataset has none
  std::filesystem::path imagePath;
};

struct DatasetOptions {
  double depthMapFactor = 5000.0;   // TUM depth PNG value per metre
  int expectedWidth = 0;            // when > 0, images of another size are an error
  int expectedHeight = 0;
  double fps = 30.0;                // folder layout: timestamps are index / fps
  int kittiCamera = 0;              // image_0 (left) or image_1
  double maxAssociationDiff = 0.02; // TUM rgb/depth association window (s)
  bool useDepth = true;             // false: monocular, depth is not read
};

class DatasetReader {
 public:
  struct Entry {
    double timestamp;
    std::filesystem::path image;
    std::filesystem::path depth;  // empty when none
  };
  DatasetReader(std::filesystem::path root, DatasetFormat format, DatasetOptions opts, std::vector<Entry> entries,
                bool hasDepth, std::optional<std::filesystem::path> groundTruth);

  std::size_t size() const { return entries_.size(); }
  double timestamp(std::size_t i) const { return entries_.at(i).timestamp; }
  const Entry& entry(std::size_t i) const { return entries_.at(i); }
  bool hasDepth() const { return hasDepth_; }
  const std::filesystem::path& root() const { return root_; }
  DatasetFormat format() const { return format_; }
  // Ground-truth file in the layout's own place, if present (TUM groundtruth.txt, KITTI poses.txt,
  // EuRoC state_groundtruth_estimate0/data.csv).
  const std::optional<std::filesystem::path>& groundTruthPath() const { return groundTruth_; }
  // Reads frame i; throws Error naming the file for an unreadable image or a wrong size.
  FrameData load(std::size_t i) const;

 private:
  std::filesystem::path root_;
  DatasetFormat format_;
  DatasetOptions opts_;
  std::vector<Entry> entries_;
  bool hasDepth_ = false;
  std::optional<std::filesystem::path> groundTruth_;
};

// Guesses the layout from the files present (rgb.txt / associations.txt: TUM; times.txt + image_0:
// KITTI; mav0/: EuRoC; otherwise a folder of images). Throws Error when the path does not exist.
DatasetFormat detectDatasetFormat(const std::filesystem::path& root);

std::unique_ptr<DatasetReader> openDataset(const std::filesystem::path& root,
                                           std::optional<DatasetFormat> format = std::nullopt,
                                           const DatasetOptions& opts = {});

// Reads the ground truth of an opened dataset in its own format (TUM, KITTI poses.txt with the
// dataset's timestamps, EuRoC csv). Throws Error when the dataset has none.
Trajectory readDatasetGroundTruth(const DatasetReader& dataset);

// EuRoC ground truth (state_groundtruth_estimate0/data.csv: ns, p xyz, q wxyz, ...) as a trajectory
// of the body (IMU) frame in seconds; written out by callers in TUM format.
Trajectory readEurocGroundTruth(const std::filesystem::path& csv);

}  // namespace interpslam
