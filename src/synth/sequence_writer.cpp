#include "synth/sequence_writer.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "util/atomic_file.hpp"
#include "util/error.hpp"

namespace interpslam {

namespace fs = std::filesystem;

namespace {

const char* kMarker = ".interpslam-synth";

// Known entries of a synth output (removed before a rewrite).
const char* kOwnedEntries[] = {"rgb",          "depth",     "image_0",  "rgb.txt",  "depth.txt",
                               "associations.txt", "groundtruth.txt", "times.txt", "calib.txt",
                               "poses.txt",    "settings.yaml", kMarker};

void prepareOutput(const fs::path& out) {
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out)) throw Error(out.string(), "--out exists and is not a directory");
    bool empty = fs::directory_iterator(out) == fs::directory_iterator();
    if (!empty) {
      if (!fs::exists(out / kMarker))
        throw Error(out.string(), "--out is not empty and is not a previous synth output (refusing to overwrite)");
      for (const char* name : kOwnedEntries) fs::remove_all(out / name, ec);
    }
  }
  fs::create_directories(out, ec);
  if (ec) throw Error(out.string(), "cannot create output directory: " + ec.message());
  writeFileAtomic(out / kMarker, "written by interpslam synth; this folder may be overwritten by it\n");
}

void writePng(const fs::path& path, const cv::Mat& img) {
  static const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 1};
  writeViaTemp(path, [&](const fs::path& tmp) { return cv::imwrite(tmp.string(), img, params); });
}

std::string stamp(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

}  // namespace

SequenceLayout parseSequenceLayout(const std::string& name) {
  if (name == "tum") return SequenceLayout::Tum;
  if (name == "kitti") return SequenceLayout::Kitti;
  throw Error("unknown layout '" + name + "' (expected tum or kitti)");
}

std::string sequenceLayoutName(SequenceLayout layout) { return layout == SequenceLayout::Tum ? "tum" : "kitti"; }

SequenceLayout defaultLayout(ScenarioKind kind) {
  return kind == ScenarioKind::StreetTurns ? SequenceLayout::Kitti : SequenceLayout::Tum;
}

std::string settingsYaml(const Scenario& sc, SequenceLayout layout) {
  const PinholeCamera& c = sc.camera();
  const bool tum = layout == SequenceLayout::Tum;
  const int features = sc.isStreet() ? 2000 : std::max(500, static_cast<int>(std::lround(1000.0 * c.width * c.height / (640.0 * 480.0))));
  const double bf = tum ? 40.0 * c.fx / 525.0 : c.fx * kKittiBaseline;
  std::ostringstream o;
  o.precision(10);
  o << "%YAML:1.0\n";
  o << "# interpslam synth: scenario " << sc.name() << ", seed " << sc.options().seed << ", " << c.width << "x"
    << c.height << ", " << sc.frames() << " frames, rate " << sc.rate() << " rad/frame.\n";
  o << "# Rendered pinhole camera without distortion; ground truth is exact.\n";
  o << "Camera.fx: " << c.fx << "\nCamera.fy: " << c.fy << "\nCamera.cx: " << c.cx << "\nCamera.cy: " << c.cy << "\n";
  o << "Camera.k1: 0.0\nCamera.k2: 0.0\nCamera.p1: 0.0\nCamera.p2: 0.0\nCamera.k3: 0.0\n";
  o << "Camera.width: " << c.width << "\nCamera.height: " << c.height << "\n";
  o << "Camera.fps: " << sc.fps() << ".0\n";
  o << "Camera.bf: " << bf << "\n";
  o << "Camera.RGB: 1\n";
  if (sc.options().readoutTime > 0)  // rendered with a rolling shutter: tracking corrects for it (run --readout-time 0: not)
    o << "Camera.readoutTime: " << sc.options().readoutTime << "\n";
  o << "ThDepth: " << (tum ? "40.0" : "35.0") << "\n";
  if (tum) o << "DepthMapFactor: 5000.0\n";
  o << "ORBextractor.nFeatures: " << features << "\n";
  o << "ORBextractor.scaleFactor: 1.2\nORBextractor.nLevels: 8\nORBextractor.iniThFAST: 20\nORBextractor.minThFAST: 7\n";
  return o.str();
}

