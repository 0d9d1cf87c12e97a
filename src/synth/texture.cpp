#include "synth/texture.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "synth/random.hpp"

namespace interpslam {

namespace {

bool isPowerOfTwo(int n) { return n > 0 && (n & (n - 1)) == 0; }

float smooth(float x) { return x * x * (3.0f - 2.0f * x); }

// Adds one octave of periodic value noise: `cells` lattice cells across the texture, one random
// colour per lattice node, smoothstep interpolation, wrapping at the border.
void addValueNoise(cv::Mat& acc, int cells, float amplitude, float saturation, SynthRandom& rng) {
  const int n = acc.cols;
  std::vector<cv::Vec3f> lattice(static_cast<std::size_t>(cells) * cells);
  for (auto& c : lattice) {
    float grey = static_cast<float>(rng.uniform(-1, 1));
    for (int k = 0; k < 3; ++k)
      c[k] = grey + saturation * static_cast<float>(rng.uniform(-1, 1));
  }
  const float scale = static_cast<float>(cells) / n;
  for (int y = 0; y < n; ++y) {
    float fy = y * scale;
    int y0 = static_cast<int>(fy);
    float ty = smooth(fy - y0);
    int y1 = (y0 + 1) % cells;
    auto* row = acc.ptr<cv::Vec3f>(y);
    for (int x = 0; x < n; ++x) {
      float fx = x * scale;
      int x0 = static_cast<int>(fx);
      float tx = smooth(fx - x0);
      int x1 = (x0 + 1) % cells;
      const cv::Vec3f& a = lattice[y0 * cells + x0];
      const cv::Vec3f& b = lattice[y0 * cells + x1];
      const cv::Vec3f& c = lattice[y1 * cells + x0];
      const cv::Vec3f& d = lattice[y1 * cells + x1];
      cv::Vec3f top = a + (b - a) * tx;
      cv::Vec3f bottom = c + (d - c) * tx;
      row[x] += (top + (bottom - top) * ty) * amplitude;
    }
  }
}

cv::Scalar randomColour(SynthRandom& rng, TextureStyle style) {
  double b = rng.uniform(0, 255), g = rng.uniform(0, 255), r = rng.uniform(0, 255);
  if (rng.chance(0.3)) {  // some near-black / near-white shapes for strong contrast
    double v = rng.chance(0.5) ? rng.uniform(0, 40) : rng.uniform(215, 255);
    b = g = r = v;
  }
  if (style == TextureStyle::Muted) {
    double grey = (b + g + r) / 3.0 * 0.8;
    b = grey + (b - grey) * 0.2;
    g = grey + (g - grey) * 0.2;
    r = grey + (r - grey) * 0.2;
  }
  return {b, g, r};
}

// Draws one random shape at the nine wrap-around offsets so that the texture stays tileable.
void drawShape(cv::Mat& img, SynthRandom& rng, double maxSize, TextureStyle style) {
  const int n = img.cols;
  const double cx = rng.uniform(0, n), cy = rng.uniform(0, n);
  const double size = maxSize * (0.15 + 0.85 * rng.uniform());
  const cv::Scalar colour = randomColour(rng, style);
  const int kind = rng.uniformInt(0, 5);
  // Shapes are kept as polygons (fixed-point, 4 fractional bits) so that all kinds share the
  // wrap-around drawing below.
  constexpr int shift = 4;
  constexpr double one = 1 << shift;
  std::vector<cv::Point2d> poly;
  int thickness = -1;  // filled
  switch (kind) {
    case 0:
    case 1: {  // rectangle, axis-aligned or rotated
      double w = size * rng.uniform(0.3, 1.0), h = size * rng.uniform(0.3, 1.0);
      double a = kind == 0 ? 0.0 : rng.uniform(0, CV_PI);
      double ca = std::cos(a), sa = std::sin(a);
      for (auto [sx, sy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}})
        poly.push_back({cx + ca * sx * w / 2 - sa * sy * h / 2, cy + sa * sx * w / 2 + ca * sy * h / 2});
      if (rng.chance(0.2)) thickness = rng.uniformInt(1, 4);
      break;
    }
    case 2: {  // circle / ellipse as a 40-gon
      double rx = size / 2, ry = size / 2 * rng.uniform(0.5, 1.0), a = rng.uniform(0, CV_PI);
      for (int k = 0; k < 40; ++k) {
        double t = 2 * CV_PI * k / 40;
        double x = rx * std::cos(t), y = ry * std::sin(t);
        poly.push_back({cx + std::cos(a) * x - std::sin(a) * y, cy + std::sin(a) * x + std::cos(a) * y});
      }
      if (rng.chance(0.25)) thickness = rng.uniformInt(1, 4);
      break;
    }
    case 3: {  // line segment (polyline of two points)
      double a = rng.uniform(0, CV_PI);
      poly.push_back({cx - std::cos(a) * size / 2, cy - std::sin(a) * size / 2});
      poly.push_back({cx + std::cos(a) * size / 2, cy + std::sin(a) * size / 2});
      thickness = rng.uniformInt(1, std::max(2, static_cast<int>(size / 12)));
      break;
    }
    default: {  // star-like blob with sharp corners
      int k = rng.uniformInt(5, 11);
      double a0 = rng.uniform(0, 2 * CV_PI);
      for (int i = 0; i < k; ++i) {
        double t = a0 + 2 * CV_PI * i / k;
        double r = size / 2 * rng.uniform(0.3, 1.0);
        poly.push_back({cx + r * std::cos(t), cy + r * std::sin(t)});
      }
      break;
    }
  }
  for (int oy = -1; oy <= 1; ++oy)
    for (int ox = -1; ox <= 1; ++ox) {
      std::vector<cv::Point> pts;
      pts.reserve(poly.size());
      for (const auto& p : poly)
        pts.emplace_back(static_cast<int>(std::lround((p.x + ox * n) * one)),
                         static_cast<int>(std::lround((p.y + oy * n) * one)));
      if (pts.size() == 2) {
        cv::line(img, pts[0], pts[1], colour, thickness, cv::LINE_AA, shift);
      } else if (thickness < 0) {
        const cv::Point* ptr = pts.data();
        int count = static_cast<int>(pts.size());
        cv::fillPoly(img, &ptr, &count, 1, colour, cv::LINE_AA, shift);
      } else {
        cv::polylines(img, pts, true, colour, thickness, cv::LINE_AA, shift);
      }
    }
}

}  // namespace

