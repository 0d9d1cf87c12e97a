#include "interpolation/sepconv_interpolator.hpp"

#include "interpolation/onnx_check.hpp"

#include <cstdlib>
#include <filesystem>
#include <mutex>

#include <Eigen/Geometry>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/task_arena.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "interpolation/separable_conv.hpp"
#include "util/shipped_file.hpp"
#include "util/error.hpp"

namespace interpslam {
namespace fs = std::filesystem;

namespace {

constexpr const char* kDefaultModel = "sepconv-slim-k17.onnx";

// glibc returns big buffers to the kernel after each use and page-faults them in again on the next
// frame (docs/architecture.md, "sepconv on these CPUs"): keep them mapped instead. Once per process.
void keepLargeBuffersMapped() {
#if defined(__GLIBC__)
  static std::once_flag once;
  std::call_once(once, [] {
    mallopt(M_MMAP_THRESHOLD, 512 * 1024 * 1024);
    mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024);
  });
#endif
}

// CV_32FC3 (H x W) -> 3 planes, written into dst (3 x H x W).
void toPlanes(const cv::Mat& bgr, float* dst) {
  const int H = bgr.rows, W = bgr.cols;
  std::vector<cv::Mat> planes;
  for (int c = 0; c < 3; ++c) planes.emplace_back(H, W, CV_32F, dst + std::size_t(c) * H * W);
  cv::split(bgr, planes);
}

// Replicate-pads a float image (any channels) into 'planes' layout with p on each side.
void padPlanes(const cv::Mat& img, int p, std::vector<float>& dst) {
  const int C = img.channels(), H = img.rows, W = img.cols;
  std::vector<float> planes(std::size_t(C) * H * W);
  if (C == 1)
    img.copyTo(cv::Mat(H, W, CV_32F, planes.data()));
  else
    toPlanes(img, planes.data());
  dst.resize(std::size_t(C) * (H + 2 * p) * (W + 2 * p));
  replicatePad(planes.data(), C, H, W, p, dst.data());
}

}  // namespace

struct SepconvModel::Impl {
  cv::dnn::Net net;
  std::vector<std::string> outNames{"kv0", "kh0", "kv1", "kh1"};
  std::vector<cv::Mat> maps;
  cv::Mat blob;
  std::vector<float> pad0, pad1, out;
  SeparableConv conv;
  int H = 0, W = 0;

  void run(const cv::Mat& f0, const cv::Mat& f1) {
    H = f0.rows, W = f0.cols;
    const int dims[4] = {1, 6, H, W};
    blob.create(4, dims, CV_32F);
    float* b = blob.ptr<float>();
    toPlanes(f0, b);
    toPlanes(f1, b + std::size_t(3) * H * W);
    net.setInput(blob);
    net.forward(maps, outNames);
  }

  SeparableConvInput convInput(int K, int channels) const {
    SeparableConvInput in;
    in.K = K, in.channels = channels, in.height = H, in.width = W;
    in.padded0 = pad0.data(), in.padded1 = pad1.data();
    KernelMap* km[4] = {&in.kv0, &in.kh0, &in.kv1, &in.kh1};
    for (int i = 0; i < 4; ++i) *km[i] = {maps[i].ptr<float>(), maps[i].size[2], maps[i].size[3]};
    return in;
  }
};

