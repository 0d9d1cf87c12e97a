// Place recognition on renders the shipped vocabulary was not trained on (it saw seeds 1-4 of
// every scenario; these are seeds 11-13): every image's ORB features (1000, as `run`) turned into a
// bag of words, each image querying the images taken before it (the last 3 s left out, as loop
// closing leaves out recent keyframes), scored against the ground truth (eval/place_recognition):
// the best match is right when its camera is within 0.5 m (room) / 5 m (street) and 30 degrees of
// the query's. Prints a markdown table: precision and recall of the best match, and the recall at
// 100 % precision (the most a detector could accept from the score alone without one wrong
// place). The "Place recognition" table of docs/measurements.md comes from
//   build/bench/place_recognition
// `--quick` takes every third image of those at half the size; `--vocab FILE` takes another vocabulary
// (e.g. ORB-SLAM2's ORBvoc.txt). Not a Google Benchmark: it measures accuracy, not time.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "eval/place_recognition.hpp"
#include "features/orb_extractor.hpp"
#include "synth/scenario.hpp"
#include "util/error.hpp"
#include "util/shipped_file.hpp"
#include "vocabulary/vocabulary.hpp"

using namespace interpslam;

namespace {

struct Case {
  std::string label;
  ScenarioKind kind;
  ScenarioOptions options;
  int every;           // every k-th frame is an image
  double maxDistance;  // metres
};

std::vector<Case> cases(bool quick) {
  std::vector<Case> out;
  auto room = [&](const std::string& label, ScenarioKind kind, std::uint64_t seed, int frames, TextureStyle texture) {
    Case c{label, kind, {}, 3, 0.5};
    c.options.seed = seed;
    c.options.frames = frames;
    c.options.texture = texture;
    c.options.noiseSigma = 2.0;
    out.push_back(c);
  };
  // spin turns the camera round the room more than once: the second turn revisits the first
  room("spin s11, 2 turns", ScenarioKind::Spin, 11, 600, TextureStyle::Colourful);
  room("spin s12, 2 turns", ScenarioKind::Spin, 12, 600, TextureStyle::Colourful);
  room("spin plain s13, 2 turns", ScenarioKind::Spin, 13, 600, TextureStyle::Plain);
  room("rpy s11", ScenarioKind::Rpy, 11, 360, TextureStyle::Colourful);
  room("pioneer s12, 2 laps", ScenarioKind::Pioneer, 12, 860, TextureStyle::Colourful);
  auto street = [&](const std::string& label, std::uint64_t seed, double repeatFacades) {
    Case c{label, ScenarioKind::StreetTurns, {}, 1, 5.0};
    c.options.seed = seed;
    c.options.frames = 440;  // a lap (407 frames) and the first street again
    c.options.width = 620;
    c.options.height = 188;
    c.options.noiseSigma = 1.0;
    c.options.repeatFacades = repeatFacades;
    out.push_back(c);
  };
  street("street-turns s11, a lap", 11, 0.0);
  street("street-turns s12, a lap", 12, 0.0);
  street("street-turns s12, repeated facades", 12, 30.0);
  if (quick)
    for (Case& c : out) {
      c.every *= 3;
      c.options.width = (c.options.width ? c.options.width : 640) / 2;
      c.options.height = (c.options.height ? c.options.height : 480) / 2;
    }
  return out;
}

int usage(const char* msg) {
  std::fprintf(stderr, "place_recognition: %s\nusage: place_recognition [--quick] [--vocab FILE]\n", msg);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string vocabPath;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--quick") quick = true;
      else if (a == "--vocab") {
        if (i + 1 >= argc) return usage("--vocab: needs a value");
        vocabPath = argv[++i];
      } else return usage((a + ": unknown option").c_str());
    }
    if (vocabPath.empty()) vocabPath = findShippedFile(kShippedVocabulary);
    if (vocabPath.empty()) throw Error(std::string(kShippedVocabulary), "vocabulary not found; pass --vocab FILE");
    const Vocabulary vocabulary = Vocabulary::load(vocabPath);
    std::printf("vocabulary %s (%zu words)%s\n\n", vocabPath.c_str(), vocabulary.wordCount(), quick ? ", --quick" : "");
    std::printf("| sequence | images | queries | revisits | precision@1 | recall@1 | recall at 100%% precision (threshold) |\n");
    std::printf("|---|---:|---:|---:|---:|---:|---:|\n");
    for (const Case& c : cases(quick)) {
      Scenario sc(c.kind, c.options);
      OrbExtractor extractor;
      std::vector<PlaceSample> samples;
      for (int i = 0; i < sc.frames(); i += c.every) {
        const RenderedImage img = sc.renderFrame(i);
        std::vector<cv::KeyPoint> keys;
        cv::Mat descriptors;
        extractor.extract(img.grey, keys, descriptors);
        PlaceSample s;
        s.timestamp = sc.timeAt(i);
        s.T_wc = sc.poseAt(i);
        if (!descriptors.empty()) s.bow = vocabulary.transform(descriptors);
        samples.push_back(std::move(s));
      }
      PlaceRecognitionOptions o;
      o.maxDistance = c.maxDistance;
      const PlaceRecognitionResult r = evaluatePlaceRecognition(samples, o);
      std::printf("| %s | %zu | %zu | %zu | %.3f | %.3f | %.3f (%.3f) |\n", c.label.c_str(), samples.size(),
                  r.queries.size(), r.revisits, r.precisionAtOne, r.recallAtOne, r.recallAtFullPrecision,
                  r.fullPrecisionThreshold);
      std::fflush(stdout);
    }
  } catch (const Error& e) {
    std::fprintf(stderr, "place_recognition: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
