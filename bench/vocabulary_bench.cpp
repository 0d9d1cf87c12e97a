// Vocabulary timings: loading a 100k-word vocabulary (k=10, L=5, random descriptors) and one of
// ORB-SLAM2's ORBvoc.txt shape (k=10, L=6: 1,111,110 nodes, 1M words, about 150 MB of text) from the
// DBoW2 text format and from our binary format, transforming 1000 descriptors, and training a small
// tree. The ORBvoc.txt-shaped files are written once, on the first of its benchmarks (a few seconds;
// `--benchmark_filter=100k` skips them). The real ORBvoc.txt cannot be downloaded here; its layout
// and size are what this file has, its descriptors are random.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <random>
#include <string>

#include "util/atomic_file.hpp"
#include "vocabulary/keyframe_database.hpp"
#include "vocabulary/vocabulary.hpp"

using namespace interpslam;
namespace fs = std::filesystem;

namespace {

cv::Mat randomDescriptors(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  cv::Mat d(n, 32, CV_8U);
  for (int i = 0; i < n; ++i)
    for (int b = 0; b < 32; ++b) d.at<uint8_t>(i, b) = static_cast<uint8_t>(rng() & 0xFF);
  return d;
}

// A full k=10 tree of `levels` levels in DBoW2 text layout, written once per process and size:
// L=5 is 111,110 nodes / 100,000 words, L=6 (ORBvoc.txt's shape) 1,111,110 / 1,000,000.
struct Files {
  fs::path dir, text, binary;
  explicit Files(int levels) {
    dir = fs::temp_directory_path() /
          ("interpslam-vocab-bench-" + std::to_string(::getpid()) + "-L" + std::to_string(levels));
    fs::create_directories(dir);
    text = dir / "voc.txt";
    binary = dir / "voc.isvoc";
    std::mt19937 rng(1);
    std::string out = "10 " + std::to_string(levels) + " 0 0\n";
    // breadth first: the children of node p (numbered from 1 in file order) follow level by level
    std::vector<uint32_t> level{0};
    uint32_t next = 1;
    for (int depth = 1; depth <= levels; ++depth) {
      std::vector<uint32_t> children;
      children.reserve(level.size() * 10);
      for (uint32_t p : level)
        for (int c = 0; c < 10; ++c, ++next) {
          out += std::to_string(p) + (depth == levels ? " 1" : " 0");
          for (int b = 0; b < 32; ++b) out += " " + std::to_string(rng() & 0xFF);
          out += depth == levels ? " " + std::to_string((rng() % 1000) / 100.0) + "\n" : " 0\n";
          children.push_back(next);
        }
      level = std::move(children);
    }
    writeFileAtomic(text, out);
    Vocabulary::load(text).save(binary);
  }
  ~Files() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

// each size written on its first use only (a run of the 1M benchmarks alone writes no 100k files)
const Files& files(int levels = 5) {
  if (levels == 6) {
    static Files l6(6);
    return l6;
  }
  static Files l5(5);
  return l5;
}

void BM_LoadText100k(benchmark::State& state) {
  const auto& f = files();
  for (auto _ : state) benchmark::DoNotOptimize(Vocabulary::load(f.text).wordCount());
  state.counters["MB"] = static_cast<double>(fs::file_size(f.text)) / 1e6;
}
BENCHMARK(BM_LoadText100k)->Unit(benchmark::kMillisecond);

void BM_LoadBinary100k(benchmark::State& state) {
  const auto& f = files();
  for (auto _ : state) benchmark::DoNotOptimize(Vocabulary::load(f.binary).wordCount());
  state.counters["MB"] = static_cast<double>(fs::file_size(f.binary)) / 1e6;
}
BENCHMARK(BM_LoadBinary100k)->Unit(benchmark::kMillisecond);

// ORBvoc.txt's shape: what ORB-SLAM2 users load at every start, and our binary of the same tree
void BM_LoadText1M(benchmark::State& state) {
  const auto& f = files(6);
  for (auto _ : state) benchmark::DoNotOptimize(Vocabulary::load(f.text).wordCount());
  state.counters["MB"] = static_cast<double>(fs::file_size(f.text)) / 1e6;
}
BENCHMARK(BM_LoadText1M)->Unit(benchmark::kMillisecond)->Iterations(2);

void BM_LoadBinary1M(benchmark::State& state) {
  const auto& f = files(6);
  for (auto _ : state) benchmark::DoNotOptimize(Vocabulary::load(f.binary).wordCount());
  state.counters["MB"] = static_cast<double>(fs::file_size(f.binary)) / 1e6;
}
BENCHMARK(BM_LoadBinary1M)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_Transform1000(benchmark::State& state) {
  Vocabulary voc = Vocabulary::load(files().binary);
  cv::Mat d = randomDescriptors(1000, 2);
  BowVector bow;
  FeatureVector fv;
  for (auto _ : state) {
    voc.transform(d, bow, fv, 4);
    benchmark::DoNotOptimize(bow.size());
  }
}
BENCHMARK(BM_Transform1000)->Unit(benchmark::kMicrosecond);

void BM_Train20kK10L3(benchmark::State& state) {
  std::vector<cv::Mat> images;
  for (int i = 0; i < 20; ++i) images.push_back(randomDescriptors(1000, 10 + i));
  for (auto _ : state) benchmark::DoNotOptimize(Vocabulary::train(images, 10, 3, 1).wordCount());
}
BENCHMARK(BM_Train20kK10L3)->Unit(benchmark::kMillisecond);

void BM_DatabaseQuery(benchmark::State& state) {
  Vocabulary voc = Vocabulary::load(files().binary);
  KeyframeDatabase db;
  std::vector<BowVector> bows;
  for (int i = 0; i < 500; ++i) {
    bows.push_back(voc.transform(randomDescriptors(500, 100 + i)));
    db.add(static_cast<KeyframeDatabase::Id>(i), bows.back());
  }
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(db.query(bows[i++ % bows.size()], 10).size());
}
BENCHMARK(BM_DatabaseQuery)->Unit(benchmark::kMicrosecond);

}  // namespace
