#include "fuzz_targets.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "io/dataset.hpp"
#include "io/settings.hpp"
#include "interpolation/sepconv_interpolator.hpp"
#include "io/trajectory.hpp"
#include "util/error.hpp"
#include "vocabulary/vocabulary.hpp"

namespace fs = std::filesystem;

namespace interpslam::fuzz {
namespace {

// A folder of this process's own, made once (the fuzzer calls a target millions of times) and
// removed at exit.
struct WorkDir {
  fs::path path = fs::temp_directory_path() / ("interpslam-fuzz-" + std::to_string(::getpid()));
  WorkDir() { fs::create_directories(path); }
  ~WorkDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

const fs::path& workDir() {
  static const WorkDir dir;
  return dir.path;
}

void writeBytes(const fs::path& path, const std::uint8_t* data, std::size_t size) {
  fs::create_directories(path.parent_path());
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

void writeText(const fs::path& path, const std::string& text) {
  writeBytes(path, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

// Runs f; interpslam::Error is the expected answer to bad input, anything else a bug.
template <class F>
bool expectErrorOnly(const char* target, F&& f) {
  try {
    f();
    return true;
  } catch (const Error&) {
    return false;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz %s: not an interpslam::Error: %s\n", target, e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "fuzz %s: unknown exception\n", target);
    std::abort();
  }
}

}  // namespace

bool settingsYaml(const std::uint8_t* data, std::size_t size) {
  const fs::path p = workDir() / "settings.yaml";
  writeBytes(p, data, size);
  return expectErrorOnly("settings", [&] { (void)loadSettings(p); });
}

bool trajectory(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return false;
  const int kind = data[0] % 4;
  const fs::path p = workDir() / "trajectory.txt";
  writeBytes(p, data + 1, size - 1);
  return expectErrorOnly("trajectory", [&] {
    switch (kind) {
      case 0: (void)readTumTrajectory(p); break;
      case 1: (void)readKittiTrajectory(p); break;
      case 2: (void)readTimestamps(p); break;
      default: (void)readEurocGroundTruth(p); break;
    }
  });
}

bool datasetIndex(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return false;
  const int kind = data[0] % 5;
  const fs::path root = workDir() / "dataset";
  // the valid layout: two 8x8 frames (colour and 16-bit depth)
  static const bool made = [&] {
    const cv::Mat grey(8, 8, CV_8UC1, cv::Scalar(128)), depth(8, 8, CV_16UC1, cv::Scalar(5000));
    for (const char* dir : {"rgb", "depth", "image_0", "mav0/cam0/data"}) fs::create_directories(root / dir);
    for (int i = 0; i < 2; ++i) {
      cv::imwrite((root / "rgb" / (std::to_string(i) + ".png")).string(), grey);
      cv::imwrite((root / "depth" / (std::to_string(i) + ".png")).string(), depth);
      cv::imwrite((root / "image_0" / ("00000" + std::to_string(i) + ".png")).string(), grey);
      cv::imwrite((root / "mav0/cam0/data" / (std::to_string(i) + ".png")).string(), grey);
    }
    return true;
  }();
  (void)made;
  const std::string rgb = "0.0 rgb/0.png\n0.1 rgb/1.png\n", depth = "0.0 depth/0.png\n0.1 depth/1.png\n";
  const std::string assoc = "0.0 rgb/0.png 0.0 depth/0.png\n0.1 rgb/1.png 0.1 depth/1.png\n";
  writeText(root / "rgb.txt", rgb);
  writeText(root / "depth.txt", depth);
  writeText(root / "times.txt", "0.0\n0.1\n");
  writeText(root / "mav0/cam0/data.csv", "#timestamp [ns],filename\n0,0.png\n100000000,1.png\n");
  fs::remove(root / "associations.txt");
  const std::uint8_t* body = data + 1;
  const std::size_t n = size - 1;
  std::optional<DatasetFormat> format;
  switch (kind) {
    case 0: writeBytes(root / "rgb.txt", body, n); format = DatasetFormat::Tum; break;
    case 1: writeBytes(root / "depth.txt", body, n); format = DatasetFormat::Tum; break;
    case 2: writeBytes(root / "associations.txt", body, n); format = DatasetFormat::Tum; break;
    case 3: writeBytes(root / "times.txt", body, n); format = DatasetFormat::Kitti; break;
    default: writeBytes(root / "mav0/cam0/data.csv", body, n); format = DatasetFormat::Euroc; break;
  }
  return expectErrorOnly("dataset", [&] {
    DatasetOptions o;
    o.useDepth = true;
    auto d = openDataset(root, format, o);
    for (std::size_t i = 0; i < std::min<std::size_t>(d->size(), 4); ++i) (void)d->load(i);
  });
}

bool vocabulary(const std::uint8_t* data, std::size_t size) {
  const fs::path p = workDir() / "vocabulary.voc";
  writeBytes(p, data, size);
  return expectErrorOnly("vocabulary", [&] { (void)Vocabulary::load(p); });
}

bool sepconvModel(const std::uint8_t* data, std::size_t size) {
  const fs::path p = workDir() / "model.onnx";
  writeBytes(p, data, size);
  return expectErrorOnly("model", [&] { SepconvModel m(p.string()); });
}

const std::vector<NamedTarget>& targets() {
  static const std::vector<NamedTarget> all = {{"settings", settingsYaml},
                                               {"trajectory", trajectory},
                                               {"dataset", datasetIndex},
                                               {"vocabulary", vocabulary},
                                               {"model", sepconvModel}};
  return all;
}

}  // namespace interpslam::fuzz
