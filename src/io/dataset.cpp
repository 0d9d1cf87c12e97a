#include "io/dataset.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/associate.hpp"
#include "util/error.hpp"
#include "util/parse.hpp"

namespace interpslam {

namespace fs = std::filesystem;

DatasetFormat parseDatasetFormat(const std::string& name) {
  if (name == "tum") return DatasetFormat::Tum;
  if (name == "kitti") return DatasetFormat::Kitti;
  if (name == "euroc") return DatasetFormat::Euroc;
  if (name == "folder") return DatasetFormat::Folder;
  throw Error("unknown dataset format '" + name + "' (expected tum, kitti, euroc or folder)");
}

std::string toString(DatasetFormat f) {
  switch (f) {
    case DatasetFormat::Tum: return "tum";
    case DatasetFormat::Kitti: return "kitti";
    case DatasetFormat::Euroc: return "euroc";
    case DatasetFormat::Folder: return "folder";
  }
  return "?";
}

DatasetReader::DatasetReader(fs::path root, DatasetFormat format, DatasetOptions opts, std::vector<Entry> entries,
                             bool hasDepth, std::optional<fs::path> groundTruth)
    : root_(std::move(root)),
      format_(format),
      opts_(opts),
      entries_(std::move(entries)),
      hasDepth_(hasDepth),
      groundTruth_(std::move(groundTruth)) {}

namespace {

struct IndexLine {
  int lineNo;
  std::vector<std::string> fields;
};

// Non-empty, non-'#' lines split into fields.
std::vector<IndexLine> readIndexFile(const fs::path& path) {
  if (!fs::is_regular_file(path)) throw Error(path.string(), "file not found");
  std::ifstream in(path);
  if (!in) throw Error(path.string(), "cannot open for reading");
  std::vector<IndexLine> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    auto t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    out.push_back({n, splitWhitespace(t)});
  }
  return out;
}

double parseStamp(const fs::path& file, const IndexLine& l, std::size_t field) {
  auto v = parseFinite(l.fields.at(field));
  if (!v) throw Error(file.string(), l.lineNo, "'" + l.fields[field] + "' is not a valid timestamp");
  return *v;
}

void checkOrder(const fs::path& file, int lineNo, double prev, double cur) {
  if (cur == prev) throw Error(file.string(), lineNo, "duplicate timestamp " + std::to_string(cur));
  if (cur < prev) throw Error(file.string(), lineNo, "timestamps not sorted");
}

fs::path existingFile(const fs::path& indexFile, int lineNo, const fs::path& p) {
  if (!fs::is_regular_file(p)) throw Error(indexFile.string(), lineNo, "referenced file not found: " + p.string());
  return p;
}

struct StampedFile {
  double t;
  fs::path path;
};

// "t path" lists (TUM rgb.txt / depth.txt)
std::vector<StampedFile> readStampedList(const fs::path& file, const fs::path& base) {
  std::vector<StampedFile> out;
  for (const auto& l : readIndexFile(file)) {
    if (l.fields.size() < 2)
      throw Error(file.string(), l.lineNo, "expected 'timestamp filename', got " + std::to_string(l.fields.size()) + " field(s)");
    double t = parseStamp(file, l, 0);
    if (!out.empty()) checkOrder(file, l.lineNo, out.back().t, t);
    out.push_back({t, existingFile(file, l.lineNo, base / l.fields[1])});
  }
  if (out.empty()) throw Error(file.string(), "no frames listed");
  return out;
}

std::unique_ptr<DatasetReader> openTum(const fs::path& root, const DatasetOptions& o) {
  std::vector<DatasetReader::Entry> entries;
  bool depth = false;
  fs::path assoc = root / "associations.txt", rgb = root / "rgb.txt", dep = root / "depth.txt";
  if (o.useDepth && fs::exists(assoc)) {
    for (const auto& l : readIndexFile(assoc)) {
      if (l.fields.size() != 4 && l.fields.size() != 2)
        throw Error(assoc.string(), l.lineNo, "expected 't_rgb rgb_file t_depth depth_file', got " +
                                                  std::to_string(l.fields.size()) + " field(s)");
      double t = parseStamp(assoc, l, 0);
      if (!entries.empty()) checkOrder(assoc, l.lineNo, entries.back().timestamp, t);
      DatasetReader::Entry e{t, existingFile(assoc, l.lineNo, root / l.fields[1]), {}};
      if (l.fields.size() == 4) {
        parseStamp(assoc, l, 2);
        e.depth = existingFile(assoc, l.lineNo, root / l.fields[3]);
      }
      entries.push_back(std::move(e));
    }
    if (entries.empty()) throw Error(assoc.string(), "no frames listed");
    depth = std::all_of(entries.begin(), entries.end(), [](const auto& e) { return !e.depth.empty(); });
    if (!depth)
      for (auto& e : entries) e.depth.clear();
  } else {
    auto images = readStampedList(rgb, root);
    if (o.useDepth && fs::exists(dep)) {
      auto depths = readStampedList(dep, root);
      std::vector<double> ta, tb;
      for (const auto& x : images) ta.push_back(x.t);
      for (const auto& x : depths) tb.push_back(x.t);
      auto pairs = associateTimestamps(ta, tb, o.maxAssociationDiff);
      if (pairs.empty())
        throw Error(dep.string(), "no depth image within " + std::to_string(o.maxAssociationDiff) +
                                      " s of any rgb image in " + rgb.string());
      for (auto [i, j] : pairs) entries.push_back({images[i].t, images[i].path, depths[j].path});
      depth = true;
    } else {
      for (auto& x : images) entries.push_back({x.t, x.path, {}});
    }
  }
  std::optional<fs::path> gt;
  if (fs::is_regular_file(root / "groundtruth.txt")) gt = root / "groundtruth.txt";
  return std::make_unique<DatasetReader>(root, DatasetFormat::Tum, o, std::move(entries), depth, gt);
}

bool isImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm" || ext == ".ppm" || ext == ".bmp" ||
         ext == ".tif" || ext == ".tiff";
}

