#include "features/orb_extractor.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include "util/error.hpp"
#include "util/splitmix64.hpp"

namespace interpslam {

namespace {

// Approximately N(0, 1): Irwin-Hall sum of 12 uniforms. Only additions, so it is bit-identical
// everywhere (no libm).
double gaussian(SplitMix64& rng) {
  double s = 0.0;
  for (int i = 0; i < 12; ++i) s += rng.uniform();
  return s - 6.0;
}

std::array<OrbTestPair, 256> makePattern() {
  // BRIEF's G II: both points i.i.d. Gaussian around the centre, sigma^2 = S^2 / 25 (S = 31).
  constexpr double kSigma = 31.0 / 5.0;
  constexpr int kRadius2 = OrbExtractor::kHalfPatch * OrbExtractor::kHalfPatch;
  SplitMix64 rng{0x0B5EED5EEDull};
  auto roundHalfAway = [](double v) { return static_cast<int>(v < 0 ? v - 0.5 : v + 0.5); };
  auto drawPoint = [&](int& x, int& y) {
    for (;;) {
      x = roundHalfAway(kSigma * gaussian(rng));
      y = roundHalfAway(kSigma * gaussian(rng));
      if (x * x + y * y <= kRadius2) return;
    }
  };
  std::array<OrbTestPair, 256> pattern{};
  for (auto& p : pattern) {
    int x1, y1, x2, y2;
    do {
      drawPoint(x1, y1);
      drawPoint(x2, y2);
    } while (x1 == x2 && y1 == y2);
    p = {static_cast<int8_t>(x1), static_cast<int8_t>(y1), static_cast<int8_t>(x2), static_cast<int8_t>(y2)};
  }
  return pattern;
}

// Pattern as float coordinates, laid out for the descriptor loop: 512 points, pair i = (2i, 2i+1).
struct PatternFloats {
  alignas(32) float x[512];
  alignas(32) float y[512];
};

const PatternFloats& patternFloats() {
  static const PatternFloats pf = [] {
    PatternFloats p{};
    const auto& pat = orbPattern();
    for (int i = 0; i < 256; ++i) {
      p.x[2 * i] = pat[i].x1;
      p.y[2 * i] = pat[i].y1;
      p.x[2 * i + 1] = pat[i].x2;
      p.y[2 * i + 1] = pat[i].y2;
    }
    return p;
  }();
  return pf;
}

// Intensity-centroid angle (degrees, [0, 360)) of the circular patch around (x, y).
float centroidAngle(const cv::Mat& img, int x, int y, const std::vector<int>& umax) {
  const int r = OrbExtractor::kHalfPatch;
  const uint8_t* c = img.ptr<uint8_t>(y) + x;
  const ptrdiff_t step = static_cast<ptrdiff_t>(img.step1());
  int m10 = 0, m01 = 0;
  for (int u = -r; u <= r; ++u) m10 += u * c[u];
  for (int v = 1; v <= r; ++v) {
    const uint8_t* up = c - v * step;
    const uint8_t* dn = c + v * step;
    int sumDiff = 0;  // sum of (below - above), weighted by v below
    const int d = umax[v];
    for (int u = -d; u <= d; ++u) {
      const int a = up[u], b = dn[u];
      m10 += u * (a + b);
      sumDiff += b - a;
    }
    m01 += v * sumDiff;
  }
  float angle = cv::fastAtan2(static_cast<float>(m01), static_cast<float>(m10));
  if (angle >= 360.f) angle -= 360.f;
  return angle;
}

inline int roundHalfAwayF(float v) { return static_cast<int>(v + (v >= 0.f ? 0.5f : -0.5f)); }

// 256-bit steered BRIEF of the blurred level image at (x, y) with angle (degrees).
void steeredBrief(const cv::Mat& img, int x, int y, float angleDeg, uint8_t* out) {
  const PatternFloats& pf = patternFloats();
  const float a = angleDeg * static_cast<float>(CV_PI / 180.0);
  const float cs = std::cos(a), sn = std::sin(a);
  const ptrdiff_t step = static_cast<ptrdiff_t>(img.step1());
  alignas(32) int off[512];
  for (int i = 0; i < 512; ++i) {
    const int col = roundHalfAwayF(pf.x[i] * cs - pf.y[i] * sn);
    const int row = roundHalfAwayF(pf.x[i] * sn + pf.y[i] * cs);
    off[i] = row * static_cast<int>(step) + col;
  }
  const uint8_t* c = img.ptr<uint8_t>(y) + x;
  for (int byte = 0; byte < 32; ++byte) {
    const int* o = off + byte * 16;
    uint8_t v = 0;
    for (int bit = 0; bit < 8; ++bit) v |= static_cast<uint8_t>((c[o[2 * bit]] < c[o[2 * bit + 1]]) << bit);
    out[byte] = v;
  }
}

}  // namespace

const std::array<OrbTestPair, 256>& orbPattern() {
  static const std::array<OrbTestPair, 256> pattern = makePattern();
  return pattern;
}

OrbExtractor::OrbExtractor(const OrbSettings& s) : settings_(s) {
  if (s.nFeatures < 1) throw Error("ORBextractor.nFeatures must be >= 1, got " + std::to_string(s.nFeatures));
  if (s.nLevels < 1) throw Error("ORBextractor.nLevels must be >= 1, got " + std::to_string(s.nLevels));
  if (s.nLevels > 1 && !(s.scaleFactor > 1.0))
    throw Error("ORBextractor.scaleFactor must be > 1, got " + std::to_string(s.scaleFactor));
  if (s.iniThFAST < 1 || s.iniThFAST > 255 || s.minThFAST < 1 || s.minThFAST > 255)
    throw Error("ORBextractor.iniThFAST/minThFAST must be in [1, 255]");

  const int n = s.nLevels;
  scale_.resize(n);
  invScale_.resize(n);
  sigma2_.resize(n);
  invSigma2_.resize(n);
  scale_[0] = 1.f;
  for (int i = 1; i < n; ++i) scale_[i] = scale_[i - 1] * static_cast<float>(s.scaleFactor);
  for (int i = 0; i < n; ++i) {
    sigma2_[i] = scale_[i] * scale_[i];
    invScale_[i] = 1.f / scale_[i];
    invSigma2_[i] = 1.f / sigma2_[i];
  }

  // Geometric share per level: n_l proportional to (1 / scaleFactor)^l; the last level takes the rest.
  featuresPerLevel_.assign(n, 0);
  const double f = n > 1 ? 1.0 / s.scaleFactor : 1.0;
  double perLevel = n > 1 ? s.nFeatures * (1.0 - f) / (1.0 - std::pow(f, n)) : s.nFeatures;
  int assigned = 0;
  for (int i = 0; i < n - 1; ++i) {
    featuresPerLevel_[i] = static_cast<int>(std::lround(perLevel));
    assigned += featuresPerLevel_[i];
    perLevel *= f;
  }
  featuresPerLevel_[n - 1] = std::max(s.nFeatures - assigned, 0);

  // Circular patch of radius 15: row v spans |u| <= umax[v] with u^2 + v^2 <= (r + 0.5)^2. The set is
  // symmetric under swapping u and v, so a 90 degree rotation maps the patch onto itself.
  const int r = kHalfPatch;
  umax_.resize(r + 1);
  for (int v = 0; v <= r; ++v) {
    int u = 0;
    while ((u + 1) * (u + 1) + v * v <= r * r + r) ++u;
    umax_[v] = u;
  }

  pyramid_.resize(n);
  work_.resize(n);
}

void OrbExtractor::buildPyramid(const cv::Mat& grey) {
  pyramid_[0] = grey;
  for (int l = 1; l < levels(); ++l) {
    const cv::Size sz(static_cast<int>(std::lround(grey.cols * invScale_[l])),
                      static_cast<int>(std::lround(grey.rows * invScale_[l])));
    if (sz.width < 1 || sz.height < 1) {
      pyramid_[l].release();
      continue;
    }
    const cv::Mat& prev = pyramid_[l - 1];
    if (prev.empty()) {
      pyramid_[l].release();
      continue;
    }
    // resize() reuses the level's buffer when its size did not change.
    cv::resize(prev, pyramid_[l], sz, 0, 0, cv::INTER_LINEAR);
  }
}

// FAST with iniThFAST on the level's interior, then minThFAST in the ~30 px cells that got nothing.
void OrbExtractor::detect(int level, LevelWork& w) const {
  const cv::Mat& img = pyramid_[level];
  w.candidates.clear();
  const int e = kEdgeThreshold;
  const int dw = img.cols - 2 * e, dh = img.rows - 2 * e;  // detection region [e, cols - e)
  if (dw <= 0 || dh <= 0) return;

  // FAST needs 3 pixels around a candidate: give it a 3 px margin so detections cover the region.
  const cv::Rect region(e - 3, e - 3, dw + 6, dh + 6);
  cv::FAST(img(region), w.candidates, settings_.iniThFAST, true);
  const float ox = static_cast<float>(region.x), oy = static_cast<float>(region.y);
  for (auto& kp : w.candidates) {
    kp.pt.x += ox;
    kp.pt.y += oy;
  }

  const int nCols = std::max(1, dw / kCellSize), nRows = std::max(1, dh / kCellSize);
  const int cw = (dw + nCols - 1) / nCols, ch = (dh + nRows - 1) / nRows;
  w.cellOccupied.assign(static_cast<size_t>(nCols) * nRows, 0);
  for (const auto& kp : w.candidates) {
    const int cx = std::min((static_cast<int>(kp.pt.x) - e) / cw, nCols - 1);
    const int cy = std::min((static_cast<int>(kp.pt.y) - e) / ch, nRows - 1);
    w.cellOccupied[static_cast<size_t>(cy) * nCols + cx] = 1;
  }
  if (settings_.minThFAST >= settings_.iniThFAST) return;
  for (int cy = 0; cy < nRows; ++cy) {
    for (int cx = 0; cx < nCols; ++cx) {
      if (w.cellOccupied[static_cast<size_t>(cy) * nCols + cx]) continue;
      const int x0 = e + cx * cw, y0 = e + cy * ch;
      const int x1 = std::min(x0 + cw, e + dw), y1 = std::min(y0 + ch, e + dh);
      if (x1 <= x0 || y1 <= y0) continue;
      const cv::Rect cell(x0 - 3, y0 - 3, x1 - x0 + 6, y1 - y0 + 6);
      cv::FAST(img(cell), w.cellScratch, settings_.minThFAST, true);
      for (auto kp : w.cellScratch) {
        kp.pt.x += static_cast<float>(cell.x);
        kp.pt.y += static_cast<float>(cell.y);
        w.candidates.push_back(kp);
      }
    }
  }
}

// Quadtree distribution: split nodes breadth-first until there are as many nodes as the level's
// target (the last round splits the most populated nodes first), then keep the strongest keypoint
// of each node.
void OrbExtractor::distribute(int level, LevelWork& w) const {
  const int target = featuresPerLevel_[level];
  auto& cand = w.candidates;
  w.keypoints.clear();
  if (cand.empty() || target <= 0) return;
  const auto& img = pyramid_[level];
  const float minX = kEdgeThreshold, minY = kEdgeThreshold;
  const float maxX = static_cast<float>(img.cols - kEdgeThreshold);
  const float maxY = static_cast<float>(img.rows - kEdgeThreshold);

  w.order.resize(cand.size());
  std::iota(w.order.begin(), w.order.end(), 0);
  int* order = w.order.data();

  auto& nodes = w.nodes;
  auto& next = w.next;
  nodes.clear();

  // Root nodes: about square, side by side along the longer axis.
  const float width = maxX - minX, height = maxY - minY;
  const int nIni = std::max(1, static_cast<int>(std::lround(width / height)));
  const float hx = width / nIni;
  {
    int begin = 0;
    for (int i = 0; i < nIni; ++i) {
      const float x1 = (i == nIni - 1) ? maxX + 1.f : minX + hx * (i + 1);
      int* mid = std::partition(order + begin, order + cand.size(),
                                [&](int k) { return cand[k].pt.x < x1; });
      const int end = static_cast<int>(mid - order);
      if (end > begin) nodes.push_back({minX + hx * i, minY, x1, maxY + 1.f, begin, end});
      begin = end;
    }
  }

  auto splittable = [](const QuadNode& n) { return n.count() > 1 && (n.x1 - n.x0) > 1.f; };
  // Appends the non-empty children of n to out.
  auto split = [&](const QuadNode& n, std::vector<QuadNode>& out) {
    const float mx = 0.5f * (n.x0 + n.x1), my = 0.5f * (n.y0 + n.y1);
    int* b = order + n.begin;
    int* e = order + n.end;
    int* xm = std::partition(b, e, [&](int k) { return cand[k].pt.x < mx; });
    int* ym1 = std::partition(b, xm, [&](int k) { return cand[k].pt.y < my; });
    int* ym2 = std::partition(xm, e, [&](int k) { return cand[k].pt.y < my; });
    auto idx = [&](int* p) { return static_cast<int>(p - order); };
    const QuadNode kids[4] = {{n.x0, n.y0, mx, my, idx(b), idx(ym1)},
                              {mx, n.y0, n.x1, my, idx(xm), idx(ym2)},
                              {n.x0, my, mx, n.y1, idx(ym1), idx(xm)},
                              {mx, my, n.x1, n.y1, idx(ym2), idx(e)}};
    for (const auto& k : kids)
      if (k.count() > 0) out.push_back(k);
  };

  while (static_cast<int>(nodes.size()) < target) {
    int nSplittable = 0;
    for (const auto& n : nodes) nSplittable += splittable(n);
    if (nSplittable == 0) break;
    if (static_cast<int>(nodes.size()) + 3 * nSplittable <= target) {
      // A full round cannot overshoot: split every node that can be split.
      next.clear();
      for (const auto& n : nodes) {
        if (splittable(n))
          split(n, next);
        else
          next.push_back(n);
      }
      nodes.swap(next);
      continue;
    }
    // Last round: split the most populated nodes first until the target is reached.
    auto& byCount = w.byCount;
    byCount.clear();
    for (int i = 0; i < static_cast<int>(nodes.size()); ++i)
      if (splittable(nodes[i])) byCount.push_back(i);
    std::stable_sort(byCount.begin(), byCount.end(),
                     [&](int a, int b) { return nodes[a].count() > nodes[b].count(); });
    auto& removed = w.removed;
    removed.assign(nodes.size(), 0);
    next.clear();
    int total = static_cast<int>(nodes.size());
    for (int i : byCount) {
      if (total >= target) break;
      const size_t before = next.size();
      split(nodes[i], next);
      removed[i] = 1;
      total += static_cast<int>(next.size() - before) - 1;
    }
    for (size_t i = 0; i < nodes.size(); ++i)
      if (!removed[i]) next.push_back(nodes[i]);
    nodes.swap(next);
  }

  // The strongest keypoint of each node (the first one on ties, which is deterministic).
  w.keypoints.reserve(nodes.size());
  for (const auto& n : nodes) {
    int best = order[n.begin];
    for (int i = n.begin + 1; i < n.end; ++i)
      if (cand[order[i]].response > cand[best].response) best = order[i];
    w.keypoints.push_back(cand[best]);
  }
  if (static_cast<int>(w.keypoints.size()) > target) {
    // A last split can overshoot by up to 3: drop the weakest (ties by position, deterministic).
    auto stronger = [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
      if (a.response != b.response) return a.response > b.response;
      if (a.pt.y != b.pt.y) return a.pt.y < b.pt.y;
      return a.pt.x < b.pt.x;
    };
    std::nth_element(w.keypoints.begin(), w.keypoints.begin() + (target - 1), w.keypoints.end(), stronger);
    w.keypoints.resize(target);
  }
  // A canonical order (row-major) so the output does not depend on partition internals.
  std::sort(w.keypoints.begin(), w.keypoints.end(), [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
    if (a.pt.y != b.pt.y) return a.pt.y < b.pt.y;
    return a.pt.x < b.pt.x;
  });
}

void OrbExtractor::processLevel(int level) {
  LevelWork& w = work_[level];
  w.keypoints.clear();
  w.descriptors.clear();
  const cv::Mat& img = pyramid_[level];
  if (img.empty() || img.cols <= 2 * kEdgeThreshold || img.rows <= 2 * kEdgeThreshold) return;

  detect(level, w);
  distribute(level, w);
  if (w.keypoints.empty()) return;

  const float scale = scale_[level];
  for (auto& kp : w.keypoints) {
    kp.angle = centroidAngle(img, static_cast<int>(kp.pt.x), static_cast<int>(kp.pt.y), umax_);
    kp.octave = level;
    kp.size = kPatchSize * scale;
  }

  cv::GaussianBlur(img, w.blurred, cv::Size(7, 7), 2, 2, cv::BORDER_REFLECT_101);
  w.descriptors.resize(w.keypoints.size() * 32);
  for (size_t i = 0; i < w.keypoints.size(); ++i) {
    const auto& kp = w.keypoints[i];
    steeredBrief(w.blurred, static_cast<int>(kp.pt.x), static_cast<int>(kp.pt.y), kp.angle,
                 w.descriptors.data() + 32 * i);
  }
  if (level > 0) {
    // cv::resize maps level pixel centres to level-0 coordinates as (x + 0.5) * ratio - 0.5 (ratio
    // per axis from the actual level size); plain x * scale (ORB-SLAM2) biases coarse levels by up
    // to half a level-0 pixel per level, which shows as pose jitter.
    const float rx = static_cast<float>(pyramid_[0].cols) / pyramid_[level].cols;
    const float ry = static_cast<float>(pyramid_[0].rows) / pyramid_[level].rows;
    for (auto& kp : w.keypoints) kp.pt = {(kp.pt.x + 0.5f) * rx - 0.5f, (kp.pt.y + 0.5f) * ry - 0.5f};
  }
}

void OrbExtractor::extract(const cv::Mat& image, std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors) {
  if (image.empty()) throw Error("ORB extraction: empty image");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3 && image.channels() != 4))
    throw Error("ORB extraction: expected an 8-bit grey or BGR(A) image, got type " +
                std::to_string(image.type()));
  // Level 0 is our own copy (buffer reused between calls): the pyramid never refers to the caller's image.
  if (image.channels() == 1)
    image.copyTo(greyBuffer_);
  else
    cv::cvtColor(image, greyBuffer_, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  buildPyramid(greyBuffer_);

  // Levels are independent once the pyramid exists; each writes only its own LevelWork.
  tbb::parallel_for(0, levels(), [this](int l) { processLevel(l); });

  size_t total = 0;
  for (const auto& w : work_) total += w.keypoints.size();
  keypoints.clear();
  keypoints.reserve(total);
  descriptors.create(static_cast<int>(total), 32, CV_8U);
  size_t row = 0;
  for (const auto& w : work_) {
    keypoints.insert(keypoints.end(), w.keypoints.begin(), w.keypoints.end());
    if (!w.descriptors.empty())
      std::memcpy(descriptors.ptr<uint8_t>(static_cast<int>(row)), w.descriptors.data(), w.descriptors.size());
    row += w.keypoints.size();
  }
}

