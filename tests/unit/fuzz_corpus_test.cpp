// The fuzz targets (tests/fuzz/fuzz_targets.hpp) in the ordinary build: every seed of the corpus is
// a valid file its reader accepts, and every input a fuzzer found a bug with (tests/fuzz/regressions/
// <target>/) now ends in an interpslam::Error or a success, never a crash.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "fuzz/fuzz_targets.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace interpslam;

namespace {

std::vector<std::uint8_t> bytesOf(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

fs::path fuzzDir() { return fs::path(INTERPSLAM_SOURCE_DIR) / "tests" / "fuzz"; }

}  // namespace

TEST(FuzzCorpus, EveryTargetHasSeedsAndAcceptsThem) {
  for (const auto& t : fuzz::targets()) {
    const fs::path dir = fuzzDir() / "corpus" / t.name;
    ASSERT_TRUE(fs::is_directory(dir)) << dir;
    int seeds = 0;
    for (const auto& e : fs::directory_iterator(dir)) {
      const auto b = bytesOf(e.path());
      EXPECT_TRUE(t.run(b.data(), b.size())) << t.name << ": the seed " << e.path() << " is refused";
      ++seeds;
    }
    EXPECT_GE(seeds, 1) << t.name;
  }
}

TEST(FuzzCorpus, EveryInputThatOnceCrashedEndsInAnErrorOrASuccess) {
  // a bug aborts the process (the targets abort on anything but interpslam::Error)
  int replayed = 0;
  for (const auto& t : fuzz::targets()) {
    const fs::path dir = fuzzDir() / "regressions" / t.name;
    if (!fs::is_directory(dir)) continue;
    for (const auto& e : fs::directory_iterator(dir)) {
      const auto b = bytesOf(e.path());
      (void)t.run(b.data(), b.size());
      ++replayed;
    }
  }
  std::printf("  %d regression inputs replayed\n", replayed);
}

TEST(FuzzCorpus, GarbageIsAnErrorNotACrash) {
  // a few hand-made bad inputs per target, so the check runs even before a fuzzer has been run here
  const std::vector<std::string> bad = {"", "\x00", "\xff\xfe\xfd", "%YAML:1.0\nCamera.fx: [", "1 2 3\n4 5\n",
                                        std::string(3000, 'a'), "ISVOC1\x01\x00\x00\x00\xff\xff\xff\x7f"};
  for (const auto& t : fuzz::targets())
    for (const std::string& s : bad) {
      for (unsigned char selector : {0, 1, 2, 3, 4}) {
        std::string input = std::string(1, static_cast<char>(selector)) + s;
        (void)t.run(reinterpret_cast<const std::uint8_t*>(input.data()), input.size());
      }
    }
}
