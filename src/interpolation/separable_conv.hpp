#pragma once
// The adaptive separable local convolution of sepconv (Niklaus et al. 2017), the project's own:
//
//   out_c(y, x) = sum_{n=0,1} sum_{i,j < K} kv_n(y,x)[i] kh_n(y,x)[j] P_n,c(y + i, x + j)
//
// where P_n is input n replicate-padded by K/2 on each side (so P_n(y + K/2, x + K/2) = I_n(y, x)),
// done per output pixel as K vertical dot products (one per tap column j) then one horizontal one:
// (K^2 + K) multiply-adds per pixel, channel and input.
//
// The kernel maps may come at the output resolution or at half resolution (the network's last
// subnet stage stays at half resolution); half-resolution maps are upsampled x2 bilinearly with
// align_corners=True (PyTorch F.interpolate semantics: src = dst * (in - 1) / (out - 1)) inside the
// kernel, one output row at a time, so the full-resolution maps never exist in memory.
//
// Threaded over row blocks (TBB), inner loops contiguous over x; scratch buffers are kept per
// thread between calls (an instance is not safe to call from several threads at once).
#include <memory>
#include <vector>

namespace interpslam {

// K planes of height x width floats, plane-major (the NCHW layout of a network output with N = 1).
struct KernelMap {
  const float* data = nullptr;
  int height = 0, width = 0;
};

struct SeparableConvInput {
  int K = 0;                      // odd kernel size
  int channels = 0;               // planes per image (3 for BGR, 1 for grey or depth)
  int height = 0, width = 0;      // output size
  // Padded inputs: `channels` planes of (height + K - 1) x (width + K - 1), plane-major. May be
  // null for an input that is not used (its weight is then zero).
  const float* padded0 = nullptr;
  const float* padded1 = nullptr;
  KernelMap kv0, kh0, kv1, kh1;  // each K planes, at (height, width) or (height/2, width/2)-ish
};

class SeparableConv {
 public:
  SeparableConv();
  ~SeparableConv();
  SeparableConv(const SeparableConv&) = delete;
  SeparableConv& operator=(const SeparableConv&) = delete;

  // out: `channels` planes of height x width (plane-major), preallocated by the caller. Throws
  // Error for inconsistent sizes (maps neither full nor half resolution, even K, ...).
  void apply(const SeparableConvInput& in, float* out);

  // Depth through the same kernels, never mixing across depth edges: per output pixel the
  // kernel-weighted mean of the valid (> 0) depths of the taps whose weight is significant; if
  // those depths spread by more than `edgeRatio` (relative), the pixel straddles a depth edge and
  // gets the depth of its single heaviest valid tap instead (of the input with the larger kernel
  // mass). 0 where no significant tap is valid. Inputs are padded depth planes (channels ignored).
  void applyDepth(const SeparableConvInput& in, float* out, float edgeRatio = 0.03f);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Replicate-pads `channels` planes of height x width by p on each side into dst
// (channels x (height + 2p) x (width + 2p)).
void replicatePad(const float* src, int channels, int height, int width, int p, float* dst);

// The straightforward loop (for tests and benchmarks): same contract as SeparableConv::apply.
void separableConvReference(const SeparableConvInput& in, float* out);

}  // namespace interpslam