SequenceSummary writeSequence(const Scenario& sc, const fs::path& out, SequenceLayout layout,
                              const std::function<void(int, int)>& progress) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  prepareOutput(out);
  const bool tum = layout == SequenceLayout::Tum;
  const int n = sc.frames();
  const double t0 = tum ? kTumStartTime : 0.0;
  std::error_code ec;
  fs::create_directories(out / (tum ? "rgb" : "image_0"), ec);
  if (tum) fs::create_directories(out / "depth", ec);
  if (ec) throw Error(out.string(), "cannot create image folders: " + ec.message());

  Trajectory gt = sc.groundTruth(t0);
  std::ostringstream rgbTxt, depthTxt, assoc;
  rgbTxt << "# color images\n# interpslam synth " << sc.name() << " seed " << sc.options().seed << "\n# timestamp filename\n";
  depthTxt << "# depth maps\n# interpslam synth " << sc.name() << " seed " << sc.options().seed << "\n# timestamp filename\n";
  double renderSeconds = 0;
  for (int i = 0; i < n; ++i) {
    auto r0 = Clock::now();
    RenderedImage img = sc.renderFrame(i);
    renderSeconds += std::chrono::duration<double>(Clock::now() - r0).count();
    if (tum) {
      const std::string t = stamp(gt[i].timestamp);
      writePng(out / "rgb" / (t + ".png"), img.colour);
      cv::Mat d16;
      // beyond 65535 / 5000 = 13.1 m the PNG cannot hold the depth: written as 0 (no depth)
      cv::Mat d = img.depth.clone();
      d.setTo(0.0f, d > 65535.0 / kDepthMapFactor);
      d.convertTo(d16, CV_16U, kDepthMapFactor);
      writePng(out / "depth" / (t + ".png"), d16);
      rgbTxt << t << " rgb/" << t << ".png\n";
      depthTxt << t << " depth/" << t << ".png\n";
      assoc << t << " rgb/" << t << ".png " << t << " depth/" << t << ".png\n";
    } else {
      char name[32];
      std::snprintf(name, sizeof name, "%06d.png", i);
      writePng(out / "image_0" / name, img.grey);
    }
    if (progress) progress(i + 1, n);
  }

  if (tum) {
    writeFileAtomic(out / "rgb.txt", rgbTxt.str());
    writeFileAtomic(out / "depth.txt", depthTxt.str());
    writeFileAtomic(out / "associations.txt", assoc.str());
    writeTumTrajectory(out / "groundtruth.txt", gt);
  } else {
    writeTimestamps(out / "times.txt", gt);
    const PinholeCamera& c = sc.camera();
    char buf[512];
    std::string calib;
    for (int k = 0; k < 2; ++k) {
      std::snprintf(buf, sizeof buf, "P%d: %.12e %.12e %.12e %.12e %.12e %.12e %.12e %.12e %.12e %.12e %.12e %.12e\n", k,
                    c.fx, 0.0, c.cx, k == 0 ? 0.0 : -c.fx * kKittiBaseline, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0);
      calib += buf;
    }
    writeFileAtomic(out / "calib.txt", calib);
    writeKittiTrajectory(out / "poses.txt", gt);
  }
  writeFileAtomic(out / "settings.yaml", settingsYaml(sc, layout));

  SequenceSummary s;
  s.out = out;
  s.layout = layout;
  s.frames = n;
  s.width = sc.camera().width;
  s.height = sc.camera().height;
  s.fps = sc.fps();
  s.seconds = n / sc.fps();
  s.renderSeconds = renderSeconds;
  s.renderFps = renderSeconds > 0 ? n / renderSeconds : 0.0;
  s.pathLength = pathLength(sc);
  auto rot = rotationPerFrame(sc);
  s.maxRotationPerFrame = rot.empty() ? 0.0 : *std::max_element(rot.begin(), rot.end());
  s.totalSeconds = std::chrono::duration<double>(Clock::now() - start).count();
  return s;
}

}  // namespace interpslam