SepconvModel::SepconvModel(const std::string& onnxPath) : impl_(std::make_unique<Impl>()), path_(onnxPath) {
  std::error_code ec;
  if (onnxPath.empty() || !fs::is_regular_file(onnxPath, ec))
    throw Error(onnxPath.empty() ? std::string("sepconv model") : onnxPath,
                "sepconv model file not found (export one with tools/export_onnx.py, see tools/README.md)");
  keepLargeBuffersMapped();
  checkOnnxTensors(onnxPath);  // OpenCV's importer trusts tensor shapes (interpolation/onnx_check.hpp)
  try {
    impl_->net = cv::dnn::readNetFromONNX(onnxPath);
  } catch (const cv::Exception& e) {
    throw Error(onnxPath, std::string("cannot load the sepconv ONNX model: ") + e.what());
  }
  if (impl_->net.empty()) throw Error(onnxPath, "cannot load the sepconv ONNX model (empty network)");
  impl_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  impl_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  // A trial run tells K and the map resolution, and catches models of the wrong kind now.
  const cv::Mat probe(64, 64, CV_32FC3, cv::Scalar::all(0.5));
  try {
    impl_->run(probe, probe);
  } catch (const cv::Exception& e) {
    throw Error(onnxPath, std::string("not a sepconv model of tools/export_onnx.py (input 'frames' 1x6xHxW, "
                                      "outputs kv0 kh0 kv1 kh1): ") + e.what());
  }
  const auto& m = impl_->maps;
  if (m.size() != 4 || m[0].dims != 4 || m[0].size[1] % 2 == 0)
    throw Error(onnxPath, "sepconv model outputs must be four 1xKxhxw kernel maps with K odd");
  K_ = m[0].size[1];
  for (const cv::Mat& map : m)
    if (map.dims != 4 || map.size[1] != K_ || map.size[2] != m[0].size[2] || map.size[3] != m[0].size[3])
      throw Error(onnxPath, "sepconv model outputs differ in shape");
  if (m[0].size[2] == 64 && m[0].size[3] == 64)
    halfRes_ = false;
  else if (m[0].size[2] == 32 && m[0].size[3] == 32)
    halfRes_ = true;
  else
    throw Error(onnxPath, "sepconv kernel maps for a 64x64 input are " + std::to_string(m[0].size[3]) + "x" +
                              std::to_string(m[0].size[2]) + " (expected 64x64 or 32x32)");
}

SepconvModel::~SepconvModel() = default;

const std::vector<cv::Mat>& SepconvModel::kernelMaps() const { return impl_->maps; }

cv::Mat SepconvModel::synthesize(const cv::Mat& frame0, const cv::Mat& frame1) {
  if (frame0.type() != CV_32FC3 || frame1.type() != CV_32FC3 || frame0.size() != frame1.size() || frame0.rows % 32 ||
      frame0.cols % 32 || frame0.empty())
    throw Error("sepconv: synthesize() needs two CV_32FC3 frames of the same size, a multiple of 32");
  Impl& d = *impl_;
  d.run(frame0, frame1);
  const int p = K_ / 2;
  padPlanes(frame0, p, d.pad0);
  padPlanes(frame1, p, d.pad1);
  d.out.resize(std::size_t(3) * d.H * d.W);
  d.conv.apply(d.convInput(K_, 3), d.out.data());
  std::vector<cv::Mat> planes;
  for (int c = 0; c < 3; ++c) planes.emplace_back(d.H, d.W, CV_32F, d.out.data() + std::size_t(c) * d.H * d.W);
  cv::Mat result;
  cv::merge(planes, result);
  return result;
}

cv::Mat SepconvModel::synthesizeDepth(const cv::Mat& depth0, const cv::Mat& depth1) {
  Impl& d = *impl_;
  if (depth0.type() != CV_32FC1 || depth1.type() != CV_32FC1 || depth0.rows != d.H || depth0.cols != d.W ||
      depth1.size() != depth0.size())
    throw Error("sepconv: synthesizeDepth() needs two CV_32F depths of the size of the last synthesize()");
  const int p = K_ / 2;
  padPlanes(depth0, p, d.pad0);
  padPlanes(depth1, p, d.pad1);
  cv::Mat out(d.H, d.W, CV_32F);
  d.conv.applyDepth(d.convInput(K_, 1), out.ptr<float>());
  return out;
}

std::string findDefaultSepconvModel() { return findShippedFile(kDefaultModel); }

SepconvInterpolator::SepconvInterpolator(const InterpolatorOptions& options) : threads_(options.threads) {
  std::string path = options.modelPath;
  if (path.empty()) {
    path = findDefaultSepconvModel();
    if (path.empty())
      throw Error(kDefaultModel, "sepconv model not found in $INTERPSLAM_MODEL_DIR, models/ beside the executable "
                                 "(../models, ../../models) or the current directory; pass its path "
                                 "(InterpolatorOptions::modelPath)");
  }
  model_ = std::make_unique<SepconvModel>(path);
}