OrbFeatures OrbExtractor::extract(const cv::Mat& image, const PinholeCamera& camera) {
  OrbFeatures f;
  extract(image, f.keypoints, f.descriptors);
  f.keypointsUn = undistortKeyPoints(f.keypoints, camera);
  return f;
}

std::vector<cv::KeyPoint> undistortKeyPoints(const std::vector<cv::KeyPoint>& keypoints,
                                             const PinholeCamera& camera) {
  if (!camera.hasDistortion() || keypoints.empty()) return keypoints;
  std::vector<cv::Point2f> raw(keypoints.size());
  for (size_t i = 0; i < keypoints.size(); ++i) raw[i] = keypoints[i].pt;
  const std::vector<cv::Point2f> un = camera.undistortPoints(raw);
  std::vector<cv::KeyPoint> out = keypoints;
  for (size_t i = 0; i < out.size(); ++i) out[i].pt = un[i];
  return out;
}

cv::Rect2f undistortedImageBounds(const PinholeCamera& camera) {
  const float w = static_cast<float>(camera.width), h = static_cast<float>(camera.height);
  if (!camera.hasDistortion()) return {0.f, 0.f, w, h};
  const std::vector<cv::Point2f> un = camera.undistortPoints({{0.f, 0.f}, {w, 0.f}, {0.f, h}, {w, h}});
  const float minX = std::min(un[0].x, un[2].x), maxX = std::max(un[1].x, un[3].x);
  const float minY = std::min(un[0].y, un[1].y), maxY = std::max(un[2].y, un[3].y);
  return {minX, minY, maxX - minX, maxY - minY};
}

}  // namespace interpslam