std::vector<fs::path> listImages(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw Error(dir.string(), "image folder not found");
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && isImageFile(e.path())) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  if (out.empty()) throw Error(dir.string(), "no images found");
  return out;
}

std::unique_ptr<DatasetReader> openKitti(const fs::path& root, const DatasetOptions& o) {
  fs::path dir = root / ("image_" + std::to_string(o.kittiCamera));
  auto images = listImages(dir);
  fs::path timesFile = root / "times.txt";
  auto times = readTimestamps(timesFile);
  if (times.size() != images.size())
    throw Error(timesFile.string(), "has " + std::to_string(times.size()) + " timestamps but " + dir.string() +
                                        " has " + std::to_string(images.size()) + " images");
  std::vector<DatasetReader::Entry> entries;
  for (std::size_t i = 0; i < images.size(); ++i) entries.push_back({times[i], images[i], {}});
  std::optional<fs::path> gt;
  if (fs::is_regular_file(root / "poses.txt")) gt = root / "poses.txt";
  return std::make_unique<DatasetReader>(root, DatasetFormat::Kitti, o, std::move(entries), false, gt);
}

fs::path eurocMav(const fs::path& root) {
  if (fs::is_directory(root / "mav0")) return root / "mav0";
  return root;  // given the mav0 folder itself
}

std::unique_ptr<DatasetReader> openEuroc(const fs::path& root, const DatasetOptions& o) {
  fs::path mav = eurocMav(root);
  fs::path csv = mav / "cam0" / "data.csv";
  std::vector<DatasetReader::Entry> entries;
  for (const auto& l : readIndexFile(csv)) {
    if (l.fields.size() < 2)
      throw Error(csv.string(), l.lineNo, "expected 'timestamp_ns,filename'");
    double t = parseStamp(csv, l, 0) * 1e-9;
    if (!entries.empty()) checkOrder(csv, l.lineNo, entries.back().timestamp, t);
    entries.push_back({t, existingFile(csv, l.lineNo, mav / "cam0" / "data" / l.fields[1]), {}});
  }
  if (entries.empty()) throw Error(csv.string(), "no frames listed");
  std::optional<fs::path> gt;
  fs::path g = mav / "state_groundtruth_estimate0" / "data.csv";
  if (fs::is_regular_file(g)) gt = g;
  return std::make_unique<DatasetReader>(root, DatasetFormat::Euroc, o, std::move(entries), false, gt);
}

std::unique_ptr<DatasetReader> openFolder(const fs::path& root, const DatasetOptions& o) {
  if (!(o.fps > 0) || !std::isfinite(o.fps)) throw Error(root.string(), "folder layout needs a positive frame rate");
  auto images = listImages(root);
  std::vector<DatasetReader::Entry> entries;
  for (std::size_t i = 0; i < images.size(); ++i) entries.push_back({static_cast<double>(i) / o.fps, images[i], {}});
  std::optional<fs::path> gt;
  if (fs::is_regular_file(root / "groundtruth.txt")) gt = root / "groundtruth.txt";
  return std::make_unique<DatasetReader>(root, DatasetFormat::Folder, o, std::move(entries), false, gt);
}

}  // namespace

DatasetFormat detectDatasetFormat(const fs::path& root) {
  if (!fs::exists(root)) throw Error(root.string(), "dataset folder not found");
  if (!fs::is_directory(root)) throw Error(root.string(), "is not a folder");
  if (fs::exists(root / "rgb.txt") || fs::exists(root / "associations.txt")) return DatasetFormat::Tum;
  if (fs::exists(root / "times.txt") && fs::is_directory(root / "image_0")) return DatasetFormat::Kitti;
  if (fs::is_directory(root / "mav0") || fs::exists(root / "cam0" / "data.csv")) return DatasetFormat::Euroc;
  return DatasetFormat::Folder;
}

