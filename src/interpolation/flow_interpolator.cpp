#include "interpolation/flow_interpolator.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include "util/error.hpp"

namespace interpslam {

namespace {

constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
constexpr float kFar = 1e6f;  // z-key of pixels without depth / of hopeless consistency

void parallelRows(int rows, const auto& body) {
  tbb::parallel_for(tbb::blocked_range<int>(0, rows, 8), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) body(y);
  });
}

// Non-negative floats order like their bit patterns.
std::uint64_t makeKey(float priority, int index) {
  std::uint32_t bits;
  std::memcpy(&bits, &priority, sizeof bits);
  return (static_cast<std::uint64_t>(bits) << 32) | static_cast<std::uint32_t>(index);
}
int keyIndex(std::uint64_t key) { return static_cast<int>(key & 0xffffffffu); }

// Bilinear sample of a CV_32FC2 field, coordinates clamped to the image.
cv::Vec2f sampleFlow(const cv::Mat& f, float x, float y) {
  x = std::clamp(x, 0.f, static_cast<float>(f.cols - 1));
  y = std::clamp(y, 0.f, static_cast<float>(f.rows - 1));
  const int x0 = std::min(static_cast<int>(x), f.cols - 2 < 0 ? 0 : f.cols - 2);
  const int y0 = std::min(static_cast<int>(y), f.rows - 2 < 0 ? 0 : f.rows - 2);
  const int x1 = std::min(x0 + 1, f.cols - 1), y1 = std::min(y0 + 1, f.rows - 1);
  const float ax = x - x0, ay = y - y0;
  const cv::Vec2f* r0 = f.ptr<cv::Vec2f>(y0);
  const cv::Vec2f* r1 = f.ptr<cv::Vec2f>(y1);
  return (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x1]);
}

