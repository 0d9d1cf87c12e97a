#pragma once
// Procedural textures for the synthetic scenes: multi-scale value noise under random sharp shapes
// (rectangles, circles, lines, star-shaped blobs) in colour, deterministic per seed and tileable
// (the texture wraps around), with a mip chain so that distant surfaces do not alias.
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

namespace interpslam {

enum class TextureStyle {
  Colourful,  // saturated colours (room surfaces, building facades)
  Muted,      // greyish, darker (ground, asphalt)
  Plain,      // painted surfaces: soft low-contrast shading and a few sparse shapes (~1/8 of Colourful's)
};

class Texture {
 public:
  Texture() = default;
  // base: square CV_8UC3 (BGR) whose side is a power of two; the mip chain is built down to 1x1
  // by 2x2 averaging, which keeps every level tileable.
  explicit Texture(const cv::Mat& base);

  int size() const { return mips_.empty() ? 0 : mips_.front().cols; }
  int levels() const { return static_cast<int>(mips_.size()); }
  const cv::Mat& level(int l) const { return mips_[l]; }

  // Bilinear sample of one level; u, v are in level-0 texels (any real value, wraps around).
  // Returns BGR in 0..255.
  cv::Vec3f sampleLevel(int level, float u, float v) const;
  // Trilinear: lod = log2(texels per pixel), blended between the two nearest levels.
  cv::Vec3f sample(float u, float v, float lod) const;

 private:
  std::vector<cv::Mat> mips_;
};

// Deterministic per (seed, size, style); size must be a power of two (>= 16).
Texture generateTexture(std::uint64_t seed, int size, TextureStyle style);

// A smooth grey value-noise texture (few octaves, values around 128) used to modulate brightness
// over large distances so that a tiled texture never repeats exactly.
Texture generateMacroTexture(std::uint64_t seed, int size);

}  // namespace interpslam
