// The interpolator factory and the input checks every interpolator shares.
#include "interpolation/interpolator.hpp"

#include <cmath>
#include <sstream>

#include "interpolation/blend_interpolator.hpp"
#include "interpolation/flow_interpolator.hpp"
#include "interpolation/sepconv_interpolator.hpp"
#include "util/error.hpp"

namespace interpslam {

namespace {

std::string describe(const cv::Mat& m) {
  std::ostringstream s;
  s << m.cols << "x" << m.rows << " " << cv::typeToString(m.type());
  return s.str();
}

}  // namespace

const std::vector<std::string>& interpolatorNames() {
  static const std::vector<std::string> names = {"blend", "flow", "sepconv"};
  return names;
}

std::unique_ptr<Interpolator> makeInterpolator(const std::string& name, const InterpolatorOptions& options) {
  if (name == "blend") return std::make_unique<BlendInterpolator>();
  if (name == "flow") {  // threads: the TBB / OpenCV defaults
    FlowInterpolatorOptions flow;
    flow.workScale = options.flowWorkScale;
    return std::make_unique<FlowInterpolator>(flow);
  }
  if (name == "sepconv") return makeSepconvInterpolator(options);
  throw Error("unknown interpolator '" + name + "' (expected blend, flow or sepconv)");
}

void validateInterpolationInput(const InterpolationInput& in) {
  if (in.image0.empty() || in.image1.empty())
    throw Error(std::string("interpolation input: image") + (in.image0.empty() ? "0" : "1") + " is empty");
  if (in.image0.size() != in.image1.size() || in.image0.type() != in.image1.type())
    throw Error("interpolation input: images differ in size or type (" + describe(in.image0) + " vs " +
                describe(in.image1) + ")");
  if (in.image0.type() != CV_8UC1 && in.image0.type() != CV_8UC3)
    throw Error("interpolation input: images must be CV_8UC1 or CV_8UC3 (got " + describe(in.image0) + ")");
  if (!std::isfinite(in.t) || !(in.t > 0.0 && in.t < 1.0)) {
    std::ostringstream s;
    s << "interpolation input: t must be in (0, 1) (got " << in.t << ")";
    throw Error(s.str());
  }
  if (in.depth0.empty() != in.depth1.empty())
    throw Error("interpolation input: give both depth maps or neither (depth" + std::string(in.depth0.empty() ? "0" : "1") +
                " is empty)");
  if (!in.depth0.empty()) {
    for (const cv::Mat* d : {&in.depth0, &in.depth1})
      if (d->type() != CV_32FC1 || d->size() != in.image0.size())
        throw Error("interpolation input: depth must be CV_32FC1 of the image size " + describe(in.image0) +
                    " (got " + describe(*d) + ")");
  }
}

}  // namespace interpslam
