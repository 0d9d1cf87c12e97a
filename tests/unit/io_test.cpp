#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "io/associate.hpp"
#include "io/dataset.hpp"
#include "io/settings.hpp"
#include "io/trajectory.hpp"
#include "test_support.hpp"
#include "util/error.hpp"

using namespace interpslam;
using interpslam::test::errorOf;
using interpslam::test::TempDir;
using interpslam::test::writeText;
namespace fs = std::filesystem;

namespace {

const char* kMinimalSettings =
    "%YAML:1.0\nCamera.fx: 500.0\nCamera.fy: 501.0\nCamera.cx: 320.0\nCamera.cy: 240.0\n";

}  // namespace

// ---------------------------------------------------------------- settings

TEST(Settings, ShippedOrbSlam2FilesLoadUnchanged) {
  fs::path cfg = fs::path(INTERPSLAM_SOURCE_DIR) / "config";
  Settings tum1 = loadSettings(cfg / "TUM1.yaml");
  EXPECT_DOUBLE_EQ(tum1.camera.fx, 517.306408);
  EXPECT_DOUBLE_EQ(tum1.camera.dist[0], 0.262383);
  EXPECT_DOUBLE_EQ(tum1.camera.dist[4], 1.163314);
  EXPECT_EQ(tum1.camera.width, 640);
  EXPECT_DOUBLE_EQ(tum1.depthMapFactor, 5000.0);
  EXPECT_TRUE(tum1.hasDepthMapFactor);
  EXPECT_EQ(tum1.orb.nFeatures, 1000);
  EXPECT_DOUBLE_EQ(tum1.closeDepthMetres(), 40.0 / 517.306408 * 40.0);
  Settings tum2 = loadSettings(cfg / "TUM2.yaml");
  EXPECT_DOUBLE_EQ(tum2.depthMapFactor, 5208.0);
  Settings k = loadSettings(cfg / "KITTI00-02.yaml");
  EXPECT_EQ(k.orb.nFeatures, 2000);
  EXPECT_EQ(k.camera.width, 1241);
  EXPECT_FALSE(k.hasDepthMapFactor);
  EXPECT_NEAR(k.baseline(), 0.537, 1e-3);
  for (const char* f : {"TUM3.yaml", "KITTI03.yaml", "KITTI04-12.yaml"}) EXPECT_NO_THROW(loadSettings(cfg / f)) << f;
}

TEST(Settings, DefaultsAndInterpolationKeys) {
  TempDir t;
  writeText(t / "s.yaml", std::string(kMinimalSettings) +
                               "Interpolation.beta: 0.05\nInterpolation.maxFrames: 3\n"
                               "Interpolation.allowKeyframes: 0\nInterpolation.policy: \"adaptive\"\n"
                               "Interpolation.synthesizedWeight: 0.5\n");
  Settings s = loadSettings(t / "s.yaml");
  EXPECT_EQ(s.camera.width, 0);
  EXPECT_DOUBLE_EQ(s.fps, 30.0);
  EXPECT_DOUBLE_EQ(s.readoutTime, 0.0);  // unset: a global shutter
  EXPECT_DOUBLE_EQ(s.interpolation.beta, 0.05);
  EXPECT_EQ(s.interpolation.maxFrames, 3);
  EXPECT_FALSE(s.interpolation.allowKeyframes);
  EXPECT_EQ(s.interpolation.policy, "adaptive");
  EXPECT_EQ(s.interpolation.synthesizedWeight, 0.5);
  EXPECT_EQ(s.orb.nLevels, 8);
  writeText(t / "d.yaml", kMinimalSettings);
  EXPECT_TRUE(loadSettings(t / "d.yaml").interpolation.allowKeyframes) << "the measured default";
  EXPECT_FALSE(loadSettings(t / "d.yaml").interpolation.synthesizedWeight);
  writeText(t / "w.yaml", std::string(kMinimalSettings) + "Interpolation.synthesizedWeight: 0\n");
  EXPECT_THROW(loadSettings(t / "w.yaml"), Error) << "the weight is in (0, 1]";
  EXPECT_EQ(loadSettings(t / "d.yaml").vocabulary, "");
  EXPECT_FALSE(loadSettings(t / "d.yaml").loopClosing);
}

