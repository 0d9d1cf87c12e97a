// interpslam interp: synthesize the frame between two images (and depth maps) with one of the
// interpolators; optionally draw the ORB matches A->B, A->MID and MID->B (the paper's Fig. 4).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "commands.hpp"
#include "features/orb_extractor.hpp"
#include "features/orb_matcher.hpp"
#include "geometry/se3.hpp"
#include "interpolation/interpolator.hpp"
#include "io/settings.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"
#include "util/parse.hpp"

namespace interpslam::cli {

namespace {

namespace fs = std::filesystem;

struct InterpArgs {
  std::string a, b, out;
  std::string interpolator = "flow";
  double t = 0.5;
  std::string depthA, depthB, depthOut;
  std::string matches;
  std::string settings;
  std::string rotation;
  std::string model;
};

cv::Mat readImage(const std::string& path, const std::string& what) {
  if (!fs::exists(path)) throw Error(path, what + ": no such file");
  cv::Mat img = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (img.empty()) throw Error(path, what + ": cannot read the image");
  if (img.depth() != CV_8U) throw Error(path, what + ": expected an 8-bit image");
  if (img.channels() == 4) cv::cvtColor(img, img, cv::COLOR_BGRA2BGR);
  if (img.channels() != 1 && img.channels() != 3) throw Error(path, what + ": expected a grey or colour image");
  return img;
}

// 16-bit PNG: value / factor metres (TUM); 32-bit float: metres.
cv::Mat readDepth(const std::string& path, const std::string& what, double factor) {
  if (!fs::exists(path)) throw Error(path, what + ": no such file");
  cv::Mat d = cv::imread(path, cv::IMREAD_ANYDEPTH);
  if (d.empty()) throw Error(path, what + ": cannot read the depth image");
  cv::Mat m;
  if (d.type() == CV_16UC1)
    d.convertTo(m, CV_32F, 1.0 / factor);
  else if (d.type() == CV_32FC1)
    m = d;
  else
    throw Error(path, what + ": expected a 16-bit PNG or a 32-bit float depth image");
  return m;
}

void writeImage(const fs::path& path, const cv::Mat& image) {
  writeViaTemp(path, [&](const fs::path& tmp) {
    try {
      return cv::imwrite(tmp.string(), image);
    } catch (const cv::Exception& e) {
      throw Error(path.string(), "cannot write the image: " + e.msg);
    }
  });
}

void checkWritable(const std::string& path, const std::string& option) {
  if (path.empty()) return;
  if (!cv::haveImageWriter(path)) throw Error(option + " " + path + ": unknown image format (use .png)");
}

Eigen::Matrix3d parseRotation(const std::string& text) {
  const Error bad("--rotation '" + text + "': expected RX,RY,RZ (R_10 as a rotation vector, radians)");
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const std::optional<double> x = parseFinite(item);
    if (!x) throw bad;
    v.push_back(*x);
  }
  if (v.size() != 3) throw bad;
  return expSO3(Eigen::Vector3d(v[0], v[1], v[2]));
}

cv::Mat toColour(const cv::Mat& img) {
  if (img.channels() == 3) return img;
  cv::Mat c;
  cv::cvtColor(img, c, cv::COLOR_GRAY2BGR);
  return c;
}

struct Pair {
  std::vector<cv::DMatch> matches;
  cv::Mat canvas;
};

Pair matchPair(const cv::Mat& i1, const OrbFeatures& f1, const cv::Mat& i2, const OrbFeatures& f2,
               const std::string& label) {
  Pair p;
  p.matches = OrbMatcher::matchBruteForce(f1.keypoints, f1.descriptors, f2.keypoints, f2.descriptors);
  cv::drawMatches(toColour(i1), f1.keypoints, toColour(i2), f2.keypoints, p.matches, p.canvas,
                  cv::Scalar(0, 255, 0), cv::Scalar(0, 0, 255), {}, cv::DrawMatchesFlags::DEFAULT);
  const std::string text = label + ": " + std::to_string(p.matches.size()) + " matches";
  const double scale = std::max(0.5, p.canvas.cols / 1280.0);
  cv::putText(p.canvas, text, {10, static_cast<int>(30 * scale)}, cv::FONT_HERSHEY_SIMPLEX, scale,
              cv::Scalar(0, 0, 0), static_cast<int>(4 * scale), cv::LINE_AA);
  cv::putText(p.canvas, text, {10, static_cast<int>(30 * scale)}, cv::FONT_HERSHEY_SIMPLEX, scale,
              cv::Scalar(255, 255, 255), static_cast<int>(std::max(1.0, 1.5 * scale)), cv::LINE_AA);
  return p;
}

int runInterp(const InterpArgs& a, const CLI::App& app) {
  if (!std::isfinite(a.t) || !(a.t > 0.0 && a.t < 1.0))
    throw Error("--t must be in (0, 1), got " + std::to_string(a.t));
  const bool depth = !a.depthA.empty() || !a.depthB.empty() || !a.depthOut.empty();
  if (depth && (a.depthA.empty() || a.depthB.empty() || a.depthOut.empty()))
    throw Error("--depth-a, --depth-b and --depth-out go together (give all three or none)");
  if (!a.rotation.empty() && a.settings.empty())
    throw Error("--rotation needs --settings (the camera for the rotation homography)");
  checkWritable(a.out, "--out");
  checkWritable(a.depthOut, "--depth-out");
  checkWritable(a.matches, "--matches");

  Settings settings;
  if (!a.settings.empty()) settings = loadSettings(a.settings);
  const double factor = settings.hasDepthMapFactor ? settings.depthMapFactor : 5000.0;

  InterpolationInput in;
  in.image0 = readImage(a.a, "image A");
  in.image1 = readImage(a.b, "image B");
  if (in.image0.size() != in.image1.size() || in.image0.type() != in.image1.type())
    throw Error(a.b, "image B is " + std::to_string(in.image1.cols) + "x" + std::to_string(in.image1.rows) + " with " +
                         std::to_string(in.image1.channels()) + " channel(s) but image A (" + a.a + ") is " +
                         std::to_string(in.image0.cols) + "x" + std::to_string(in.image0.rows) + " with " +
                         std::to_string(in.image0.channels()));
  if (depth) {
    in.depth0 = readDepth(a.depthA, "--depth-a", factor);
    in.depth1 = readDepth(a.depthB, "--depth-b", factor);
    if (in.depth0.size() != in.image0.size()) throw Error(a.depthA, "--depth-a: size differs from image A");
    if (in.depth1.size() != in.image0.size()) throw Error(a.depthB, "--depth-b: size differs from image B");
  }
  in.t = a.t;
  if (!a.settings.empty()) in.camera = &settings.camera;
  if (!a.rotation.empty()) in.R_10 = parseRotation(a.rotation);

  InterpolatorOptions options;
  options.modelPath = a.model;
  std::unique_ptr<Interpolator> interp = makeInterpolator(a.interpolator, options);
  InterpolationOutput result = interp->interpolate(in);
  writeImage(a.out, result.image);
  std::printf("interp %s: t = %.3f, %dx%d -> %s\n", interp->name().c_str(), a.t, result.image.cols, result.image.rows,
              a.out.c_str());
  if (depth) {
    cv::Mat d16;
    if (fs::path(a.depthOut).extension() == ".png" || fs::path(a.depthOut).extension() == ".PNG")
      result.depth.convertTo(d16, CV_16U, factor);
    else
      d16 = result.depth;
    writeImage(a.depthOut, d16);
    const double valid = cv::countNonZero(result.depth > 0) / static_cast<double>(result.depth.total());
    std::printf("  depth -> %s (%.1f%% of the pixels have depth)\n", a.depthOut.c_str(), 100.0 * valid);
  }
  if (app.count("--matches")) {
    OrbExtractor extractor(settings.orb);
    PinholeCamera cam = settings.camera;
    cam.dist = {0, 0, 0, 0, 0};
    const OrbFeatures fa = extractor.extract(in.image0, cam);
    const OrbFeatures fm = extractor.extract(result.image, cam);
    const OrbFeatures fb = extractor.extract(in.image1, cam);
    Pair ab = matchPair(in.image0, fa, in.image1, fb, "A -> B");
    Pair am = matchPair(in.image0, fa, result.image, fm, "A -> MID");
    Pair mb = matchPair(result.image, fm, in.image1, fb, "MID -> B");
    cv::Mat bottom, figure;
    cv::hconcat(am.canvas, mb.canvas, bottom);
    cv::Mat top(ab.canvas.rows, bottom.cols, CV_8UC3, cv::Scalar(0, 0, 0));
    ab.canvas.copyTo(top(cv::Rect((bottom.cols - ab.canvas.cols) / 2, 0, ab.canvas.cols, ab.canvas.rows)));
    cv::vconcat(top, bottom, figure);
    writeImage(a.matches, figure);
    std::printf("  ORB matches: A->B %zu, A->MID %zu, MID->B %zu -> %s\n", ab.matches.size(), am.matches.size(),
                mb.matches.size(), a.matches.c_str());
  }
  return 0;
}

}  // namespace

