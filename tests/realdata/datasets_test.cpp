// Real sequences in ../shared/data: the readers open their native layouts unchanged.
#include <gtest/gtest.h>

#include "io/dataset.hpp"
#include "io/settings.hpp"
#include "test_support.hpp"

using namespace interpslam;
namespace fs = std::filesystem;

TEST(RealData, SevenScenesTumLayout) {
  fs::path d = test::sharedDataDir() / "7scenes-a";
  if (!fs::exists(d)) GTEST_SKIP() << "no " << d << " (realdata tests need ../shared/data)";
  Settings s = loadSettings(d / "settings.yaml");
  EXPECT_DOUBLE_EQ(s.camera.fx, 525.0);
  DatasetOptions o;
  o.expectedWidth = s.camera.width;
  o.expectedHeight = s.camera.height;
  o.depthMapFactor = s.depthMapFactor;
  auto tum = openDataset(d, std::nullopt, o);
  EXPECT_EQ(tum->format(), DatasetFormat::Tum);
  ASSERT_EQ(tum->size(), 500u);
  EXPECT_TRUE(tum->hasDepth());
  FrameData f = tum->load(10);
  EXPECT_EQ(f.image.type(), CV_8UC3);
  EXPECT_EQ(f.depth.type(), CV_32F);
  double maxDepth;
  cv::minMaxLoc(f.depth, nullptr, &maxDepth);
  EXPECT_GT(maxDepth, 0.5);
  EXPECT_LT(maxDepth, 10.0);
  EXPECT_EQ(readDatasetGroundTruth(*tum).size(), 500u);
}

TEST(RealData, KittiSnippetLayout) {
  fs::path d = test::sharedDataDir() / "kitti-snippet-straight";
  if (!fs::exists(d)) GTEST_SKIP() << "no " << d << " (realdata tests need ../shared/data)";
  Settings s = loadSettings(d / "settings.yaml");
  DatasetOptions o;
  o.expectedWidth = s.camera.width;
  o.expectedHeight = s.camera.height;
  auto k = openDataset(d, std::nullopt, o);
  EXPECT_EQ(k->format(), DatasetFormat::Kitti);
  ASSERT_EQ(k->size(), 51u);
  EXPECT_EQ(k->load(50).image.channels(), 1);
  auto gt = readDatasetGroundTruth(*k);
  ASSERT_EQ(gt.size(), 51u);
  EXPECT_GT((gt.back().T_wc.t - gt.front().T_wc.t).norm(), 40.0);  // a ~50 m drive
}