std::unique_ptr<DatasetReader> openDataset(const fs::path& root, std::optional<DatasetFormat> format,
                                           const DatasetOptions& opts) {
  DatasetFormat f = detectDatasetFormat(root);  // also checks that root exists
  if (format) f = *format;
  switch (f) {
    case DatasetFormat::Tum: return openTum(root, opts);
    case DatasetFormat::Kitti: return openKitti(root, opts);
    case DatasetFormat::Euroc: return openEuroc(root, opts);
    case DatasetFormat::Folder: return openFolder(root, opts);
  }
  throw Error(root.string(), "unknown dataset format");
}

namespace {

// OpenCV's codecs print their own complaint about a damaged file (libpng: "libpng error: Read
// Error") on stderr before imread returns an empty image; the reader reports the file itself in
// one line, so stderr is silenced while an image is decoded (the run loop reads images on the
// tracking thread; the other threads print nothing).
class SilencedStderr {
 public:
  SilencedStderr() {
    std::fflush(stderr);
    saved_ = ::dup(2);
    const int null = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null >= 0) ::dup2(null, 2);
    if (null >= 0) ::close(null);
  }
  ~SilencedStderr() {
    std::fflush(stderr);
    if (saved_ >= 0) {
      ::dup2(saved_, 2);
      ::close(saved_);
    }
  }
  SilencedStderr(const SilencedStderr&) = delete;
  SilencedStderr& operator=(const SilencedStderr&) = delete;

 private:
  int saved_ = -1;
};

cv::Mat readImageQuietly(const fs::path& path) {
  SilencedStderr quiet;
  try {
    return cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    return {};
  }
}

}  // namespace

FrameData DatasetReader::load(std::size_t i) const {
  const Entry& e = entries_.at(i);
  FrameData f;
  f.index = i;
  f.timestamp = e.timestamp;
  f.imagePath = e.image;
  cv::Mat img = readImageQuietly(e.image);
  if (img.empty()) throw Error(e.image.string(), "cannot read image (unreadable or not an image)");
  if (img.depth() == CV_16U) img.convertTo(img, CV_8U, 1.0 / 256.0);
  if (img.depth() != CV_8U) throw Error(e.image.string(), "unsupported image depth (expected 8 or 16 bit)");
  if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2BGR);
  if (img.channels() != 1 && img.channels() != 3)
    throw Error(e.image.string(), "unsupported channel count " + std::to_string(img.channels()));
  if (opts_.expectedWidth > 0 && opts_.expectedHeight > 0 &&
      (img.cols != opts_.expectedWidth || img.rows != opts_.expectedHeight))
    throw Error(e.image.string(), "image is " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                                      " but the settings say " + std::to_string(opts_.expectedWidth) + "x" +
                                      std::to_string(opts_.expectedHeight));
  f.image = img;
  if (!e.depth.empty() && opts_.useDepth) {
    cv::Mat d = readImageQuietly(e.depth);
    if (d.empty()) throw Error(e.depth.string(), "cannot read depth image");
    if (d.type() != CV_16UC1) throw Error(e.depth.string(), "depth image must be 16-bit single channel");
    if (d.size() != img.size())
      throw Error(e.depth.string(), "depth is " + std::to_string(d.cols) + "x" + std::to_string(d.rows) +
                                        " but the image is " + std::to_string(img.cols) + "x" +
                                        std::to_string(img.rows));
    d.convertTo(f.depth, CV_32F, 1.0 / opts_.depthMapFactor);
  }
  return f;
}

Trajectory readEurocGroundTruth(const fs::path& csv) {
  Trajectory traj;
  for (const auto& l : readIndexFile(csv)) {
    if (l.fields.size() < 8) throw Error(csv.string(), l.lineNo, "expected at least 8 fields (ns, p xyz, q wxyz)");
    double v[8];
    for (int k = 0; k < 8; ++k) {
      auto x = parseFinite(l.fields[k]);
      if (!x) throw Error(csv.string(), l.lineNo, "'" + l.fields[k] + "' is not a finite number");
      v[k] = *x;
    }
    double t = v[0] * 1e-9;
    if (!traj.empty()) checkOrder(csv, l.lineNo, traj.back().timestamp, t);
    Eigen::Quaterniond q(v[4], v[5], v[6], v[7]);
    if (q.norm() < 1e-6) throw Error(csv.string(), l.lineNo, "zero quaternion");
    traj.push_back({t, SE3::fromQuaternion(q, {v[1], v[2], v[3]})});
  }
  if (traj.empty()) throw Error(csv.string(), "no poses (empty ground truth)");
  return traj;
}

Trajectory readDatasetGroundTruth(const DatasetReader& d) {
  if (!d.groundTruthPath()) throw Error(d.root().string(), "dataset has no ground truth file");
  const fs::path& gt = *d.groundTruthPath();
  switch (d.format()) {
    case DatasetFormat::Kitti: return readKittiTrajectory(gt, d.root() / "times.txt");
    case DatasetFormat::Euroc: return readEurocGroundTruth(gt);
    default: return readTumTrajectory(gt);
  }
}

}  // namespace interpslam