TEST(Settings, LoopClosingAndVocabularyKeys) {
  TempDir t;
  writeText(t / "s.yaml", std::string(kMinimalSettings) + "loopClosing: 0\nVocabulary.file: \"voc/v.isvoc\"\n");
  const Settings s = loadSettings(t / "s.yaml");
  ASSERT_TRUE(s.loopClosing);
  EXPECT_FALSE(*s.loopClosing);
  EXPECT_EQ(fs::path(s.vocabulary), t / "voc" / "v.isvoc") << "relative to the settings file's folder";
  writeText(t / "a.yaml", std::string(kMinimalSettings) + "Vocabulary.file: \"/abs/v.txt\"\n");
  EXPECT_EQ(loadSettings(t / "a.yaml").vocabulary, "/abs/v.txt");
  writeText(t / "n.yaml", std::string(kMinimalSettings) + "Vocabulary.file: \"none\"\n");
  EXPECT_EQ(loadSettings(t / "n.yaml").vocabulary, "none");
  writeText(t / "b.yaml", std::string(kMinimalSettings) + "Vocabulary.file: 3\n");
  EXPECT_NE(errorOf([&] { loadSettings(t / "b.yaml"); }).find("Vocabulary.file: expected a string"), std::string::npos);
  writeText(t / "l.yaml", std::string(kMinimalSettings) + "loopClosing: 2\n");
  EXPECT_NE(errorOf([&] { loadSettings(t / "l.yaml"); }).find("loopClosing"), std::string::npos);
  // written and read back
  Settings w = s;
  writeSettings(t / "w.yaml", w);
  const Settings r = loadSettings(t / "w.yaml");
  EXPECT_EQ(r.vocabulary, s.vocabulary);
  EXPECT_EQ(r.loopClosing, s.loopClosing);
}

TEST(Settings, WriteThenLoadRoundTrip) {
  TempDir t;
  Settings s;
  s.camera.fx = 525;
  s.camera.fy = 525;
  s.camera.cx = 319.5;
  s.camera.cy = 239.5;
  s.camera.width = 640;
  s.camera.height = 480;
  s.bf = 40;
  s.hasDepthMapFactor = true;
  s.interpolation.interpolator = "flow";
  s.readoutTime = 0.021;
  writeSettings(t / "w.yaml", s, "a comment");
  Settings r = loadSettings(t / "w.yaml");
  EXPECT_DOUBLE_EQ(r.readoutTime, 0.021);
  EXPECT_DOUBLE_EQ(r.camera.cx, 319.5);
  EXPECT_EQ(r.camera.height, 480);
  EXPECT_DOUBLE_EQ(r.bf, 40);
  EXPECT_EQ(r.interpolation.interpolator, "flow");
}