Texture::Texture(const cv::Mat& base) {
  if (base.type() != CV_8UC3 || base.cols != base.rows || !isPowerOfTwo(base.cols))
    throw std::invalid_argument("Texture: base must be a square CV_8UC3 image with power-of-two side");
  mips_.push_back(base.clone());
  while (mips_.back().cols > 1) {
    cv::Mat half;
    cv::resize(mips_.back(), half, cv::Size(mips_.back().cols / 2, mips_.back().rows / 2), 0, 0, cv::INTER_AREA);
    mips_.push_back(half);
  }
}

cv::Vec3f Texture::sampleLevel(int level, float u, float v) const {
  const cv::Mat& m = mips_[level];
  const int n = m.cols;
  const int mask = n - 1;
  const float s = 1.0f / static_cast<float>(1 << level);
  float fu = u * s - 0.5f, fv = v * s - 0.5f;
  float flu = std::floor(fu), flv = std::floor(fv);
  float au = fu - flu, av = fv - flv;
  // floor values can be huge for far coordinates; wrap in 64-bit first
  int iu = static_cast<int>(static_cast<long long>(flu) & mask);
  int iv = static_cast<int>(static_cast<long long>(flv) & mask);
  int iu1 = (iu + 1) & mask, iv1 = (iv + 1) & mask;
  const uchar* r0 = m.ptr<uchar>(iv);
  const uchar* r1 = m.ptr<uchar>(iv1);
  const uchar* a = r0 + 3 * iu;
  const uchar* b = r0 + 3 * iu1;
  const uchar* c = r1 + 3 * iu;
  const uchar* d = r1 + 3 * iu1;
  float wa = (1 - au) * (1 - av), wb = au * (1 - av), wc = (1 - au) * av, wd = au * av;
  return {wa * a[0] + wb * b[0] + wc * c[0] + wd * d[0], wa * a[1] + wb * b[1] + wc * c[1] + wd * d[1],
          wa * a[2] + wb * b[2] + wc * c[2] + wd * d[2]};
}

