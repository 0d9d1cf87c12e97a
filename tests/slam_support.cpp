#include "slam_support.hpp"

#include "synth/sequence_writer.hpp"
#include "test_support.hpp"

namespace interpslam::test {

Settings settingsFor(const Scenario& scenario) {
  TempDir t("settings");
  writeText(t / "settings.yaml", settingsYaml(scenario, scenario.isStreet() ? SequenceLayout::Kitti : SequenceLayout::Tum));
  return loadSettings(t / "settings.yaml");
}

SlamRun runSlam(const Scenario& scenario, bool rgbd, bool threaded, std::uint64_t seed) {
  Settings s = settingsFor(scenario);
  SystemOptions o;
  o.rgbd = rgbd;
  o.sequential = !threaded;
  o.tracking.seed = seed;
  System system(s, o);
  SlamRun run;
  run.groundTruth = scenario.groundTruth();
  for (int i = 0; i < scenario.frames(); ++i) {
    RenderedImage img = scenario.renderFrame(i);
    FrameResult r = system.track(img.colour, rgbd ? img.depth : cv::Mat(), run.groundTruth[i].timestamp);
    run.tracked += r.tracked;
    run.lost += r.state == TrackingState::Lost;
    run.resets += r.reset;
    if (r.tracked && !run.firstTracked) run.firstTracked = i;
    run.frames.push_back(r);
  }
  system.finish();
  run.estimate = system.trajectory();
  return run;
}

}  // namespace interpslam::test
