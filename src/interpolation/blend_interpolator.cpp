#include "interpolation/blend_interpolator.hpp"

#include <cstdint>

#include <opencv2/core.hpp>

namespace interpslam {

InterpolationOutput BlendInterpolator::interpolate(const InterpolationInput& in) {
  validateInterpolationInput(in);
  InterpolationOutput out;
  out.image.create(in.image0.size(), in.image0.type());
  const double t = in.t, s = 1.0 - in.t;
  const int n = in.image0.cols * in.image0.channels();
  cv::parallel_for_(cv::Range(0, in.image0.rows), [&](const cv::Range& rows) {
    for (int y = rows.start; y < rows.end; ++y) {
      const std::uint8_t* a = in.image0.ptr<std::uint8_t>(y);
      const std::uint8_t* b = in.image1.ptr<std::uint8_t>(y);
      std::uint8_t* o = out.image.ptr<std::uint8_t>(y);
      for (int i = 0; i < n; ++i) o[i] = cv::saturate_cast<std::uint8_t>(s * a[i] + t * b[i]);
    }
  });
  if (!in.depth0.empty()) out.depth = (in.t < 0.5 ? in.depth0 : in.depth1).clone();
  return out;
}

}  // namespace interpslam