cv::Vec3f Texture::sample(float u, float v, float lod) const {
  const int maxLevel = levels() - 1;
  if (!(lod > 0)) return sampleLevel(0, u, v);
  if (lod >= maxLevel) return sampleLevel(maxLevel, u, v);
  int l0 = static_cast<int>(lod);
  float w = lod - l0;
  cv::Vec3f a = sampleLevel(l0, u, v);
  if (w < 1e-3f) return a;
  cv::Vec3f b = sampleLevel(l0 + 1, u, v);
  return a + (b - a) * w;
}

Texture generateTexture(std::uint64_t seed, int size, TextureStyle style) {
  if (!isPowerOfTwo(size) || size < 16) throw std::invalid_argument("generateTexture: size must be a power of two >= 16");
  SynthRandom rng(seed);
  const bool muted = style == TextureStyle::Muted;
  const bool plain = style == TextureStyle::Plain;
  cv::Mat acc(size, size, CV_32FC3, cv::Scalar::all(0));
  // value noise octaves: coarse colour patches down to fine grain (plain: faint and smooth)
  float amp = plain ? 22.0f : 60.0f;
  for (int cells = 4; cells <= std::min(size / 2, 128); cells *= 2) {
    addValueNoise(acc, cells, amp, muted ? 0.15f : plain ? 0.2f : 0.6f, rng);
    amp *= plain ? 0.5f : 0.62f;
  }
  cv::Scalar base = randomColour(rng, style);
  if (muted) base = cv::Scalar::all(rng.uniform(70, 120));
  acc += cv::Scalar(base[0] * 0.5 + 64, base[1] * 0.5 + 64, base[2] * 0.5 + 64);
  cv::Mat img;
  acc.convertTo(img, CV_8UC3);
  // shapes from large to small so the small ones stay visible on top
  const double n = size;
  const int counts[] = {14, 40, 110, 220};
  const double sizes[] = {n * 0.35, n * 0.15, n * 0.06, n * 0.025};
  for (int level = 0; level < 4; ++level) {
    int count = static_cast<int>(counts[level] * (muted ? 0.6 : plain ? 0.12 : 1.0) * (n / 512.0) * (n / 512.0)) +
                (plain ? 1 : 2);
    for (int i = 0; i < count; ++i) drawShape(img, rng, std::max(3.0, sizes[level]), style);
  }
  return Texture(img);
}

Texture generateMacroTexture(std::uint64_t seed, int size) {
  if (!isPowerOfTwo(size) || size < 16) throw std::invalid_argument("generateMacroTexture: size must be a power of two");
  SynthRandom rng(seed);
  cv::Mat acc(size, size, CV_32FC3, cv::Scalar::all(0));
  float amp = 70.0f;
  for (int cells = 4; cells <= 32 && cells <= size / 2; cells *= 2) {
    addValueNoise(acc, cells, amp, 0.0f, rng);
    amp *= 0.5f;
  }
  acc += cv::Scalar::all(128);
  cv::Mat img;
  acc.convertTo(img, CV_8UC3);
  return Texture(img);
}

}  // namespace interpslam