// Depth at (x, y) by bilinear interpolation, but only when the four neighbours all have depth and
// agree within agreeRel; else 0 (unknown). Never mixes a foreground and a background depth.
float sampleDepth(const cv::Mat& d, float x, float y, float agreeRel) {
  if (x < 0 || y < 0 || x > d.cols - 1 || y > d.rows - 1) return 0.f;
  const int x0 = std::min(static_cast<int>(x), std::max(d.cols - 2, 0));
  const int y0 = std::min(static_cast<int>(y), std::max(d.rows - 2, 0));
  const int x1 = std::min(x0 + 1, d.cols - 1), y1 = std::min(y0 + 1, d.rows - 1);
  const float v[4] = {d.at<float>(y0, x0), d.at<float>(y0, x1), d.at<float>(y1, x0), d.at<float>(y1, x1)};
  float lo = v[0], hi = v[0];
  for (float a : v) {
    if (!(a > 0.f) || !std::isfinite(a)) return 0.f;
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  if (hi - lo > agreeRel * lo) return 0.f;
  const float ax = x - x0, ay = y - y0;
  return (1 - ay) * ((1 - ax) * v[0] + ax * v[1]) + ay * ((1 - ax) * v[2] + ax * v[3]);
}

void toGrey(const cv::Mat& image, cv::Mat& grey) {
  if (image.channels() == 1)
    grey = image;
  else
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
}

cv::Mat toCv(const Eigen::Matrix3d& H) {
  cv::Mat m(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m.at<double>(r, c) = H(r, c);
  return m;
}

// out(x) = H(x + r(x)) - x (r: the residual flow between an image and the other one warped by H).
void composeWithHomography(const cv::Mat& r, const Eigen::Matrix3d& H, cv::Mat& out) {
  out.create(r.size(), CV_32FC2);
  parallelRows(r.rows, [&](int y) {
    const cv::Vec2f* rr = r.ptr<cv::Vec2f>(y);
    cv::Vec2f* o = out.ptr<cv::Vec2f>(y);
    for (int x = 0; x < r.cols; ++x) {
      const double px = x + rr[x][0], py = y + rr[x][1];
      const double w = H(2, 0) * px + H(2, 1) * py + H(2, 2);
      const double qx = (H(0, 0) * px + H(0, 1) * py + H(0, 2)) / w;
      const double qy = (H(1, 0) * px + H(1, 1) * py + H(1, 2)) / w;
      o[x] = cv::Vec2f(static_cast<float>(qx - x), static_cast<float>(qy - y));
    }
  });
}

// The flow that reaches, at the fraction `frac` of the way, where a rotation puts a pixel: x moves
// to Ht(x + frac r(x)), with r(x) = Hinv(x + F(x)) - x the residual the full flow F has beyond the
// rotation homography H; out(x) = (that position - x) / frac.
void rotationEffectiveFlow(const cv::Mat& F, const Eigen::Matrix3d& Hinv, const Eigen::Matrix3d& Ht, float frac,
                           cv::Mat& out) {
  out.create(F.size(), CV_32FC2);
  auto apply = [](const Eigen::Matrix3d& M, double x, double y, double& ox, double& oy) {
    const double w = M(2, 0) * x + M(2, 1) * y + M(2, 2);
    ox = (M(0, 0) * x + M(0, 1) * y + M(0, 2)) / w;
    oy = (M(1, 0) * x + M(1, 1) * y + M(1, 2)) / w;
  };
  parallelRows(F.rows, [&](int y) {
    const cv::Vec2f* f = F.ptr<cv::Vec2f>(y);
    cv::Vec2f* o = out.ptr<cv::Vec2f>(y);
    for (int x = 0; x < F.cols; ++x) {
      double rx, ry, px, py;
      apply(Hinv, x + f[x][0], y + f[x][1], rx, ry);  // x + r
      apply(Ht, x + frac * (rx - x), y + frac * (ry - y), px, py);
      o[x] = cv::Vec2f(static_cast<float>((px - x) / frac), static_cast<float>((py - y) / frac));
    }
  });
}

// err(x) = |a(x) + b(x + a(x))|; kFar where x + a(x) leaves the image (not visible in the other one).
void consistencyError(const cv::Mat& a, const cv::Mat& b, cv::Mat& err) {
  err.create(a.size(), CV_32F);
  parallelRows(a.rows, [&](int y) {
    const cv::Vec2f* ar = a.ptr<cv::Vec2f>(y);
    float* e = err.ptr<float>(y);
    for (int x = 0; x < a.cols; ++x) {
      const float tx = x + ar[x][0], ty = y + ar[x][1];
      if (tx < 0 || ty < 0 || tx > a.cols - 1 || ty > a.rows - 1) {
        e[x] = kFar;
        continue;
      }
      const cv::Vec2f s = ar[x] + sampleFlow(b, tx, ty);
      e[x] = std::min(std::sqrt(s[0] * s[0] + s[1] * s[1]), kFar);
    }
  });
}

// Forward splat: pixel x moves to x + scale * flow(x) and claims the 2x2 pixels around it in zbuf
// (smallest key wins: depth when given, else the forward-backward error). Serial on purpose: plain
// compare-and-store beats atomic updates from several threads here (the two splats run side by side).
void splat(const cv::Mat& flow, float scale, const cv::Mat& err, const cv::Mat& depth, std::vector<std::uint64_t>& zbuf) {
  const int W = flow.cols, H = flow.rows;
  zbuf.assign(static_cast<std::size_t>(W) * H, kEmpty);
  std::uint64_t* z = zbuf.data();
  for (int y = 0; y < H; ++y) {
    const cv::Vec2f* f = flow.ptr<cv::Vec2f>(y);
    const float* e = err.ptr<float>(y);
    const float* d = depth.empty() ? nullptr : depth.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      const float tx = x + scale * f[x][0], ty = y + scale * f[x][1];
      if (!(tx > -1.f && ty > -1.f && tx < W && ty < H)) continue;
      float priority = e[x];
      if (d) priority = (d[x] > 0.f && std::isfinite(d[x])) ? d[x] : kFar;
      const std::uint64_t key = makeKey(priority, y * W + x);
      const int bx = static_cast<int>(std::floor(tx)), by = static_cast<int>(std::floor(ty));
      const int x0 = std::max(bx, 0), x1 = std::min(bx + 1, W - 1);
      for (int yy = std::max(by, 0); yy <= std::min(by + 1, H - 1); ++yy) {
        std::uint64_t* row = z + static_cast<std::size_t>(yy) * W;
        for (int xx = x0; xx <= x1; ++xx) row[xx] = std::min(row[xx], key);
      }
    }
  }
}

float norm2(const cv::Vec2f& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1]); }

