// Long-run memory: a synthetic looping sequence rendered in memory and tracked frame after frame
// (threaded local mapping and loop closing, frames fed as fast as tracking takes them), with the
// process's resident memory, the map's keyframes and points, and the frame rate sampled every
// --every frames. Writes OUT/memory.csv and OUT/memory.svg (resident memory and map size over the
// frames) and prints one line per sample. The "Long runs" figure of docs/measurements.md comes from
//   build/bench/long_run_memory --frames 20000 --out docs/images
// Not a Google Benchmark (one run takes minutes, and what it measures is growth, not time).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <shared_mutex>
#include <sstream>
#include <string>
#include <vector>

#include "io/settings.hpp"
#include "slam/system.hpp"
#include "synth/scenario.hpp"
#include "synth/sequence_writer.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"
#include "util/parse.hpp"
#include "util/shipped_file.hpp"
#include "vocabulary/vocabulary.hpp"

using namespace interpslam;
namespace fs = std::filesystem;

namespace {

struct Sample {
  int frame;
  double rssMb;
  std::size_t keyFrames, mapPoints, tracked;
  double fps;
  // made since the start, culled ones included (they stay allocated: map/map.hpp)
  std::uint64_t keyFramesCreated, pointsCreated;
};

double residentMb() {
  std::ifstream f("/proc/self/statm");
  long pages = 0, resident = 0;
  f >> pages >> resident;
  return static_cast<double>(resident) * static_cast<double>(::sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

// One panel: a polyline of ys over xs in a box at (x0, y0) of size w x h, y axis from 0.
void panel(std::ostringstream& s, double x0, double y0, double w, double h, const std::vector<double>& xs,
           const std::vector<double>& ys, const std::string& label, const std::string& colour, int lastFrame) {
  const double ymax = std::max(1e-9, *std::max_element(ys.begin(), ys.end())) * 1.1;
  s << "<rect x='" << x0 << "' y='" << y0 << "' width='" << w << "' height='" << h
    << "' fill='none' stroke='#888'/>\n";
  s << "<text x='" << x0 + 4 << "' y='" << y0 + 14 << "' font-size='12'>" << label << " (0 - " << ymax / 1.1
    << " max)</text>\n";
  s << "<polyline fill='none' stroke='" << colour << "' stroke-width='1.5' points='";
  for (std::size_t i = 0; i < xs.size(); ++i)
    s << x0 + w * xs[i] / std::max(1, lastFrame) << "," << y0 + h - h * ys[i] / ymax << " ";
  s << "'/>\n";
}

std::string svg(const std::vector<Sample>& samples, const std::string& title) {
  std::vector<double> xs, rss, kfs, pts;
  for (const Sample& m : samples) {
    xs.push_back(m.frame);
    rss.push_back(m.rssMb);
    kfs.push_back(static_cast<double>(m.keyFrames));
    pts.push_back(static_cast<double>(m.mapPoints));
  }
  const int last = samples.empty() ? 1 : samples.back().frame;
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='720' height='520' font-family='sans-serif'>\n";
  s << "<rect width='720' height='520' fill='white'/>\n";
  s << "<text x='20' y='22' font-size='14'>" << title << "</text>\n";
  panel(s, 60, 40, 640, 130, xs, rss, "resident memory, MiB", "#c0392b", last);
  panel(s, 60, 190, 640, 130, xs, kfs, "keyframes in the map", "#2471a3", last);
  panel(s, 60, 340, 640, 130, xs, pts, "map points", "#1e8449", last);
  s << "<text x='60' y='500' font-size='12'>frames 0 - " << last << "</text>\n";
  s << "</svg>\n";
  return s.str();
}

int usage(const char* msg) {
  std::fprintf(stderr, "long_run_memory: %s\nusage: long_run_memory [--frames N] [--every K] [--size WxH] "
               "[--scenario pioneer|slow-pan|spin] [--seed S] [--vocab FILE|none] --out DIR\n", msg);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 20000, every = 500;
  int width = 320, height = 240;
  std::string scenario = "pioneer", out, vocab;
  std::uint64_t seed = 1;
  auto integer = [](const std::string& v, const std::string& name) {
    const auto d = parseFinite(v);
    if (!d || *d != static_cast<double>(static_cast<long long>(*d)) || *d < 0)
      throw Error(name + ": expected a whole number, got '" + v + "'");
    return static_cast<long long>(*d);
  };
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw Error(a + ": needs a value");
        return argv[++i];
      };
      if (a == "--frames") frames = static_cast<int>(integer(value(), "--frames"));
      else if (a == "--every") every = static_cast<int>(integer(value(), "--every"));
      else if (a == "--seed") seed = static_cast<std::uint64_t>(integer(value(), "--seed"));
      else if (a == "--scenario") scenario = value();
      else if (a == "--out") out = value();
      else if (a == "--vocab") vocab = value();
      else if (a == "--size") {
        const std::string v = value();
        if (std::sscanf(v.c_str(), "%dx%d", &width, &height) != 2 || width < 64 || height < 48)
          throw Error("--size: expected WxH of at least 64x48, got '" + v + "'");
      } else throw Error(a + ": unknown option");
    }
    if (out.empty()) return usage("--out is required");
    if (frames < 2 || every < 1) throw Error("--frames: at least 2, --every: at least 1");

    ScenarioOptions so;
    so.frames = frames;
    so.seed = seed;
    so.width = width;
    so.height = height;
    Scenario sc(parseScenarioKind(scenario), so);
    fs::create_directories(out);
    const fs::path settingsPath = fs::path(out) / ".long-run-settings.yaml";
    writeFileAtomic(settingsPath, settingsYaml(sc, SequenceLayout::Tum));
    Settings settings = loadSettings(settingsPath);
    fs::remove(settingsPath);

    SystemOptions opt;
    // the shipped vocabulary, as `run` (relocalization over the whole map, loop closing), or none
    if (vocab != "none") {
      const std::string path = vocab.empty() ? findShippedFile(kShippedVocabulary) : vocab;
      if (path.empty()) throw Error(std::string(kShippedVocabulary), "vocabulary not found; pass --vocab FILE or none");
      opt.vocabulary = std::make_shared<const Vocabulary>(Vocabulary::load(path));
    }
    opt.rgbd = true;
    opt.sequential = false;
    System system(settings, opt);
    std::vector<Sample> samples;
    std::size_t tracked = 0;
    const auto t0 = std::chrono::steady_clock::now();
    std::printf("%8s %10s %10s %10s %8s %8s %10s %10s\n", "frame", "rss_MiB", "keyframes", "points", "tracked", "fps",
              "kf_made", "pts_made");
    for (int i = 0; i < frames; ++i) {
      RenderedImage f = sc.renderFrame(i);
      FrameResult r = system.track(f.colour, f.depth, sc.timeAt(i));
      tracked += r.tracked;
      if ((i + 1) % every == 0 || i + 1 == frames) {
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::uint64_t kfMade = 0, ptMade = 0;
        {
          std::shared_lock lock(system.map().mutex());
          kfMade = system.map().keyFramesCreated();
          ptMade = system.map().pointsCreated();
        }
        samples.push_back(
            {i + 1, residentMb(), system.numKeyFrames(), system.numMapPoints(), tracked, (i + 1) / s, kfMade, ptMade});
        const Sample& m = samples.back();
        std::printf("%8d %10.1f %10zu %10zu %8zu %8.1f %10llu %10llu\n", m.frame, m.rssMb, m.keyFrames, m.mapPoints,
                    m.tracked, m.fps, static_cast<unsigned long long>(m.keyFramesCreated),
                    static_cast<unsigned long long>(m.pointsCreated));
        std::fflush(stdout);
      }
    }
    system.finish();
    std::ostringstream csv;
    csv << "frame,rss_mib,keyframes,map_points,tracked,fps,keyframes_created,points_created\n";
    for (const Sample& m : samples)
      csv << m.frame << "," << m.rssMb << "," << m.keyFrames << "," << m.mapPoints << "," << m.tracked << "," << m.fps
          << "," << m.keyFramesCreated << "," << m.pointsCreated << "\n";
    writeFileAtomic(fs::path(out) / "memory.csv", csv.str());
    writeFileAtomic(fs::path(out) / "memory.svg",
                    svg(samples, scenario + " " + std::to_string(width) + "x" + std::to_string(height) + ", RGB-D, " +
                                     std::to_string(frames) + " frames, threaded" + (opt.vocabulary ? ", loop closing" : ", no vocabulary")));
    std::printf("wrote %s/memory.csv, %s/memory.svg\n", out.c_str(), out.c_str());
  } catch (const std::exception& e) {
    return usage(e.what());
  }
  return 0;
}
