#pragma once
// The fuzz targets: one function per parser a user's file reaches. Each writes the bytes to a file
// (in a folder of its own per process), runs the reader on it, and returns normally when the
// reader either succeeds (true) or throws interpslam::Error (false) (the one-line error the CLI prints, exit 2).
// Anything else is a bug and aborts: another exception type, a crash, or (under ASan/UBSan) memory
// or undefined-behaviour errors. libFuzzer drives them (tests/fuzz/fuzzer.cpp, `make fuzz`); the
// unit test FuzzCorpus replays the seed corpus and every crash found (tests/fuzz/corpus/<target>/,
// tests/fuzz/regressions/<target>/) through them in the ordinary build.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace interpslam::fuzz {

// true when the reader accepted the input, false when it threw interpslam::Error
using Target = bool (*)(const std::uint8_t* data, std::size_t size);

struct NamedTarget {
  const char* name;
  Target run;
};

// ORB-SLAM2 settings YAML (loadSettings)
bool settingsYaml(const std::uint8_t* data, std::size_t size);
// trajectory files: the first byte picks TUM, KITTI (3x4 poses), KITTI times.txt or EuRoC ground
// truth csv; the rest is the file
bool trajectory(const std::uint8_t* data, std::size_t size);
// dataset index files: the first byte picks the file (TUM rgb.txt, depth.txt, associations.txt;
// KITTI times.txt; EuRoC cam0/data.csv); the others are valid and name existing 8x8 images; the
// dataset is opened and its frames (up to 4) loaded
bool datasetIndex(const std::uint8_t* data, std::size_t size);
// bag-of-words vocabulary (Vocabulary::load: ISVOC1 binary or DBoW2 text)
bool vocabulary(const std::uint8_t* data, std::size_t size);

// sepconv ONNX model (SepconvModel: OpenCV DNN's ONNX parser, then the trial run and the shape
// checks of the project's wrapper)
bool sepconvModel(const std::uint8_t* data, std::size_t size);

// every target, by name (the fuzzer executables and the corpus test use the same list)
const std::vector<NamedTarget>& targets();

}  // namespace interpslam::fuzz