void addInterpCommand(CLI::App& root, Commands& cmds) {
  auto args = std::make_shared<InterpArgs>();
  auto* app = root.add_subcommand(
      "interp",
      "Synthesize the frame at time t between images A (t = 0) and B (t = 1), and its depth for RGB-D.\n"
      "Interpolators: flow (dense DIS optical flow both ways, occlusion-aware; the default), blend (cross-fade,\n"
      "the ablation baseline), sepconv (the paper's adaptive separable convolution network).");
  app->add_option("a", args->a, "first image (t = 0)")->required();
  app->add_option("b", args->b, "second image (t = 1), same size and type")->required();
  app->add_option("--out", args->out, "output image (e.g. mid.png), written atomically")->required();
  app->add_option("--interpolator", args->interpolator, "blend | flow | sepconv (default flow)");
  app->add_option("--t", args->t, "time of the output frame, in (0, 1) (default 0.5)");
  app->add_option("--depth-a", args->depthA, "depth of A: 16-bit PNG (/ DepthMapFactor, default 5000) or float");
  app->add_option("--depth-b", args->depthB, "depth of B (same format)");
  app->add_option("--depth-out", args->depthOut, "output depth (16-bit PNG x DepthMapFactor; 0 = unknown)");
  app->add_option("--matches", args->matches,
                  "also write a figure of the ORB matches A->B (top), A->MID and MID->B (bottom) and print the counts");
  app->add_option("--settings", args->settings,
                  "ORB-SLAM2 settings YAML: camera (for --rotation), DepthMapFactor, ORBextractor.*");
  app->add_option("--rotation", args->rotation,
                  "rotation hint R_10 (x_B = R_10 x_A) as a rotation vector RX,RY,RZ in radians; needs --settings");
  app->add_option("--model", args->model, "sepconv: ONNX model file (default: the shipped one)");
  cmds.push_back({app, [args, app] { return runInterp(*args, *app); }});
}

}  // namespace interpslam::cli
