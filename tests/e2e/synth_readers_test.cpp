// `interpslam synth` output read back through the dataset readers: the same frames, the exact
// ground truth (to the text precision of the files) and the rendered depth (to the PNG's 1/5000 m).
#include <gtest/gtest.h>

#include "io/dataset.hpp"
#include "io/settings.hpp"
#include "synth/scenario.hpp"
#include "synth/sequence_writer.hpp"
#include "test_support.hpp"

using namespace interpslam;
using namespace interpslam::test;

namespace {

void expectSamePoses(const Trajectory& a, const Trajectory& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a[i].timestamp, b[i].timestamp, 1e-6) << i;
    EXPECT_LT((a[i].T_wc.t - b[i].T_wc.t).norm(), 1e-6) << i;
    EXPECT_LT(rotationAngle(a[i].T_wc.R * b[i].T_wc.R.transpose()), 1e-6) << i;
  }
}

}  // namespace

TEST(SynthReaders, TumLayoutLoadsBackExactly) {
  TempDir t;
  ScenarioOptions o;
  o.frames = 12;
  o.width = 160;
  o.height = 120;
  Scenario sc(ScenarioKind::Spin, o);
  writeSequence(sc, t / "seq", SequenceLayout::Tum);
  Settings s = loadSettings(t / "seq" / "settings.yaml");
  EXPECT_DOUBLE_EQ(s.camera.fx, sc.camera().fx);
  EXPECT_EQ(s.camera.width, 160);
  DatasetOptions d;
  d.expectedWidth = 160;
  d.expectedHeight = 120;
  d.depthMapFactor = s.depthMapFactor;
  auto ds = openDataset(t / "seq", std::nullopt, d);
  EXPECT_EQ(ds->format(), DatasetFormat::Tum);
  ASSERT_EQ(ds->size(), 12u);
  ASSERT_TRUE(ds->hasDepth());
  expectSamePoses(readDatasetGroundTruth(*ds), sc.groundTruth(kTumStartTime));
  FrameData f = ds->load(5);
  RenderedImage r = sc.renderFrame(5);
  EXPECT_EQ(cv::norm(f.image, r.colour, cv::NORM_INF), 0.0);
  cv::Mat diff;
  cv::absdiff(f.depth, r.depth, diff);
  double maxDiff;
  cv::minMaxLoc(diff, nullptr, &maxDiff);
  EXPECT_LE(maxDiff, 0.5 / 5000 + 1e-6);
}

TEST(SynthReaders, KittiLayoutLoadsBackExactly) {
  TempDir t;
  ScenarioOptions o;
  o.frames = 10;
  o.width = 310;
  o.height = 94;
  Scenario sc(ScenarioKind::StreetTurns, o);
  writeSequence(sc, t / "seq", SequenceLayout::Kitti);
  auto ds = openDataset(t / "seq");
  EXPECT_EQ(ds->format(), DatasetFormat::Kitti);
  ASSERT_EQ(ds->size(), 10u);
  EXPECT_FALSE(ds->hasDepth());
  expectSamePoses(readDatasetGroundTruth(*ds), sc.groundTruth(0.0));
  EXPECT_EQ(cv::norm(ds->load(3).image, sc.renderFrame(3).grey, cv::NORM_INF), 0.0);
  EXPECT_GT(loadSettings(t / "seq" / "settings.yaml").bf, 0.0);
}
