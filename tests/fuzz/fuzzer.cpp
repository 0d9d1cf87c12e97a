// libFuzzer entry point of one target (INTERPSLAM_FUZZ_TARGET names it; built as fuzz_<target> by
// `make fuzz`, see tests/fuzz/fuzz_targets.hpp).
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "fuzz_targets.hpp"

namespace {
interpslam::fuzz::Target target() {
  static const interpslam::fuzz::Target t = [] {
    for (const auto& nt : interpslam::fuzz::targets())
      if (std::strcmp(nt.name, INTERPSLAM_FUZZ_TARGET) == 0) return nt.run;
    std::fprintf(stderr, "no fuzz target %s\n", INTERPSLAM_FUZZ_TARGET);
    std::abort();
  }();
  return t;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)target()(data, size);
  return 0;
}
