// Frame interpolation timings: ms per synthesized 640x480 frame (colour, and colour + depth), on a
// pair from the synthetic spin room at a fast part (0.10 rad/frame, ~50 px) and a slow one.
// The flow interpolator's step times (FlowTimings) are reported as counters.
#include <benchmark/benchmark.h>

#include <memory>

#include <opencv2/core.hpp>

#include "interpolation/blend_interpolator.hpp"
#include "interpolation/flow_interpolator.hpp"
#include "synth/scenario.hpp"

using namespace interpslam;

namespace {

struct Pair {
  RenderedImage a, b, mid;  // mid: the true frame half way
  PinholeCamera camera;
  Eigen::Matrix3d R_10;
};

const Pair& pair(int frame) {
  static const std::unique_ptr<Scenario> scenario = [] {
    ScenarioOptions o;
    o.frames = 60;
    o.seed = 3;
    return std::make_unique<Scenario>(ScenarioKind::Spin, o);  // 640x480
  }();
  static Pair fast, slow;
  Pair& p = frame >= 40 ? fast : slow;
  if (p.a.colour.empty()) {
    p.a = scenario->renderAt(frame);
    p.b = scenario->renderAt(frame + 1);
    p.mid = scenario->renderAt(frame + 0.5);
    p.camera = scenario->camera();
    p.R_10 = scenario->poseAt(frame + 1).R.transpose() * scenario->poseAt(frame).R;
  }
  return p;
}

// args: frame (50 fast, 20 slow), depth (0/1), hint (0/1), DIS preset (flow only), work scale (flow only)
InterpolationInput inputFor(const benchmark::State& state) {
  const Pair& p = pair(static_cast<int>(state.range(0)));
  InterpolationInput in;
  in.image0 = p.a.colour;
  in.image1 = p.b.colour;
  if (state.range(1)) {
    in.depth0 = p.a.depth;
    in.depth1 = p.b.depth;
  }
  if (state.range(2)) {
    in.camera = &p.camera;
    in.R_10 = p.R_10;
  }
  return in;
}

void BM_Blend(benchmark::State& state) {
  const InterpolationInput in = inputFor(state);
  BlendInterpolator blend;
  for (auto _ : state) benchmark::DoNotOptimize(blend.interpolate(in));
}

void BM_Flow(benchmark::State& state) {
  const InterpolationInput in = inputFor(state);
  FlowInterpolatorOptions o;
  o.disPreset = static_cast<int>(state.range(3));
  o.workScale = static_cast<int>(state.range(4));
  FlowInterpolator flow(o);
  const cv::Mat first = flow.interpolate(in).image;  // also the warm-up: buffers
  const cv::Rect inner(4, 4, first.cols - 8, first.rows - 8);
  state.counters["psnr_db"] = cv::PSNR(first(inner), pair(static_cast<int>(state.range(0))).mid.colour(inner));
  FlowTimings sum;
  for (auto _ : state) {
    benchmark::DoNotOptimize(flow.interpolate(in));
    const FlowTimings& t = flow.lastTimings();
    sum.flow += t.flow;
    sum.splat += t.splat;
    sum.decide += t.decide;
    sum.fill += t.fill;
    sum.compose += t.compose;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["dis_ms"] = sum.flow / n;
  state.counters["splat_ms"] = sum.splat / n;
  state.counters["decide_ms"] = sum.decide / n;
  state.counters["fill_ms"] = sum.fill / n;
  state.counters["compose_ms"] = sum.compose / n;
}

// The three synthesized frames (t = 1/4, 1/2, 3/4) adaptive makes between one real pair in a burst:
// arg reuse 1 passes one pairKey, so the flows are estimated once and warped three times.
void BM_FlowThreeBetweenOnePair(benchmark::State& state) {
  InterpolationInput in = inputFor(state);
  FlowInterpolatorOptions o;
  o.workScale = static_cast<int>(state.range(4));
  FlowInterpolator flow(o);
  flow.interpolate(in);  // warm-up: buffers
  std::uint64_t key = 1;
  for (auto _ : state) {
    in.pairKey = state.range(3) ? ++key : 0;
    for (double t : {0.25, 0.5, 0.75}) {
      in.t = t;
      benchmark::DoNotOptimize(flow.interpolate(in));
    }
  }
  state.counters["s_per_synthesized"] =
      benchmark::Counter(3.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

}  // namespace

BENCHMARK(BM_FlowThreeBetweenOnePair)
    ->ArgNames({"frame", "depth", "hint", "reuse", "scale"})
    ->Args({50, 1, 1, 0, 1})
    ->Args({50, 1, 1, 1, 1})
    ->Args({50, 1, 1, 1, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Blend)->ArgNames({"frame", "depth", "hint", "unused"})->Args({50, 0, 0, 0})->Args({50, 1, 0, 0})
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Flow)
    ->ArgNames({"frame", "depth", "hint", "preset", "scale"})
    ->Args({50, 0, 0, cv::DISOpticalFlow::PRESET_FAST, 1})
    ->Args({50, 1, 0, cv::DISOpticalFlow::PRESET_FAST, 1})
    ->Args({50, 0, 1, cv::DISOpticalFlow::PRESET_FAST, 1})
    ->Args({20, 0, 0, cv::DISOpticalFlow::PRESET_FAST, 1})
    ->Args({50, 0, 0, cv::DISOpticalFlow::PRESET_ULTRAFAST, 1})
    ->Args({50, 0, 0, cv::DISOpticalFlow::PRESET_MEDIUM, 1})
    ->Args({50, 0, 1, cv::DISOpticalFlow::PRESET_FAST, 2})
    ->Args({50, 1, 1, cv::DISOpticalFlow::PRESET_FAST, 2})
    ->Args({20, 0, 0, cv::DISOpticalFlow::PRESET_FAST, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