double rotationAngle(const Eigen::Matrix3d& R) {
  return std::acos(std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0));
}

}  // namespace

Eigen::Matrix3d rotationHomography(const PinholeCamera& camera, const Eigen::Matrix3d& R_10, cv::Size imageSize) {
  PinholeCamera c = camera;
  if (c.width > 0 && c.width != imageSize.width) c = c.scaled(static_cast<double>(imageSize.width) / c.width);
  const Eigen::Matrix3d K = c.K();
  return K * R_10 * K.inverse();
}

FlowInterpolator::FlowInterpolator(FlowInterpolatorOptions options) : options_(options) {
  const int p = options_.disPreset;
  if (p != cv::DISOpticalFlow::PRESET_ULTRAFAST && p != cv::DISOpticalFlow::PRESET_FAST &&
      p != cv::DISOpticalFlow::PRESET_MEDIUM)
    throw Error("flow interpolator: unknown DIS preset " + std::to_string(p));
  if (options_.workScale != 1 && options_.workScale != 2)
    throw Error("flow interpolator: workScale must be 1 or 2 (got " + std::to_string(options_.workScale) + ")");
  dis_ = cv::DISOpticalFlow::create(p);
}

std::optional<cv::Point2d> FlowInterpolator::globalShift(const std::optional<Eigen::Matrix3d>& H) {
  const cv::Size size = grey0_.size();
  // phase correlation on copies about 160 px wide (image0 first warped into view 1 by H if given)
  const int levels = std::max(0, static_cast<int>(std::floor(std::log2(std::max(size.width, size.height) / 160.0))));
  const double scale = std::ldexp(1.0, levels);
  cv::Mat a = grey0_, b = grey1_;
  for (int l = 0; l < levels; ++l) {
    cv::pyrDown(a, a);
    cv::pyrDown(b, b);
  }
  if (H) {
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    D(0, 0) = D(1, 1) = 1.0 / scale;
    cv::Mat w;
    cv::warpPerspective(a, w, toCv(D * (*H) * D.inverse()), a.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    a = w;
  }
  a.convertTo(small0_, CV_32F);
  b.convertTo(small1_, CV_32F);
  if (window_.size() != small0_.size()) cv::createHanningWindow(window_, small0_.size(), CV_32F);
  double response = 0;
  const cv::Point2d shift = cv::phaseCorrelate(small0_, small1_, window_, &response) * scale;
  if (!std::isfinite(shift.x) || !std::isfinite(shift.y) || std::hypot(shift.x, shift.y) < options_.minGlobalShift)
    return std::nullopt;
  return shift;
}

std::optional<Eigen::Matrix3d> FlowInterpolator::priorHomography(const InterpolationInput& in) {
  const cv::Size size = grey0_.size();
  priorIsRotation_ = false;
  std::optional<Eigen::Matrix3d> H;
  if (options_.useRotationHint && in.camera && in.R_10 && rotationAngle(*in.R_10) > options_.minHintAngle)
    H = rotationHomography(*in.camera, *in.R_10, size);
  if (!options_.globalShift) {
    priorIsRotation_ = H.has_value();
    return H;
  }
  // without a hint: the global shift; with one: the shift that remains after it (a hint from a
  // motion model is wrong by the whole change of motion when a turn starts or stops)
  const std::optional<cv::Point2d> shift = globalShift(H);
  if (!shift) {
    priorIsRotation_ = H.has_value();
    return H;
  }
  Eigen::Matrix3d T = Eigen::Matrix3d::Identity();  // x1 = x0 + shift
  T(0, 2) = shift->x;
  T(1, 2) = shift->y;
  return H ? Eigen::Matrix3d(T * (*H)) : T;
}

void FlowInterpolator::estimateFlows(const InterpolationInput& in, cv::Mat& f01, cv::Mat& f10) {
  flowsKey_ = 0;  // the prior is recomputed: what interpolate() kept is no longer its pair's
  toGrey(in.image0, grey0_);
  toGrey(in.image1, grey1_);
  const std::optional<Eigen::Matrix3d> prior = priorHomography(in);
  // DIS takes a flow matrix of the right size as its initial estimate: each call gets an empty one,
  // so that the flows depend on this pair alone (not on the previous call's flow, nor on the other
  // direction's)
  if (!prior) {
    f01.release();
    f10.release();
    dis_->calc(grey0_, grey1_, f01);
    dis_->calc(grey1_, grey0_, f10);
    return;
  }
  const cv::Size size = grey0_.size();
  const Eigen::Matrix3d& H = *prior;
  const Eigen::Matrix3d Hinv = H.inverse();
  // warped(x) = grey1(H x): image1 seen from view 0; the residual flow is then composed with H
  cv::warpPerspective(grey1_, warped_, toCv(H), size, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
  residual_.release();
  dis_->calc(grey0_, warped_, residual_);
  composeWithHomography(residual_, H, f01);
  cv::warpPerspective(grey0_, warped_, toCv(Hinv), size, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                      cv::BORDER_REPLICATE);
  residual_.release();
  dis_->calc(grey1_, warped_, residual_);
  composeWithHomography(residual_, Hinv, f10);
}

InterpolationOutput FlowInterpolator::interpolate(const InterpolationInput& in) {
  validateInterpolationInput(in);
  using Clock = std::chrono::steady_clock;
  const auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  const auto tStart = Clock::now();
  const int W = in.image0.cols, H = in.image0.rows;
  const int scale = options_.workScale;
  const bool half = scale == 2 && W >= 64 && H >= 64;  // tiny images: at full size
  if (!half) {
    buildMaps(in);
  } else {
    // Half size: the motion, visibility and sample positions at half the resolution (odd sizes
    // rounded up), then the positions and weights upsampled (bilinear, OpenCV's pixel-centre
    // convention) and both full-size images sampled through them.
    const cv::Size size((W + 1) / 2, (H + 1) / 2);
    if (!(in.pairKey != 0 && in.pairKey == smallKey_ && small0c_.size() == size)) {
      smallKey_ = 0;
      cv::resize(in.image0, small0c_, size, 0, 0, cv::INTER_AREA);
      cv::resize(in.image1, small1c_, size, 0, 0, cv::INTER_AREA);
      if (!in.depth0.empty()) {
        cv::resize(in.depth0, smallDepth0_, size, 0, 0, cv::INTER_NEAREST);
        cv::resize(in.depth1, smallDepth1_, size, 0, 0, cv::INTER_NEAREST);
      }
      smallKey_ = in.pairKey;
    }
    InterpolationInput work = in;
    work.image0 = small0c_;
    work.image1 = small1c_;
    if (!in.depth0.empty()) {
      work.depth0 = smallDepth0_;
      work.depth1 = smallDepth1_;
    }
    PinholeCamera sized;  // rotationHomography() scales K to the half size from the camera's size
    if (in.camera && in.camera->width <= 0) {
      sized = *in.camera;
      sized.width = W;
      sized.height = H;
      work.camera = &sized;
    }
    buildMaps(work);
  }
  const auto tCompose = Clock::now();
  if (half) {
    const cv::Size full(W, H);
    // a half-size position x is (x + 0.5) W / w - 0.5 at full size (2x + 0.5 for an even W)
    const float sx = static_cast<float>(W) / small0c_.cols, sy = static_cast<float>(H) / small0c_.rows;
    for (auto [from, to] : {std::pair{&map0_, &fullMap0_}, std::pair{&map1_, &fullMap1_}}) {
      cv::resize(*from, *to, full, 0, 0, cv::INTER_LINEAR);
      parallelRows(H, [&, to = to](int y) {
        cv::Vec2f* m = to->ptr<cv::Vec2f>(y);
        for (int x = 0; x < W; ++x) m[x] = cv::Vec2f((m[x][0] + 0.5f) * sx - 0.5f, (m[x][1] + 0.5f) * sy - 0.5f);
      });
    }
    cv::resize(weights_, fullWeights_, full, 0, 0, cv::INTER_LINEAR);
    cv::resize(holes_, fullHoles_, full, 0, 0, cv::INTER_NEAREST);
  }
  InterpolationOutput out = half ? compose(in, fullMap0_, fullMap1_, fullWeights_, fullHoles_)
                                 : compose(in, map0_, map1_, weights_, holes_);
  timings_.compose = ms(tCompose, Clock::now());
  timings_.total = ms(tStart, Clock::now());
  return out;
}

void FlowInterpolator::buildMaps(const InterpolationInput& in) {
  const int W = in.image0.cols, H = in.image0.rows;
  const float t = static_cast<float>(in.t), s = 1.f - t;
  const bool withDepth = !in.depth0.empty();
  const float cPx = static_cast<float>(options_.consistencyPx), cRel = static_cast<float>(options_.consistencyRel);
  const float sameRel = static_cast<float>(options_.depthSameRel);
  auto consistent = [&](float err, const cv::Vec2f& f) { return err <= cPx + cRel * norm2(f); };
  auto inside = [&](float x, float y) { return x >= -0.5f && y >= -0.5f && x <= W - 0.5f && y <= H - 0.5f; };

  using Clock = std::chrono::steady_clock;
  const auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  const auto tStart = Clock::now();
  const bool reuse = in.pairKey != 0 && in.pairKey == flowsKey_ && f01_.size() == in.image0.size();
  if (!reuse) {
    flowsKey_ = 0;
    estimateFlows(in, f01_, f10_);
    consistencyError(f01_, f10_, err0_);
    consistencyError(f10_, f01_, err1_);
    flowsKey_ = in.pairKey;
  }
  const auto tFlow = Clock::now();
  // where each pixel is at time t: along the flow (G = F), or, for a rotation hint, along the
  // fractional rotation plus the fraction of the residual (options().rotationMidpoint)
  const bool rotational = options_.rotationMidpoint && priorIsRotation_;
  if (rotational) {
    const Eigen::AngleAxisd aa(*in.R_10);
    const Eigen::Matrix3d R_t0 = Eigen::AngleAxisd(aa.angle() * t, aa.axis()).toRotationMatrix();
    const Eigen::Matrix3d R_t1 = R_t0 * in.R_10->transpose();
    const cv::Size size(W, H);
    const Eigen::Matrix3d H10 = rotationHomography(*in.camera, *in.R_10, size);
    rotationEffectiveFlow(f01_, H10.inverse(), rotationHomography(*in.camera, R_t0, size), t, g01_);
    rotationEffectiveFlow(f10_, H10, rotationHomography(*in.camera, R_t1, size), s, g10_);
  }
  const cv::Mat& g01m = rotational ? g01_ : f01_;
  const cv::Mat& g10m = rotational ? g10_ : f10_;
  std::vector<std::uint64_t>& z0 = z0_;
  std::vector<std::uint64_t>& z1 = z1_;
  tbb::parallel_invoke([&] { splat(g01m, t, err0_, withDepth ? in.depth0 : cv::Mat(), z0); },
                       [&] { splat(g10m, s, err1_, withDepth ? in.depth1 : cv::Mat(), z1); });
  const auto tSplat = Clock::now();

  // Per target pixel: where to sample each image, the weights, and the flow (F01 form) for holes.
  cv::Mat &map0 = map0_, &map1 = map1_, &weights = weights_, &flowT = flowT_, &holes = holes_;
  for (cv::Mat* m : {&map0, &map1, &weights, &flowT}) m->create(H, W, CV_32FC2);
  holes.create(H, W, CV_8U);
  std::atomic<bool> anyHole{false};
  const cv::Vec2f* F01 = f01_.ptr<cv::Vec2f>();
  const cv::Vec2f* F10 = f10_.ptr<cv::Vec2f>();
  const cv::Vec2f* G01 = g01m.ptr<cv::Vec2f>();
  const cv::Vec2f* G10 = g10m.ptr<cv::Vec2f>();
  const float* E0 = err0_.ptr<float>();
  const float* E1 = err1_.ptr<float>();
  parallelRows(H, [&](int y) {
    cv::Vec2f* m0 = map0.ptr<cv::Vec2f>(y);
    cv::Vec2f* m1 = map1.ptr<cv::Vec2f>(y);
    cv::Vec2f* w = weights.ptr<cv::Vec2f>(y);
    cv::Vec2f* ft = flowT.ptr<cv::Vec2f>(y);
    std::uint8_t* hole = holes.ptr<std::uint8_t>(y);
    bool rowHole = false;
    for (int x = 0; x < W; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * W + x;
      bool use0 = z0[i] != kEmpty, use1 = z1[i] != kEmpty;
      const int s0 = use0 ? keyIndex(z0[i]) : 0, s1 = use1 ? keyIndex(z1[i]) : 0;
      const cv::Vec2f f = F01[s0], g = F10[s1], gf = G01[s0], gg = G10[s1];
      if (use0 && use1) {
        bool same, prefer0;
        const float d0 = withDepth ? in.depth0.ptr<float>()[s0] : 0.f;
        const float d1 = withDepth ? in.depth1.ptr<float>()[s1] : 0.f;
        if (withDepth && (d0 > 0.f || d1 > 0.f)) {
          same = d0 > 0.f && d1 > 0.f && std::abs(d0 - d1) <= sameRel * std::min(d0, d1);
          prefer0 = d1 <= 0.f || (d0 > 0.f && d0 < d1);
        } else {
          same = norm2(f + g) <= 2.f * (cPx + cRel * norm2(f));
          prefer0 = E0[s0] <= E1[s1];
        }
        if (!same) (prefer0 ? use1 : use0) = false;
      }
      hole[x] = 0;
      // sample positions: image0 at x - t G01 (its source), image1 at that source + F01 (with G = F:
      // x + (1 - t) F01), and likewise from image1's side
      if (use0 && use1) {
        m0[x] = cv::Vec2f(x - t * gf[0], y - t * gf[1]);
        m1[x] = cv::Vec2f(x - s * gg[0], y - s * gg[1]);
        w[x] = cv::Vec2f(s, t);
        ft[x] = f;
      } else if (use0) {
        m0[x] = cv::Vec2f(x - t * gf[0], y - t * gf[1]);
        m1[x] = cv::Vec2f(x - t * gf[0] + f[0], y - t * gf[1] + f[1]);
        w[x] = cv::Vec2f(s, consistent(E0[s0], f) ? t : 0.f);
        ft[x] = f;
      } else if (use1) {
        m1[x] = cv::Vec2f(x - s * gg[0], y - s * gg[1]);
        m0[x] = cv::Vec2f(x - s * gg[0] + g[0], y - s * gg[1] + g[1]);
        w[x] = cv::Vec2f(consistent(E1[s1], g) ? s : 0.f, t);
        ft[x] = -g;
      } else {
        hole[x] = 255;
        rowHole = true;
        continue;
      }
      if (!inside(m0[x][0], m0[x][1])) w[x][0] = 0.f;
      if (!inside(m1[x][0], m1[x][1])) w[x][1] = 0.f;
    }
    if (rowHole) anyHole.store(true, std::memory_order_relaxed);
  });

  // Holes: the flow of the nearest covered pixel, both images blended.
  const auto tDecide = Clock::now();
  if (anyHole.load()) {
    cv::Mat &dist = dist_, &labels = labels_;
    cv::distanceTransform(holes, dist, labels, cv::DIST_L2, cv::DIST_MASK_3, cv::DIST_LABEL_PIXEL);
    double maxLabel = 0;
    cv::minMaxLoc(labels, nullptr, &maxLabel);
    std::vector<int> source(static_cast<std::size_t>(maxLabel) + 1, -1);
    for (int y = 0; y < H; ++y) {
      const std::uint8_t* hole = holes.ptr<std::uint8_t>(y);
      const int* l = labels.ptr<int>(y);
      for (int x = 0; x < W; ++x)
        if (!hole[x]) source[static_cast<std::size_t>(l[x])] = y * W + x;
    }
    parallelRows(H, [&](int y) {
      const std::uint8_t* hole = holes.ptr<std::uint8_t>(y);
      const int* l = labels.ptr<int>(y);
      for (int x = 0; x < W; ++x) {
        if (!hole[x]) continue;
        const int src = source[static_cast<std::size_t>(l[x])];
        const cv::Vec2f f = src >= 0 ? flowT.ptr<cv::Vec2f>()[src] : cv::Vec2f(0.f, 0.f);
        cv::Vec2f& m0 = map0.at<cv::Vec2f>(y, x);
        cv::Vec2f& m1 = map1.at<cv::Vec2f>(y, x);
        m0 = cv::Vec2f(x - t * f[0], y - t * f[1]);
        m1 = cv::Vec2f(x + s * f[0], y + s * f[1]);
        weights.at<cv::Vec2f>(y, x) = cv::Vec2f(inside(m0[0], m0[1]) ? s : 0.f, inside(m1[0], m1[1]) ? t : 0.f);
      }
    });
  }

  const auto tFill = Clock::now();
  timings_ = {reuse ? 0.0 : ms(tStart, tFlow), ms(tFlow, tSplat), ms(tSplat, tDecide), ms(tDecide, tFill), 0.0, 0.0, reuse};
}

InterpolationOutput FlowInterpolator::compose(const InterpolationInput& in, const cv::Mat& map0, const cv::Mat& map1,
                                              const cv::Mat& weights, const cv::Mat& holes) {
  const int W = in.image0.cols, H = in.image0.rows;
  const float t = static_cast<float>(in.t), s = 1.f - t;
  const bool withDepth = !in.depth0.empty();
  const float sameRel = static_cast<float>(options_.depthSameRel);
  const float agreeRel = static_cast<float>(options_.depthAgreeRel);
  cv::Mat &sample0 = sample0_, &sample1 = sample1_;
  cv::remap(in.image0, sample0, map0, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::remap(in.image1, sample1, map1, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);

  InterpolationOutput out;
  out.image.create(H, W, in.image0.type());
  if (withDepth) out.depth.create(H, W, CV_32F);
  const int channels = in.image0.channels();
  parallelRows(H, [&](int y) {
    const std::uint8_t* a = sample0.ptr<std::uint8_t>(y);
    const std::uint8_t* b = sample1.ptr<std::uint8_t>(y);
    const cv::Vec2f* w = weights.ptr<cv::Vec2f>(y);
    std::uint8_t* o = out.image.ptr<std::uint8_t>(y);
    for (int x = 0; x < W; ++x) {
      float w0 = w[x][0], w1 = w[x][1];
      if (w0 + w1 <= 0.f) w0 = s, w1 = t;  // both samples outside: the clamped blend
      const float n = 1.f / (w0 + w1);
      for (int c = 0; c < channels; ++c) {
        const int k = x * channels + c;
        o[k] = cv::saturate_cast<std::uint8_t>((w0 * a[k] + w1 * b[k]) * n);
      }
    }
    if (!withDepth) return;
    const std::uint8_t* hole = holes.ptr<std::uint8_t>(y);
    const cv::Vec2f* m0 = map0.ptr<cv::Vec2f>(y);
    const cv::Vec2f* m1 = map1.ptr<cv::Vec2f>(y);
    float* dOut = out.depth.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      dOut[x] = 0.f;
      if (hole[x]) continue;
      const float w0 = w[x][0], w1 = w[x][1];
      const float d0 = w0 > 0.f ? sampleDepth(in.depth0, m0[x][0], m0[x][1], agreeRel) : 0.f;
      const float d1 = w1 > 0.f ? sampleDepth(in.depth1, m1[x][0], m1[x][1], agreeRel) : 0.f;
      if (d0 > 0.f && d1 > 0.f)
        dOut[x] = std::abs(d0 - d1) <= sameRel * std::min(d0, d1) ? (w0 * d0 + w1 * d1) / (w0 + w1) : std::min(d0, d1);
      else
        dOut[x] = std::max(d0, d1);
    }
  });
  return out;
}

}  // namespace interpslam
