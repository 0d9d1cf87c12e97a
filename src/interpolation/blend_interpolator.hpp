#pragma once
// The cross-fade interpolator, the ablation baseline: image = (1 - t) * image0 + t * image1 per
// pixel and channel (rounded, saturated). It models no motion, so moving content ghosts.
// Depth (when both inputs have it): the depth map of the frame nearer in time, unchanged
// (t < 0.5: depth0, else depth1); depths are never averaged, which would invent depths between a
// foreground and a background surface.
#include <string>

#include "interpolation/interpolator.hpp"

namespace interpslam {

class BlendInterpolator : public Interpolator {
 public:
  std::string name() const override { return "blend"; }
  InterpolationOutput interpolate(const InterpolationInput& in) override;
};

}  // namespace interpslam
