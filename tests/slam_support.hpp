#pragma once
// Helpers for tests that run the SLAM system on sequences rendered in memory.
#include <vector>

#include "eval/ate.hpp"
#include "io/settings.hpp"
#include "slam/system.hpp"
#include "synth/scenario.hpp"

namespace interpslam::test {

// The settings the synth writer would ship with the scenario (written and read back).
Settings settingsFor(const Scenario& scenario);

struct SlamRun {
  Trajectory groundTruth;  // of the frames fed
  Trajectory estimate;     // real frames tracked
  std::vector<FrameResult> frames;
  std::size_t tracked = 0, lost = 0, resets = 0;
  std::optional<std::size_t> firstTracked;
};

// Renders frames [0, n) of the scenario and tracks them (sequential unless threaded).
SlamRun runSlam(const Scenario& scenario, bool rgbd, bool threaded = false, std::uint64_t seed = 0);

}  // namespace interpslam::test
