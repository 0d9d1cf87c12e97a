// Per-frame tracking cost at 640x480 with 1000 features (RGB-D, the synthetic slow-pan room):
// the whole frame (ORB extraction, motion-model search, pose optimization, local map) with local
// mapping inline, and ORB extraction alone on the same frames for comparison.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <fstream>
#include <memory>

#include "features/orb_extractor.hpp"
#include "io/settings.hpp"
#include "slam/system.hpp"
#include "synth/scenario.hpp"
#include "synth/sequence_writer.hpp"

using namespace interpslam;

namespace {

struct Sequence {
  std::vector<RenderedImage> frames;
  Settings settings;
};

const Sequence& sequence() {
  static std::unique_ptr<Sequence> s;
  if (!s) {
    s = std::make_unique<Sequence>();
    ScenarioOptions o;
    o.frames = 60;
    o.seed = 1;
    Scenario sc(ScenarioKind::SlowPan, o);
    for (int i = 0; i < o.frames; ++i) s->frames.push_back(sc.renderFrame(i));
    auto dir = std::filesystem::temp_directory_path() / "interpslam-bench-settings.yaml";
    {
      std::ofstream f(dir);
      f << settingsYaml(sc, SequenceLayout::Tum);
    }
    s->settings = loadSettings(dir);
    std::filesystem::remove(dir);
  }
  return *s;
}

}  // namespace

static void BM_TrackFrameRgbd(benchmark::State& state) {
  const Sequence& seq = sequence();
  std::vector<double> ms;
  for (auto _ : state) {
    state.PauseTiming();
    SystemOptions so;
    so.rgbd = true;
    so.sequential = state.range(0) != 0;
    auto sys = std::make_unique<System>(seq.settings, so);
    state.ResumeTiming();
    for (std::size_t i = 0; i < seq.frames.size(); ++i) {
      FrameResult r = sys->track(seq.frames[i].colour, seq.frames[i].depth, i / 30.0);
      ms.push_back(r.trackMs);
    }
    state.PauseTiming();
    sys.reset();
    state.ResumeTiming();
  }
  std::sort(ms.begin(), ms.end());
  state.counters["median_track_ms"] = ms[ms.size() / 2];
  state.counters["frames"] = static_cast<double>(seq.frames.size());
}
BENCHMARK(BM_TrackFrameRgbd)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->Iterations(3);

static void BM_OrbExtraction640(benchmark::State& state) {
  const Sequence& seq = sequence();
  OrbExtractor ex(seq.settings.orb);
  std::size_t i = 0;
  for (auto _ : state) {
    auto f = ex.extract(seq.frames[i % seq.frames.size()].grey, seq.settings.camera);
    benchmark::DoNotOptimize(f.descriptors.data);
    ++i;
  }
}
BENCHMARK(BM_OrbExtraction640)->Unit(benchmark::kMillisecond);