TEST(Settings, BadValuesNameFileAndKey) {
  TempDir t;
  auto bad = [&](const std::string& extra) {
    writeText(t / "b.yaml", std::string(kMinimalSettings) + extra);
    return errorOf([&] { loadSettings(t / "b.yaml"); });
  };
  std::string e = bad("ORBextractor.nFeatures: abc\n");
  EXPECT_NE(e.find("b.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("ORBextractor.nFeatures"), std::string::npos) << e;
  EXPECT_NE(bad("ORBextractor.scaleFactor: 0.5\n").find("out of range"), std::string::npos);
  EXPECT_NE(bad("ORBextractor.nLevels: 2.5\n").find("expected an integer"), std::string::npos);
  // a whole real too large for any integer type (found by fuzzing: the conversion was undefined)
  EXPECT_NE(bad("Camera.height: 3e51\n").find("Camera.height"), std::string::npos);
  EXPECT_NE(bad("Camera.height: 3e51\n").find("out of range"), std::string::npos);
  EXPECT_NE(bad("ORBextractor.nFeatures: -1e300\n").find("out of range"), std::string::npos);
  EXPECT_NE(bad("Camera.fps: -1.0\n").find("Camera.fps"), std::string::npos);
  EXPECT_NE(bad("DepthMapFactor: 0.0\n").find("DepthMapFactor"), std::string::npos);
  EXPECT_NE(bad("ORBextractor.minThFAST: 30\n").find("minThFAST"), std::string::npos);
  EXPECT_NE(bad("Interpolation.policy: \"fast\"\n").find("not one of"), std::string::npos);
  EXPECT_NE(bad("Interpolation.beta: 5.0\n").find("Interpolation.beta"), std::string::npos);
  EXPECT_NE(bad("Camera.RGB: 2\n").find("Camera.RGB"), std::string::npos);
  // a rolling shutter's readout lasts at most one frame interval (Camera.fps 30 by default)
  EXPECT_NE(bad("Camera.readoutTime: 0.05\n").find("Camera.readoutTime"), std::string::npos);
  EXPECT_NE(bad("Camera.readoutTime: -0.01\n").find("out of range"), std::string::npos);
  writeText(t / "m.yaml", "%YAML:1.0\nCamera.fx: 500.0\n");
  EXPECT_NE(errorOf([&] { loadSettings(t / "m.yaml"); }).find("Camera.fy: missing"), std::string::npos);
  writeText(t / "y.yaml", "%YAML:1.0\nCamera.fx: [1, 2\n");
  EXPECT_NE(errorOf([&] { loadSettings(t / "y.yaml"); }).find("y.yaml"), std::string::npos);
  // a top level that is a list, not keys (found by fuzzing: OpenCV asserted instead)
  writeText(t / "l.yaml", "%YAML:1.0\n- Camera.fx: 500.0\n");
  EXPECT_NE(errorOf([&] { loadSettings(t / "l.yaml"); }).find("top level is not a mapping"), std::string::npos);
  writeText(t / "n.yaml", "Camera.fx: 1\n");
  EXPECT_NE(errorOf([&] { loadSettings(t / "n.yaml"); }).find("%YAML"), std::string::npos);
  EXPECT_NE(errorOf([&] { loadSettings(t / "missing.yaml"); }).find("not found"), std::string::npos);
}

// One document: "---" may open it, "..." may close it. Anything else starting with those
// is refused before OpenCV parses the file, because OpenCV 4.6 loops forever on some of
// it (found by fuzzing: "----p" then "----", indented or not; the first case below).
TEST(Settings, DocumentMarkersAreCheckedBeforeOpenCVParsesTheFile) {
  TempDir t;
  const std::string keys = std::string(kMinimalSettings).substr(std::string("%YAML:1.0\n").size());
  auto load = [&](const std::string& text) {
    writeText(t / "d.yaml", text);
    return errorOf([&] { loadSettings(t / "d.yaml"); });
  };
  EXPECT_EQ(load("%YAML:1.0\n---\n" + keys), "");
  EXPECT_EQ(load("%YAML:1.0\n# comment\n---  # start\n" + keys + "...\n\n# end\n"), "");
  std::string e = load("%YAML:1.0\n  ----p\n  ----\n" + keys);
  EXPECT_NE(e.find("d.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("line 2"), std::string::npos) << e;
  EXPECT_NE(e.find("not a document marker"), std::string::npos) << e;
  EXPECT_NE(load("%YAML:1.0\n----p\n----\n").find("not a document marker"), std::string::npos);
  e = load("%YAML:1.0\n" + keys + "---\nCamera.k1: 0.1\n");
  EXPECT_NE(e.find("line 6"), std::string::npos) << e;
  EXPECT_NE(e.find("second document marker"), std::string::npos) << e;
  EXPECT_NE(load("%YAML:1.0\n---\n---\n" + keys).find("second document"), std::string::npos);
  EXPECT_NE(load("%YAML:1.0\n" + keys + "...\nCamera.k1: 0.1\n").find("after the end-of-document"),
            std::string::npos);
  EXPECT_NE(load("%YAML:1.0\n....\n" + keys).find("not an end-of-document marker"), std::string::npos);
  // a NUL byte inside a comment made OpenCV's reader loop forever
  e = load(std::string("%YAML:1.0\n#---") + std::string(4, '\0') + "---\n" + keys);
  EXPECT_NE(e.find("not a text file"), std::string::npos) << e;
  EXPECT_NE(e.find("offset 14"), std::string::npos) << e;
}

// ---------------------------------------------------------------- trajectories

TEST(Trajectory, TumAndKittiRoundTrip) {
  TempDir t;
  Trajectory traj;
  for (int i = 0; i < 5; ++i)
    traj.push_back({1000.0 + i / 30.0, SE3(expSO3({0.1 * i, -0.05 * i, 0.02}), {0.1 * i, 1.0, -0.3 * i})});
  writeTumTrajectory(t / "a.txt", traj);
  Trajectory r = readTumTrajectory(t / "a.txt");
  ASSERT_EQ(r.size(), traj.size());
  for (std::size_t i = 0; i < traj.size(); ++i) {
    EXPECT_NEAR(r[i].timestamp, traj[i].timestamp, 1e-6);
    EXPECT_LT((r[i].T_wc.R - traj[i].T_wc.R).norm(), 1e-8);
    EXPECT_LT((r[i].T_wc.t - traj[i].T_wc.t).norm(), 1e-8);
  }
  writeKittiTrajectory(t / "k.txt", traj);
  writeTimestamps(t / "times.txt", traj);
  Trajectory k = readKittiTrajectory(t / "k.txt", t / "times.txt");
  ASSERT_EQ(k.size(), traj.size());
  EXPECT_NEAR(k[3].timestamp, traj[3].timestamp, 1e-6);
  EXPECT_LT((k[3].T_wc.R - traj[3].T_wc.R).norm(), 1e-8);
  // auto-detection by field count
  EXPECT_EQ(readTrajectory(t / "k.txt").size(), 5u);
  EXPECT_EQ(readTrajectory(t / "a.txt").size(), 5u);
  EXPECT_DOUBLE_EQ(readKittiTrajectory(t / "k.txt")[2].timestamp, 2.0);
}

TEST(Trajectory, BadInputIsReportedWithLine) {
  TempDir t;
  auto err = [&](const std::string& text) {
    writeText(t / "x.txt", text);
    return errorOf([&] { readTumTrajectory(t / "x.txt"); });
  };
  std::string ok = "1.0 0 0 0 0 0 0 1\n";
  EXPECT_NE(err(ok + "# c\n2.0 0 0 0 0 0 1\n").find("x.txt:3: expected 8 fields"), std::string::npos);
  EXPECT_NE(err(ok + "2.0 0 nan 0 0 0 0 1\n").find("x.txt:2"), std::string::npos);
  EXPECT_NE(err(ok + "2.0 0 abc 0 0 0 0 1\n").find("'abc'"), std::string::npos);
  EXPECT_NE(err(ok + "0.5 0 0 0 0 0 0 1\n").find("not sorted"), std::string::npos);
  EXPECT_NE(err(ok + "1.0 0 0 0 0 0 0 1\n").find("duplicate"), std::string::npos);
  EXPECT_NE(err(ok + "2.0 0 0 0 0 0 0 0\n").find("zero quaternion"), std::string::npos);
  EXPECT_NE(err("# only a comment\n").find("empty"), std::string::npos);
  EXPECT_NE(errorOf([&] { readTumTrajectory(t / "nope.txt"); }).find("not found"), std::string::npos);
  writeText(t / "k.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n");
  EXPECT_NE(errorOf([&] { readKittiTrajectory(t / "k.txt"); }).find("k.txt:2"), std::string::npos);
  writeText(t / "k2.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 0\n");
  writeText(t / "times.txt", "0.0\n");
  EXPECT_NE(errorOf([&] { readKittiTrajectory(t / "k2.txt", t / "times.txt"); }).find("more poses than timestamps"),
            std::string::npos);
}

// ---------------------------------------------------------------- association

TEST(Associate, GreedySmallestDifferenceEachUsedOnce) {
  std::vector<double> a{1.00, 1.03, 1.10, 2.0};
  std::vector<double> b{1.01, 1.025, 1.115, 1.5};
  auto p = associateTimestamps(a, b, 0.02);
  // 1.03-1.025 (0.005) first, then 1.00-1.01 (0.01), 1.10-1.115 (0.015); 2.0 has none
  ASSERT_EQ(p.size(), 3u);
  using P = std::pair<std::size_t, std::size_t>;
  EXPECT_EQ(p[0], P(0, 0));
  EXPECT_EQ(p[1], P(1, 1));
  EXPECT_EQ(p[2], P(2, 2));
  // contested: both a's want b[0]; the closer one wins, the other takes nothing else in range
  auto q = associateTimestamps({1.0, 1.012}, {1.01}, 0.02);
  ASSERT_EQ(q.size(), 1u);
  EXPECT_EQ(q[0].first, 1u);
  // strict window: a difference of exactly maxDiff is not a match
  EXPECT_TRUE(associateTimestamps({1.0}, {1.5}, 0.5).empty());
}

// ---------------------------------------------------------------- datasets

namespace {

void writeImage(const fs::path& p, int w, int h, int type = CV_8UC3, int value = 100) {
  fs::create_directories(p.parent_path());
  cv::Mat m(h, w, type, cv::Scalar::all(value));
  ASSERT_TRUE(cv::imwrite(p.string(), m));
}

void makeTum(const fs::path& root, int n, bool withAssoc) {
  std::string rgb = "# color images\n# file\n# timestamp filename\n", depth = "# depth\n", assoc;
  for (int i = 0; i < n; ++i) {
    double tr = 1.0 + i * 0.1, td = tr + 0.004;
    std::string rn = "rgb/" + std::to_string(tr) + ".png", dn = "depth/" + std::to_string(td) + ".png";
    writeImage(root / rn, 8, 6);
    writeImage(root / dn, 8, 6, CV_16UC1, 5000 * (i + 1));
    rgb += std::to_string(tr) + " " + rn + "\n";
    depth += std::to_string(td) + " " + dn + "\n";
    assoc += std::to_string(tr) + " " + rn + " " + std::to_string(td) + " " + dn + "\n";
  }
  writeText(root / "rgb.txt", rgb);
  writeText(root / "depth.txt", depth);
  if (withAssoc) writeText(root / "associations.txt", assoc);
  writeText(root / "groundtruth.txt", "1.0 0 0 0 0 0 0 1\n");
}

}  // namespace

TEST(Dataset, TumAssociatesRgbAndDepthAndConvertsDepth) {
  TempDir t;
  makeTum(t.path(), 4, false);
  auto d = openDataset(t.path());
  EXPECT_EQ(d->format(), DatasetFormat::Tum);
  ASSERT_EQ(d->size(), 4u);
  EXPECT_TRUE(d->hasDepth());
  FrameData f = d->load(2);
  EXPECT_NEAR(f.timestamp, 1.2, 1e-9);
  ASSERT_EQ(f.depth.type(), CV_32F);
  EXPECT_FLOAT_EQ(f.depth.at<float>(0, 0), 3.0f);
  EXPECT_EQ(f.image.type(), CV_8UC3);
  ASSERT_TRUE(d->groundTruthPath());
  EXPECT_EQ(readDatasetGroundTruth(*d).size(), 1u);
  // monocular use reads rgb.txt only
  DatasetOptions mono;
  mono.useDepth = false;
  auto m = openDataset(t.path(), DatasetFormat::Tum, mono);
  EXPECT_FALSE(m->hasDepth());
  EXPECT_TRUE(m->load(0).depth.empty());
}

TEST(Dataset, TumAssociationsFileIsUsedWhenPresent) {
  TempDir t;
  makeTum(t.path(), 3, true);
  auto d = openDataset(t.path());
  ASSERT_EQ(d->size(), 3u);
  EXPECT_NE(d->entry(1).depth.string().find("depth/"), std::string::npos);
  DatasetOptions o;
  o.depthMapFactor = 1000.0;
  EXPECT_FLOAT_EQ(openDataset(t.path(), std::nullopt, o)->load(0).depth.at<float>(0, 0), 5.0f);
}

TEST(Dataset, TumBadIndexFiles) {
  TempDir t;
  makeTum(t.path(), 3, false);
  writeText(t / "rgb.txt", "1.0 rgb/1.000000.png\n0.5 rgb/1.100000.png\n");
  EXPECT_NE(errorOf([&] { openDataset(t.path()); }).find("rgb.txt:2: timestamps not sorted"), std::string::npos);
  writeText(t / "rgb.txt", "1.0 rgb/1.000000.png\n1.0 rgb/1.100000.png\n");
  EXPECT_NE(errorOf([&] { openDataset(t.path()); }).find("duplicate"), std::string::npos);
  writeText(t / "rgb.txt", "1.0 rgb/nothere.png\n");
  EXPECT_NE(errorOf([&] { openDataset(t.path()); }).find("rgb.txt:1: referenced file not found"), std::string::npos);
  writeText(t / "rgb.txt", "x rgb/1.000000.png\n");
  EXPECT_NE(errorOf([&] { openDataset(t.path()); }).find("not a valid timestamp"), std::string::npos);
  writeText(t / "rgb.txt", "# nothing\n");
  EXPECT_NE(errorOf([&] { openDataset(t.path()); }).find("no frames"), std::string::npos);
  writeText(t / "rgb.txt", "50.0 rgb/1.000000.png\n");
  EXPECT_NE(errorOf([&] { openDataset(t.path()); }).find("no depth image within"), std::string::npos);
  EXPECT_NE(errorOf([&] { openDataset(t / "missing"); }).find("not found"), std::string::npos);
}

TEST(Dataset, ImageProblemsAtLoad) {
  TempDir t;
  makeTum(t.path(), 2, false);
  DatasetOptions o;
  o.expectedWidth = 640;
  o.expectedHeight = 480;
  auto d = openDataset(t.path(), std::nullopt, o);
  EXPECT_NE(errorOf([&] { d->load(0); }).find("image is 8x6 but the settings say 640x480"), std::string::npos);
  // corrupt image file
  auto d2 = openDataset(t.path());
  writeText(d2->entry(1).image, "not a png");
  EXPECT_NE(errorOf([&] { d2->load(1); }).find("cannot read image"), std::string::npos);
  // depth of wrong type
  writeImage(d2->entry(0).depth, 8, 6, CV_8UC1);
  EXPECT_NE(errorOf([&] { d2->load(0); }).find("16-bit"), std::string::npos);
}

TEST(Dataset, KittiLayout) {
  TempDir t;
  std::string times;
  for (int i = 0; i < 3; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "image_0/%06d.png", i);
    writeImage(t / name, 12, 4, CV_8UC1);
    times += std::to_string(i * 0.1) + "\n";
  }
  writeText(t / "times.txt", times);
  writeText(t / "poses.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1 1\n1 0 0 0 0 1 0 0 0 0 1 2\n");
  auto d = openDataset(t.path());
  EXPECT_EQ(d->format(), DatasetFormat::Kitti);
  ASSERT_EQ(d->size(), 3u);
  EXPECT_NEAR(d->timestamp(2), 0.2, 1e-9);
  EXPECT_EQ(d->load(1).image.type(), CV_8UC1);
  Trajectory gt = readDatasetGroundTruth(*d);
  ASSERT_EQ(gt.size(), 3u);
  EXPECT_NEAR(gt[2].timestamp, 0.2, 1e-9);
  EXPECT_NEAR(gt[2].T_wc.t.z(), 2.0, 1e-12);
  writeText(t / "times.txt", "0.0\n0.1\n");
  EXPECT_NE(errorOf([&] { openDataset(t.path()); }).find("has 2 timestamps but"), std::string::npos);
}

TEST(Dataset, EurocLayout) {
  TempDir t;
  fs::path cam = t / "mav0" / "cam0";
  std::string csv = "#timestamp [ns],filename\n";
  for (long long ns : {1403636579763555584LL, 1403636579813555456LL}) {
    writeImage(cam / "data" / (std::to_string(ns) + ".png"), 10, 8, CV_8UC1);
    csv += std::to_string(ns) + "," + std::to_string(ns) + ".png\n";
  }
  writeText(cam / "data.csv", csv);
  writeText(t / "mav0" / "state_groundtruth_estimate0" / "data.csv",
            "#timestamp,p_x,p_y,p_z,q_w,q_x,q_y,q_z\n1403636579763555584,1,2,3,1,0,0,0,0,0\n");
  auto d = openDataset(t.path());
  EXPECT_EQ(d->format(), DatasetFormat::Euroc);
  ASSERT_EQ(d->size(), 2u);
  EXPECT_NEAR(d->timestamp(1) - d->timestamp(0), 0.05, 1e-6);
  Trajectory gt = readDatasetGroundTruth(*d);
  ASSERT_EQ(gt.size(), 1u);
  EXPECT_NEAR(gt[0].T_wc.t.y(), 2.0, 1e-12);
  // the mav0 folder itself works too
  EXPECT_EQ(openDataset(t / "mav0", DatasetFormat::Euroc)->size(), 2u);
}

TEST(Dataset, FolderOfImages) {
  TempDir t;
  for (const char* n : {"b.png", "a.png", "c.jpg"}) writeImage(t / n, 6, 6);
  writeText(t / "notes.txt", "ignored");
  DatasetOptions o;
  o.fps = 20;
  auto d = openDataset(t.path(), std::nullopt, o);
  EXPECT_EQ(d->format(), DatasetFormat::Folder);
  ASSERT_EQ(d->size(), 3u);
  EXPECT_EQ(d->entry(0).image.filename(), "a.png");
  EXPECT_NEAR(d->timestamp(2), 0.1, 1e-12);
  TempDir empty;
  EXPECT_NE(errorOf([&] { openDataset(empty.path()); }).find("no images"), std::string::npos);
}
