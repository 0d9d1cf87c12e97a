// Render speed of the synthetic scenes (one ray-cast frame, colour + depth).
#include <benchmark/benchmark.h>

#include "synth/renderer.hpp"
#include "synth/scenario.hpp"

using namespace interpslam;

namespace {

const Scenario& scenario(ScenarioKind kind) {
  static Scenario room(ScenarioKind::Spin, {});          // 640x480
  static Scenario street(ScenarioKind::StreetTurns, {});  // 1241x376
  return kind == ScenarioKind::StreetTurns ? street : room;
}

void renderFrame(benchmark::State& state, ScenarioKind kind, int frame) {
  const Scenario& sc = scenario(kind);
  Renderer renderer(sc.scene());
  SE3 T = sc.poseAt(frame);
  cv::Mat colour, depth;
  for (auto _ : state) {
    renderer.render(T, sc.camera(), &colour, &depth);
    benchmark::DoNotOptimize(colour.data);
  }
  state.SetLabel(std::to_string(sc.camera().width) + "x" + std::to_string(sc.camera().height));
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_RenderRoom640x480(benchmark::State& state) { renderFrame(state, ScenarioKind::Spin, 60); }
void BM_RenderStreet1241x376(benchmark::State& state) { renderFrame(state, ScenarioKind::StreetTurns, 60); }
void BM_RenderRoomFrameWithBlur5(benchmark::State& state) {
  ScenarioOptions o;
  o.blurSamples = 5;
  o.noiseSigma = 2.0;
  static Scenario sc(ScenarioKind::Spin, o);
  for (auto _ : state) benchmark::DoNotOptimize(sc.renderFrame(50).colour.data);
}

}  // namespace

BENCHMARK(BM_RenderRoom640x480)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderStreet1241x376)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderRoomFrameWithBlur5)->Unit(benchmark::kMillisecond)->UseRealTime();