namespace {

// Rotation-only homographies into the view rotated t of the way from camera 0 to camera 1.
struct PreAlignment {
  cv::Matx33d H0, H1;
  Eigen::Matrix3d R_t0, R_t1;
};

PreAlignment preAlignment(const PinholeCamera& cam, const Eigen::Matrix3d& R_10, double t) {
  const Eigen::AngleAxisd aa(R_10);
  PreAlignment a;
  a.R_t0 = Eigen::AngleAxisd(aa.angle() * t, aa.axis()).toRotationMatrix();
  a.R_t1 = a.R_t0 * R_10.transpose();
  const Eigen::Matrix3d K = cam.K(), Kinv = K.inverse();
  const Eigen::Matrix3d H0 = K * a.R_t0 * Kinv, H1 = K * a.R_t1 * Kinv;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a.H0(r, c) = H0(r, c), a.H1(r, c) = H1(r, c);
  return a;
}

// Depth seen from the rotated camera: z' = z * (R K^-1 [x y 1]^T).z, then nearest-neighbour warp.
cv::Mat warpDepth(const cv::Mat& depth, const PinholeCamera& cam, const Eigen::Matrix3d& R, const cv::Matx33d& H) {
  cv::Mat z(depth.size(), CV_32F);
  const Eigen::RowVector3d r3 = R.row(2) * cam.K().inverse();
  for (int y = 0; y < depth.rows; ++y) {
    const float* s = depth.ptr<float>(y);
    float* o = z.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) o[x] = s[x] > 0.f ? float(s[x] * (r3(0) * x + r3(1) * y + r3(2))) : 0.f;
  }
  cv::Mat out;
  cv::warpPerspective(z, out, H, depth.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, 0);
  return out;
}

}  // namespace

InterpolationOutput SepconvInterpolator::interpolate(const InterpolationInput& in) {
  validateInterpolationInput(in);
  const bool grey = in.image0.type() == CV_8UC1;
  const bool withDepth = !in.depth0.empty();
  cv::Mat f0, f1;
  for (auto [src, dst] : {std::pair{&in.image0, &f0}, std::pair{&in.image1, &f1}}) {
    cv::Mat bgr;
    if (grey)
      cv::cvtColor(*src, bgr, cv::COLOR_GRAY2BGR);
    else
      bgr = *src;
    bgr.convertTo(*dst, CV_32FC3, 1.0 / 255.0);
  }
  cv::Mat d0 = in.depth0, d1 = in.depth1;

  const bool align = in.camera != nullptr && in.R_10.has_value();
  if (align) {
    const PreAlignment a = preAlignment(*in.camera, *in.R_10, in.t);
    cv::Mat w0, w1, m0, m1;
    cv::warpPerspective(f0, w0, a.H0, f0.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    cv::warpPerspective(f1, w1, a.H1, f1.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    const cv::Mat ones(f0.size(), CV_32F, cv::Scalar(1));
    cv::warpPerspective(ones, m0, a.H0, f0.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    cv::warpPerspective(ones, m1, a.H1, f1.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
    const cv::Mat valid0 = m0 > 0.999f, valid1 = m1 > 0.999f;
    const cv::Mat w0orig = w0.clone();
    w1.copyTo(w0, ~valid0 & valid1);
    w0orig.copyTo(w1, ~valid1 & valid0);
    f0 = w0, f1 = w1;
    if (withDepth) {
      d0 = warpDepth(in.depth0, *in.camera, a.R_t0, a.H0);
      d1 = warpDepth(in.depth1, *in.camera, a.R_t1, a.H1);
    }
  }

  // Pad right/bottom to a multiple of 32 (replicate), run, crop.
  const int H = f0.rows, W = f0.cols;
  const int Hn = (H + 31) / 32 * 32, Wn = (W + 31) / 32 * 32;
  auto padTo = [&](const cv::Mat& m) {
    if (Hn == H && Wn == W) return m;
    cv::Mat p;
    cv::copyMakeBorder(m, p, 0, Hn - H, 0, Wn - W, cv::BORDER_REPLICATE);
    return p;
  };
  InterpolationOutput out;
  auto work = [&] {
    cv::Mat mid = model_->synthesize(padTo(f0), padTo(f1))(cv::Rect(0, 0, W, H));
    cv::Mat img8;
    mid.convertTo(img8, CV_8UC3, 255.0);
    if (grey)
      cv::cvtColor(img8, out.image, cv::COLOR_BGR2GRAY);
    else
      out.image = img8;
    if (withDepth) out.depth = model_->synthesizeDepth(padTo(d0), padTo(d1))(cv::Rect(0, 0, W, H)).clone();
  };
  if (threads_ > 0) {
    tbb::task_arena arena(threads_);
    arena.execute(work);
  } else {
    work();
  }
  return out;
}

std::unique_ptr<Interpolator> makeSepconvInterpolator(const InterpolatorOptions& options) {
  return std::make_unique<SepconvInterpolator>(options);
}

}  // namespace interpslam
