#include "interpolation/separable_conv.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "util/error.hpp"

namespace interpslam {
namespace {

// 4-float vectors (SSE on x86-64, NEON on arm64) two at a time: 8 output pixels per step.
constexpr int kVec = 4;
constexpr int kLanes = 2 * kVec;
using Vec = float __attribute__((vector_size(kVec * sizeof(float))));

inline Vec load(const float* p) {
  Vec v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store(float* p, Vec v) { std::memcpy(p, &v, sizeof v); }

// Bilinear (align_corners=True) resampling of a K-plane map, row by row.
struct Resampler {
  int outH = 0, outW = 0, inH = 0, inW = 0;
  bool identity = false;
  std::vector<int> x0, x1;
  std::vector<float> wx;

  void setup(const KernelMap& m, int height, int width) {
    outH = height, outW = width, inH = m.height, inW = m.width;
    identity = inH == outH && inW == outW;
    x0.resize(width), x1.resize(width), wx.resize(width);
    const float sx = outW > 1 ? float(inW - 1) / float(outW - 1) : 0.f;
    for (int x = 0; x < width; ++x) {
      const float fx = sx * float(x);
      const int i0 = std::min(int(fx), inW - 1);
      x0[x] = i0;
      x1[x] = std::min(i0 + 1, inW - 1);
      wx[x] = fx - float(i0);
    }
  }

  // rows: K planes of outW floats (the kernel taps of output row y).
  void row(const KernelMap& m, int K, int y, float* rows) const {
    const std::size_t plane = std::size_t(m.height) * m.width;
    if (identity) {
      for (int k = 0; k < K; ++k) std::memcpy(rows + std::size_t(k) * outW, m.data + k * plane + std::size_t(y) * m.width,
                                              sizeof(float) * outW);
      return;
    }
    const float sy = outH > 1 ? float(inH - 1) / float(outH - 1) : 0.f;
    const float fy = sy * float(y);
    const int y0 = std::min(int(fy), inH - 1);
    const int y1 = std::min(y0 + 1, inH - 1);
    const float wy = fy - float(y0);
    for (int k = 0; k < K; ++k) {
      const float* r0 = m.data + k * plane + std::size_t(y0) * m.width;
      const float* r1 = m.data + k * plane + std::size_t(y1) * m.width;
      float* dst = rows + std::size_t(k) * outW;
      for (int x = 0; x < outW; ++x) {
        const float a = r0[x0[x]] + wx[x] * (r0[x1[x]] - r0[x0[x]]);
        const float b = r1[x0[x]] + wx[x] * (r1[x1[x]] - r1[x0[x]]);
        dst[x] = a + wy * (b - a);
      }
    }
  }
};

void checkInput(const SeparableConvInput& in) {
  if (in.K < 1 || in.K % 2 == 0) throw Error("separable conv: kernel size K must be odd and positive, got " + std::to_string(in.K));
  if (in.channels < 1 || in.height < 1 || in.width < 1) throw Error("separable conv: empty output size or no channels");
  const KernelMap* maps[4] = {&in.kv0, &in.kh0, &in.kv1, &in.kh1};
  const float* padded[2] = {in.padded0, in.padded1};
  if (!padded[0] && !padded[1]) throw Error("separable conv: no input image");
  for (int n = 0; n < 2; ++n) {
    if (!padded[n]) continue;
    for (int k = 0; k < 2; ++k) {
      const KernelMap& m = *maps[2 * n + k];
      if (!m.data || m.height < 1 || m.width < 1 || m.height > in.height || m.width > in.width)
        throw Error("separable conv: kernel map " + std::to_string(2 * n + k) + " is " + std::to_string(m.width) + "x" +
                    std::to_string(m.height) + ", must be at most the output size " + std::to_string(in.width) + "x" +
                    std::to_string(in.height));
    }
  }
}

// out[x] += sum_j kh[j][x] * sum_i kv[i][x] * P[(i) * stride + x + j] for x in [0, W).
template <int KT>
void convRow(int Kdyn, int W, std::size_t stride, const float* P, const float* kv, const float* kh, float* out) {
  const int K = KT > 0 ? KT : Kdyn;
  int x = 0;
  for (; x + kLanes <= W; x += kLanes) {
    Vec acc0 = load(out + x), acc1 = load(out + x + kVec);
    for (int j = 0; j < K; ++j) {
      Vec t0 = {}, t1 = {};
      const float* p = P + x + j;
      for (int i = 0; i < K; ++i) {
        const float* kvi = kv + std::size_t(i) * W + x;
        const float* pi = p + std::size_t(i) * stride;
        t0 += load(kvi) * load(pi);
        t1 += load(kvi + kVec) * load(pi + kVec);
      }
      const float* khj = kh + std::size_t(j) * W + x;
      acc0 += load(khj) * t0;
      acc1 += load(khj + kVec) * t1;
    }
    store(out + x, acc0);
    store(out + x + kVec, acc1);
  }
  for (; x < W; ++x) {
    float acc = out[x];
    for (int j = 0; j < K; ++j) {
      float t = 0.f;
      for (int i = 0; i < K; ++i) t += kv[std::size_t(i) * W + x] * P[std::size_t(i) * stride + x + j];
      acc += kh[std::size_t(j) * W + x] * t;
    }
    out[x] = acc;
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
// The same row with 8-float AVX2 vectors and FMA (16 output pixels per step), picked at run time
// when the CPU has them: the build itself only assumes x86-64-v2.
#define INTERPSLAM_AVX2 1
using Vec8 = float __attribute__((vector_size(8 * sizeof(float))));

__attribute__((target("avx2,fma"))) inline Vec8 ld(const float* p) {
  Vec8 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

template <int KT>
__attribute__((target("avx2,fma"))) void convRowAvx2(int Kdyn, int W, std::size_t stride, const float* P,
                                                      const float* kv, const float* kh, float* out) {
  constexpr int V = 8, L = 2 * V;
  const int K = KT > 0 ? KT : Kdyn;
  int x = 0;
  for (; x + L <= W; x += L) {
    Vec8 acc0 = ld(out + x), acc1 = ld(out + x + V);
    for (int j = 0; j < K; ++j) {
      Vec8 t0 = {}, t1 = {};
      const float* p = P + x + j;
      for (int i = 0; i < K; ++i) {
        const float* kvi = kv + std::size_t(i) * W + x;
        const float* pi = p + std::size_t(i) * stride;
        t0 += ld(kvi) * ld(pi);
        t1 += ld(kvi + V) * ld(pi + V);
      }
      const float* khj = kh + std::size_t(j) * W + x;
      acc0 += ld(khj) * t0;
      acc1 += ld(khj + V) * t1;
    }
    std::memcpy(out + x, &acc0, sizeof acc0);
    std::memcpy(out + x + V, &acc1, sizeof acc1);
  }
  for (; x < W; ++x) {
    float acc = out[x];
    for (int j = 0; j < K; ++j) {
      float t = 0.f;
      for (int i = 0; i < K; ++i) t += kv[std::size_t(i) * W + x] * P[std::size_t(i) * stride + x + j];
      acc += kh[std::size_t(j) * W + x] * t;
    }
    out[x] = acc;
  }
}
#endif

using RowFn = void (*)(int, int, std::size_t, const float*, const float*, const float*, float*);

RowFn pickRowFn(int K) {
#ifdef INTERPSLAM_AVX2
  static const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (avx2) {
    switch (K) {
      case 17: return &convRowAvx2<17>;
      case 25: return &convRowAvx2<25>;
      case 51: return &convRowAvx2<51>;
      default: return &convRowAvx2<0>;
    }
  }
#endif
  switch (K) {
    case 17: return &convRow<17>;
    case 25: return &convRow<25>;
    case 51: return &convRow<51>;
    default: return &convRow<0>;
  }
}

}  // namespace

struct SeparableConv::Impl {
  Resampler res[4];
  tbb::enumerable_thread_specific<std::vector<float>> scratch;
};

SeparableConv::SeparableConv() : impl_(std::make_unique<Impl>()) {}
SeparableConv::~SeparableConv() = default;

void SeparableConv::apply(const SeparableConvInput& in, float* out) {
  checkInput(in);
  const int K = in.K, H = in.height, W = in.width, C = in.channels;
  const KernelMap* maps[4] = {&in.kv0, &in.kh0, &in.kv1, &in.kh1};
  const float* padded[2] = {in.padded0, in.padded1};
  for (int m = 0; m < 4; ++m)
    if (padded[m / 2]) impl_->res[m].setup(*maps[m], H, W);
  const std::size_t Wp = std::size_t(W) + K - 1, Hp = std::size_t(H) + K - 1;
  const RowFn rowFn = pickRowFn(K);
  tbb::parallel_for(tbb::blocked_range<int>(0, H, 4), [&](const tbb::blocked_range<int>& r) {
    std::vector<float>& buf = impl_->scratch.local();
    buf.resize(std::size_t(2) * K * W);
    float* kv = buf.data();
    float* kh = kv + std::size_t(K) * W;
    for (int y = r.begin(); y != r.end(); ++y) {
      for (int c = 0; c < C; ++c) std::fill_n(out + (std::size_t(c) * H + y) * W, W, 0.f);
      for (int n = 0; n < 2; ++n) {
        if (!padded[n]) continue;
        impl_->res[2 * n].row(*maps[2 * n], K, y, kv);
        impl_->res[2 * n + 1].row(*maps[2 * n + 1], K, y, kh);
        for (int c = 0; c < C; ++c)
          rowFn(K, W, Wp, padded[n] + (std::size_t(c) * Hp + y) * Wp, kv, kh, out + (std::size_t(c) * H + y) * W);
      }
    }
  });
}

void SeparableConv::applyDepth(const SeparableConvInput& in, float* out, float edgeRatio) {
  checkInput(in);
  const int K = in.K, H = in.height, W = in.width;
  const KernelMap* maps[4] = {&in.kv0, &in.kh0, &in.kv1, &in.kh1};
  const float* padded[2] = {in.padded0, in.padded1};
  for (int m = 0; m < 4; ++m)
    if (padded[m / 2]) impl_->res[m].setup(*maps[m], H, W);
  const std::size_t Wp = std::size_t(W) + K - 1;
  tbb::parallel_for(tbb::blocked_range<int>(0, H, 4), [&](const tbb::blocked_range<int>& r) {
    std::vector<float>& buf = impl_->scratch.local();
    buf.resize(std::size_t(4) * K * W + std::size_t(4) * K);
    float* rows[4];
    for (int m = 0; m < 4; ++m) rows[m] = buf.data() + std::size_t(m) * K * W;
    float* taps = buf.data() + std::size_t(4) * K * W;  // kv0, kh0, kv1, kh1 of one pixel
    std::vector<int> colBuf(K);
    int* cols = colBuf.data();
    for (int y = r.begin(); y != r.end(); ++y) {
      for (int m = 0; m < 4; ++m)
        if (padded[m / 2]) impl_->res[m].row(*maps[m], K, y, rows[m]);
      for (int x = 0; x < W; ++x) {
        // this pixel's taps (contiguous), and the largest positive tap weight over both inputs:
        // the significance threshold is 5% of it
        float maxW = 0.f, mv[2] = {0.f, 0.f}, mh[2] = {0.f, 0.f};
        for (int n = 0; n < 2; ++n) {
          if (!padded[n]) continue;
          float* v = taps + std::size_t(2 * n) * K;
          float* h = v + K;
          for (int k = 0; k < K; ++k) {
            v[k] = rows[2 * n][std::size_t(k) * W + x];
            h[k] = rows[2 * n + 1][std::size_t(k) * W + x];
            mv[n] = std::max(mv[n], v[k]);
            mh[n] = std::max(mh[n], h[k]);
          }
          maxW = std::max(maxW, mv[n] * mh[n]);
        }
        const float tau = 0.05f * maxW;
        double sumW = 0, sumWD = 0;
        float dMin = INFINITY, dMax = 0.f, best = 0.f, bestW = 0.f;
        if (maxW > 0.f) {
          for (int n = 0; n < 2; ++n) {
            if (!padded[n]) continue;
            const float* v = taps + std::size_t(2 * n) * K;
            const float* h = v + K;
            // a tap can only be significant where its row weight times the largest column weight
            // is (and vice versa): only those rows and columns are visited (rounding is monotonic,
            // so this drops no tap the full loop would keep)
            int nj = 0;
            for (int j = 0; j < K; ++j)
              if (h[j] > 0.f && h[j] * mv[n] >= tau) cols[nj++] = j;
            if (nj == 0) continue;
            for (int i = 0; i < K; ++i) {
              const float wv = v[i];
              if (wv <= 0.f || wv * mh[n] < tau) continue;
              const float* prow = padded[n] + (std::size_t(y) + i) * Wp + x;
              for (int c = 0; c < nj; ++c) {
                const int j = cols[c];
                const float w = wv * h[j];
                if (w < tau || w <= 0.f) continue;
                const float d = prow[j];
                if (!(d > 0.f)) continue;
                sumW += w, sumWD += double(w) * d;
                dMin = std::min(dMin, d), dMax = std::max(dMax, d);
                if (w > bestW) bestW = w, best = d;
              }
            }
          }
        }
        float d = 0.f;
        if (sumW > 0) d = (dMax - dMin) <= edgeRatio * dMin ? float(sumWD / sumW) : best;
        out[std::size_t(y) * W + x] = d;
      }
    }
  });
}

void replicatePad(const float* src, int channels, int height, int width, int p, float* dst) {
  const int Wp = width + 2 * p, Hp = height + 2 * p;
  for (int c = 0; c < channels; ++c) {
    const float* s = src + std::size_t(c) * height * width;
    float* d = dst + std::size_t(c) * Hp * Wp;
    for (int y = 0; y < Hp; ++y) {
      const float* row = s + std::size_t(std::clamp(y - p, 0, height - 1)) * width;
      float* o = d + std::size_t(y) * Wp;
      std::fill_n(o, p, row[0]);
      std::memcpy(o + p, row, sizeof(float) * width);
      std::fill_n(o + p + width, p, row[width - 1]);
    }
  }
}

void separableConvReference(const SeparableConvInput& in, float* out) {
  checkInput(in);
  const int K = in.K, H = in.height, W = in.width, C = in.channels;
  const KernelMap* maps[4] = {&in.kv0, &in.kh0, &in.kv1, &in.kh1};
  const float* padded[2] = {in.padded0, in.padded1};
  const std::size_t Wp = std::size_t(W) + K - 1, Hp = std::size_t(H) + K - 1;
  // Kernel value by bilinear align_corners sampling, computed per pixel from scratch.
  auto tap = [&](const KernelMap& m, int k, int y, int x) {
    const float sy = H > 1 ? float(m.height - 1) / float(H - 1) : 0.f;
    const float sx = W > 1 ? float(m.width - 1) / float(W - 1) : 0.f;
    const float fy = sy * float(y), fx = sx * float(x);
    const int y0 = std::min(int(fy), m.height - 1), x0 = std::min(int(fx), m.width - 1);
    const int y1 = std::min(y0 + 1, m.height - 1), x1 = std::min(x0 + 1, m.width - 1);
    const float wy = fy - float(y0), wx = fx - float(x0);
    const float* p = m.data + std::size_t(k) * m.height * m.width;
    auto at = [&](int yy, int xx) { return p[std::size_t(yy) * m.width + xx]; };
    const float a = at(y0, x0) + wx * (at(y0, x1) - at(y0, x0));
    const float b = at(y1, x0) + wx * (at(y1, x1) - at(y1, x0));
    return a + wy * (b - a);
  };
  for (int c = 0; c < C; ++c)
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x) {
        double sum = 0;
        for (int n = 0; n < 2; ++n) {
          if (!padded[n]) continue;
          for (int i = 0; i < K; ++i)
            for (int j = 0; j < K; ++j)
              sum += double(tap(*maps[2 * n], i, y, x)) * tap(*maps[2 * n + 1], j, y, x) *
                     padded[n][(std::size_t(c) * Hp + y + i) * Wp + x + j];
        }
        out[(std::size_t(c) * H + y) * W + x] = float(sum);
      }
}

}  // namespace interpslam
