// Synthetic sequence renderer: determinism, exact depth, photometric consistency, texture richness,
// scenario motion profiles, sequence writer layouts, image effects and the CLI.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>

#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "geometry/rolling_shutter.hpp"
#include "io/trajectory.hpp"
#include "synth/planar_motion.hpp"
#include "synth/renderer.hpp"
#include "synth/scenario.hpp"
#include "synth/sequence_writer.hpp"
#include "synth/texture.hpp"
#include "test_support.hpp"
#include "util/error.hpp"

using namespace interpslam;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = std::numbers::pi;

// Scenarios are cached per (kind, size, seed) so that the texture banks are built once.
const Scenario& cached(ScenarioKind kind, int w, int h, std::uint64_t seed = 1) {
  static std::map<std::tuple<int, int, int, std::uint64_t>, std::unique_ptr<Scenario>> cache;
  auto key = std::make_tuple(static_cast<int>(kind), w, h, seed);
  auto& slot = cache[key];
  if (!slot) {
    ScenarioOptions o;
    o.width = w;
    o.height = h;
    o.seed = seed;
    slot = std::make_unique<Scenario>(kind, o);
  }
  return *slot;
}

double maxAbsDiff(const cv::Mat& a, const cv::Mat& b) { return cv::norm(a, b, cv::NORM_INF); }

std::size_t countLines(const fs::path& p, bool skipComments) {
  std::ifstream in(p);
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line))
    if (!line.empty() && !(skipComments && line[0] == '#')) ++n;
  return n;
}

void expectSamePose(const SE3& a, const SE3& b, double tol) {
  EXPECT_LT((a.t - b.t).norm(), tol);
  EXPECT_LT(rotationAngle(a.R.transpose() * b.R), tol);
}

double yawOf(const SE3& T) { return std::atan2(T.R(0, 2), T.R(2, 2)); }

}  // namespace

TEST(SynthTexture, DeterministicTileableAndMipmapped) {
  Texture a = generateTexture(42, 128, TextureStyle::Colourful);
  Texture b = generateTexture(42, 128, TextureStyle::Colourful);
  Texture c = generateTexture(43, 128, TextureStyle::Colourful);
  EXPECT_EQ(maxAbsDiff(a.level(0), b.level(0)), 0.0);
  EXPECT_GT(cv::norm(a.level(0), c.level(0), cv::NORM_L1) / (128.0 * 128 * 3), 10.0);
  EXPECT_EQ(a.levels(), 8);  // 128 .. 1
  // wrap-around: sampling one period away gives the same colour
  cv::Vec3f s0 = a.sample(10.3f, 77.8f, 0.0f), s1 = a.sample(10.3f + 128, 77.8f - 256, 0.0f);
  EXPECT_LT(cv::norm(s0 - s1), 1e-3);
  // tileable: the jump across the border is no larger than typical neighbour differences
  cv::Mat img;
  a.level(0).convertTo(img, CV_32FC3);
  double border = cv::norm(img.col(0), img.col(127), cv::NORM_L1) / 128;
  double inner = cv::norm(img.col(60), img.col(61), cv::NORM_L1) / 128;
  EXPECT_LT(border, 3 * inner + 20);
  // the coarsest level is the mean colour
  cv::Scalar mean = cv::mean(a.level(0));
  cv::Vec3b top = a.level(a.levels() - 1).at<cv::Vec3b>(0, 0);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(top[k], mean[k], 3.0);
}

TEST(SynthRender, SameSeedSameImagesDifferentSeedDifferent) {
  ScenarioOptions o;
  o.width = 160;
  o.height = 120;
  o.seed = 5;
  Scenario a(ScenarioKind::SlowPan, o), b(ScenarioKind::SlowPan, o);
  o.seed = 6;
  Scenario c(ScenarioKind::SlowPan, o);
  for (int i : {0, 17}) {
    RenderedImage ia = a.renderFrame(i), ib = b.renderFrame(i), ic = c.renderFrame(i);
    EXPECT_EQ(maxAbsDiff(ia.colour, ib.colour), 0.0);
    EXPECT_EQ(maxAbsDiff(ia.depth, ib.depth), 0.0);
    EXPECT_GT(cv::norm(ia.colour, ic.colour, cv::NORM_L1) / ia.colour.total(), 10.0);
  }
  // street too
  const Scenario& s1 = cached(ScenarioKind::StreetTurns, 160, 120, 1);
  const Scenario& s2 = cached(ScenarioKind::StreetTurns, 160, 120, 2);
  EXPECT_GT(cv::norm(s1.renderFrame(3).grey, s2.renderFrame(3).grey, cv::NORM_L1) / (160.0 * 120), 5.0);
}

TEST(SynthRender, OutputFormats) {
  const Scenario& sc = cached(ScenarioKind::Spin, 160, 120);
  RenderedImage img = sc.renderFrame(0);
  EXPECT_EQ(img.colour.type(), CV_8UC3);
  EXPECT_EQ(img.grey.type(), CV_8UC1);
  EXPECT_EQ(img.depth.type(), CV_32F);
  EXPECT_EQ(img.colour.size(), cv::Size(160, 120));
  // the room is closed: every pixel has depth
  EXPECT_EQ(cv::countNonZero(img.depth > 0), 160 * 120);
  // the street has a sky with depth 0 in the upper part
  RenderedImage st = cached(ScenarioKind::StreetTurns, 160, 120).renderFrame(0);
  int sky = 160 * 120 - cv::countNonZero(st.depth > 0);
  EXPECT_GT(sky, 200);
  EXPECT_EQ(cv::countNonZero(st.depth(cv::Rect(0, 100, 160, 20)) > 0), 160 * 20);  // ground below
}

// Every pixel's depth equals a brute-force ray cast (no culling) from the same pose, the
// unprojected point lies on a scene surface, and it is seen at the same place from another pose.
TEST(SynthRender, DepthIsExact) {
  for (ScenarioKind kind : {ScenarioKind::Spin, ScenarioKind::StreetTurns}) {
    const Scenario& sc = cached(kind, 160, 120);
    const PinholeCamera& cam = sc.camera();
    for (int frame : {0, 50, 71}) {
      SE3 T = sc.poseAt(frame);
      SE3 T2 = sc.poseAt(frame + 8);
      cv::Mat depth = sc.renderAt(frame).depth;
      int checked = 0, consistent = 0, visible = 0;
      for (int y = 0; y < cam.height; y += 3)
        for (int x = 0; x < cam.width; x += 3) {
          Eigen::Vector3d dirCam((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0);
          auto hit = sc.scene().raycast(T.t, T.R * dirCam);
          float d = depth.at<float>(y, x);
          if (!hit) {
            EXPECT_EQ(d, 0.0f) << x << "," << y;
            continue;
          }
          ASSERT_NEAR(d, hit->t, 1e-5 * hit->t) << "frame " << frame << " pixel " << x << "," << y;
          Eigen::Vector3d X = T * cam.unproject({x, y}, d);
          ASSERT_TRUE(sc.scene().onSurface(X, 1e-4 * d + 1e-6)) << x << "," << y;
          ++checked;
          // seen from the second pose: the first hit along the ray to X is X unless occluded
          Eigen::Vector3d Xc2 = T2.inverse() * X;
          if (Xc2.z() <= 0.05 || !cam.inImage(cam.project(Xc2))) continue;
          auto hit2 = sc.scene().raycast(T2.t, X - T2.t);
          ASSERT_TRUE(hit2.has_value());
          EXPECT_LE(hit2->t, 1.0 + 1e-6);  // nothing is hit behind a surface point
          ++visible;
          if (std::abs(hit2->t - 1.0) * (X - T2.t).norm() < 1e-4) ++consistent;
        }
      EXPECT_GT(checked, 1000);
      EXPECT_GT(consistent, visible / 2) << "frame " << frame;
    }
  }
}

// --readout-time: every row is seen from the camera's pose at its own exposure time, colour and
// depth alike; the middle row as a global shutter sees it; and the settings written beside the
// frames name the readout.
TEST(SynthRender, RollingShutterRowsAreSeenFromTheirOwnExposureTime) {
  ScenarioOptions o;
  o.width = 160;
  o.height = 120;
  o.readoutTime = 0.03;
  o.frames = 60;
  const Scenario rs(ScenarioKind::Spin, o);
  o.readoutTime = 0;
  const Scenario gs(ScenarioKind::Spin, o);
  const RollingShutter shutter{0.03};
  Renderer renderer(rs.scene());
  int framesThatDiffer = 0;
  for (int frame : {10, 45}) {
    const RenderedImage img = rs.renderFrame(frame);
    const RenderedImage global = gs.renderFrame(frame);
    bool differs = false;
    for (int y : {0, 31, 60, 95, 119}) {
      cv::Mat colour, depth;
      renderer.render(rs.poseAt(frame + shutter.rowTime(y, 120) * rs.fps()), rs.camera(), &colour, &depth);
      const RenderedImage row = toRenderedImage(colour, depth);
      EXPECT_EQ(cv::norm(img.colour.row(y), row.colour.row(y), cv::NORM_INF), 0.0) << frame << " row " << y;
      EXPECT_EQ(cv::norm(img.depth.row(y), row.depth.row(y), cv::NORM_INF), 0.0) << frame << " row " << y;
      differs = differs || cv::norm(img.colour.row(y), global.colour.row(y), cv::NORM_INF) > 0;
    }
    framesThatDiffer += differs;
  }
  EXPECT_GE(framesThatDiffer, 1);  // the camera turns: the rolling shutter shows
  test::TempDir t("synth_rs");
  ScenarioOptions w = o;
  w.frames = 3;
  w.readoutTime = 0.02;
  writeSequence(Scenario(ScenarioKind::Spin, w), t / "seq", SequenceLayout::Tum);
  EXPECT_NE(test::readText(t / "seq" / "settings.yaml").find("Camera.readoutTime: 0.02"), std::string::npos);
  ScenarioOptions bad = o;
  bad.readoutTime = 0.05;  // longer than a 30 Hz frame interval
  EXPECT_NE(test::errorOf([&] { Scenario(ScenarioKind::Spin, bad); }).find("--readout-time"), std::string::npos);
}

// A point visible in two nearby frames has a similar colour in both (ground-truth reprojection).
TEST(SynthRender, PhotometricConsistencyBetweenNearbyFrames) {
  for (ScenarioKind kind : {ScenarioKind::SlowPan, ScenarioKind::StreetTurns}) {
    const Scenario& sc = cached(kind, 320, 240);
    const PinholeCamera& cam = sc.camera();
    const int a = 10, b = 12;
    RenderedImage A = sc.renderFrame(a), B = sc.renderFrame(b);
    SE3 Ta = sc.poseAt(a), Tb_cw = sc.poseAt(b).inverse();
    std::vector<double> diffs;
    for (int y = 4; y < cam.height - 4; y += 4)
      for (int x = 4; x < cam.width - 4; x += 4) {
        float d = A.depth.at<float>(y, x);
        if (d <= 0) continue;
        Eigen::Vector3d Xb = Tb_cw * (Ta * cam.unproject({x, y}, d));
        if (Xb.z() <= 0) continue;
        Eigen::Vector2d uv = cam.project(Xb);
        int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
        if (u < 1 || v < 1 || u >= cam.width - 1 || v >= cam.height - 1) continue;
        if (std::abs(B.depth.at<float>(v, u) - Xb.z()) > 0.01 * Xb.z()) continue;  // occluded
        cv::Mat patch;
        cv::getRectSubPix(B.grey, cv::Size(1, 1), cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y())), patch, CV_32F);
        diffs.push_back(std::abs(patch.at<float>(0, 0) - A.grey.at<uchar>(y, x)));
      }
    ASSERT_GT(diffs.size(), 1000u);
    std::sort(diffs.begin(), diffs.end());
    EXPECT_LT(diffs[diffs.size() / 2], 6.0) << scenarioName(kind);
    EXPECT_LT(diffs[diffs.size() * 8 / 10], 20.0) << scenarioName(kind);
  }
}

TEST(SynthRender, TexturesAreRichForOrb) {
  auto orb = cv::ORB::create(2000);
  for (ScenarioKind kind : {ScenarioKind::Spin, ScenarioKind::Pioneer, ScenarioKind::StreetTurns, ScenarioKind::Rpy}) {
    const Scenario& sc = cached(kind, 640, 480);
    for (int frame : {0, 60}) {
      std::vector<cv::KeyPoint> kps;
      orb->detect(sc.renderFrame(frame).grey, kps);
      EXPECT_GT(kps.size(), 300u) << scenarioName(kind) << " frame " << frame;
    }
  }
}

TEST(SynthScenario, SpinRateWithSuddenAndRampedOnsets) {
  for (double rate : {0.10, 0.15}) {
    ScenarioOptions o;
    o.width = 64;
    o.height = 48;
    o.rate = rate;
    Scenario sc(ScenarioKind::Spin, o);
    EXPECT_EQ(sc.frames(), 300);
    auto rot = rotationPerFrame(sc);
    double mx = *std::max_element(rot.begin(), rot.end());
    EXPECT_NEAR(mx, rate, 0.1 * rate);
    int sudden = 0, ramped = 0;
    for (std::size_t i = 0; i + 1 < rot.size(); ++i) {
      if (rot[i] < 0.3 * rate && rot[i + 1] > 0.85 * rate) ++sudden;
      // ramped: from slow to fast over >= 6 frames with steps smaller than 0.3 rate
      if (rot[i] < 0.3 * rate && rot[i + 1] < 0.3 * rate + 0.01) {
        std::size_t j = i + 1;
        bool smooth = true;
        while (j < rot.size() && rot[j] < 0.85 * rate) {
          if (rot[j] - rot[j - 1] > 0.3 * rate) smooth = false;
          ++j;
        }
        if (smooth && j < rot.size() && j - i >= 6 && rot[j] - rot[j - 1] < 0.3 * rate) ++ramped;
      }
    }
    EXPECT_GE(sudden, 2) << rate;
    EXPECT_GE(ramped, 2) << rate;
    // slow stretches exist
    EXPECT_GT(std::count_if(rot.begin(), rot.end(), [](double r) { return r < 0.02; }), 100);
  }
}

TEST(SynthScenario, SustainedBurstsTurnPastHalfACircle) {
  // spin --burst-frames N: N frames at the rate with a sudden onset, after --burst-onset slow frames,
  // then 40 frames at 0.3 x rate; the default length is two bursts
  for (int burst : {40, 60}) {
    ScenarioOptions o;
    o.width = 64;
    o.height = 48;
    o.burstFrames = burst;
    Scenario sc(ScenarioKind::Spin, o);
    const int period = 40 + burst + 40;
    EXPECT_EQ(sc.frames(), 2 * period);
    const auto rot = rotationPerFrame(sc);  // rot[i]: frame i -> i + 1
    for (int b = 0; b < 2; ++b) {
      const int onset = b * period + 40;
      EXPECT_LT(rot[onset - 1], 0.02) << burst << " burst " << b;  // slow until the onset ...
      int fast = 0;
      double turned = 0;
      for (int i = onset; i < onset + burst; ++i) {
        fast += rot[i] > 0.09;
        turned += rot[i];
      }
      EXPECT_EQ(fast, burst) << "every frame of the burst at the rate (0.10)";  // ... a sudden onset
      EXPECT_GT(turned, burst * 0.095);
      if (burst >= 40) {
        EXPECT_GT(turned, kPi) << "a 40-frame burst turns past 180 degrees";
      }
      EXPECT_NEAR(rot[onset + burst + 5], 0.03, 0.006) << "after the burst: 0.3 x rate";
    }
  }
  // a ramped onset reaches the rate in burstRamp frames
  ScenarioOptions o;
  o.width = 64;
  o.height = 48;
  o.burstFrames = 30;
  o.burstRamp = 10;
  o.rate = 0.12;
  Scenario sc(ScenarioKind::Spin, o);
  const auto rot = rotationPerFrame(sc);
  EXPECT_LT(rot[40], 0.03);
  EXPECT_GT(rot[45], 0.04);
  EXPECT_LT(rot[45], 0.09);
  EXPECT_NEAR(rot[52], 0.12, 0.01);
}

TEST(SynthRender, PlainTexturesHaveFarFewerCorners) {
  // the plain room (painted walls, sparse shapes) still tracks, with a fraction of the corners
  auto orb = cv::ORB::create(2000);
  ScenarioOptions o;
  o.frames = 2;
  o.seed = 2;
  const Scenario colourful(ScenarioKind::Spin, o);
  o.texture = TextureStyle::Plain;
  const Scenario plain(ScenarioKind::Spin, o);
  std::vector<cv::KeyPoint> kc, kp;
  orb->detect(colourful.renderFrame(0).grey, kc);
  orb->detect(plain.renderFrame(0).grey, kp);
  cv::Scalar mc, sc, mp, sp;
  cv::meanStdDev(colourful.renderFrame(0).grey, mc, sc);
  cv::meanStdDev(plain.renderFrame(0).grey, mp, sp);
  std::printf("ORB corners colourful %zu, plain %zu; grey std %.1f vs %.1f\n", kc.size(), kp.size(), sc[0], sp[0]);
  EXPECT_GT(kp.size(), 150u);
  EXPECT_LT(kp.size(), 0.8 * kc.size());
  EXPECT_EQ(parseRoomTexture("plain"), TextureStyle::Plain);
  EXPECT_EQ(roomTextureName(TextureStyle::Plain), "plain");
  EXPECT_THROW(parseRoomTexture("wood"), Error);
}

TEST(SynthRender, RoomScaleMovesTheWallsOut) {
  // --room-scale 2: the same camera path in a room twice as wide and long, so the median depth of a
  // frame roughly doubles and most of it lies beyond a TUM camera's ThDepth (3.1 m)
  ScenarioOptions o;
  o.frames = 2;
  const Scenario normal(ScenarioKind::Spin, o);
  o.roomScale = 2.0;
  const Scenario wide(ScenarioKind::Spin, o);
  auto medianDepth = [](const cv::Mat& d) {
    std::vector<float> v;
    for (int r = 0; r < d.rows; ++r)
      for (int c = 0; c < d.cols; ++c)
        if (d.at<float>(r, c) > 0) v.push_back(d.at<float>(r, c));
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const float m1 = medianDepth(normal.renderFrame(0).depth), m2 = medianDepth(wide.renderFrame(0).depth);
  std::printf("median depth: room scale 1 %.2f m, 2 %.2f m\n", m1, m2);
  EXPECT_GT(m2, 1.6 * m1);
  EXPECT_GT(m2, 3.1f);
  EXPECT_LT(m1, 3.1f);
  for (double bad : {0.4, 4.5, std::nan("")}) {
    o.roomScale = bad;
    EXPECT_THROW(Scenario(ScenarioKind::Spin, o), Error) << bad;
  }
  o.roomScale = 2.0;
  EXPECT_THROW(Scenario(ScenarioKind::StreetTurns, o), Error);
}

TEST(SynthScenario, StartSkipsTheBeginningOfTheScript) {
  // frame 0 of a scenario started at 100 is frame 100 of the whole script, and so on; the default
  // frame count is what is left of the script
  ScenarioOptions whole, late;
  late.start = 100;
  Scenario a(ScenarioKind::Spin, whole), b(ScenarioKind::Spin, late);
  EXPECT_EQ(b.frames(), a.frames() - 100);
  for (double s : {0.0, 0.5, 11.0, 41.0, 199.0}) {
    SE3 pa = a.poseAt(s + 100), pb = b.poseAt(s);
    EXPECT_LT((pa.t - pb.t).norm(), 1e-12) << s;
    EXPECT_LT((pa.R - pb.R).norm(), 1e-12) << s;
  }
  EXPECT_NEAR(rotationPerFrame(b)[15], rotationPerFrame(a)[115], 1e-12);
}

TEST(SynthScenario, SlowPanIsGentle) {
  const Scenario& sc = cached(ScenarioKind::SlowPan, 160, 120);
  auto rot = rotationPerFrame(sc);
  double mx = *std::max_element(rot.begin(), rot.end());
  EXPECT_LT(mx, 0.02);
  EXPECT_GT(mx, 0.004);
  EXPECT_GT(pathLength(sc), 0.2);
}

TEST(SynthScenario, PioneerHeightConstantAndYawOnly) {
  const Scenario& sc = cached(ScenarioKind::Pioneer, 160, 120);
  EXPECT_GT(sc.frames(), 400);
  const double rate = sc.rate();
  SE3 prev = sc.poseAt(0);
  int abruptStarts = 0, abruptStops = 0;
  double prevRot = 0, prevRot2 = 0, mx = 0;
  for (int i = 0; i < sc.frames(); ++i) {
    SE3 T = sc.poseAt(i);
    EXPECT_NEAR(T.t.y(), -0.4, 1e-12);
    EXPECT_NEAR(T.R(1, 1), 1.0, 1e-12);  // camera y stays vertical: rotation only about y
    EXPECT_NEAR(T.R(1, 0), 0.0, 1e-12);
    EXPECT_NEAR(T.R(1, 2), 0.0, 1e-12);
    if (i > 0) {
      double r = rotationAngle(prev.R.transpose() * T.R);
      mx = std::max(mx, r);
      if (prevRot < 1e-9 && r > 0.95 * rate) ++abruptStarts;
      // the turn ends between two frames: full rate, then at most one partial frame, then zero
      if (r < 1e-9 && (prevRot > 0.95 * rate || (prevRot2 > 0.95 * rate && prevRot > 1e-9))) ++abruptStops;
      prevRot2 = prevRot;
      prevRot = r;
    }
    prev = T;
  }
  EXPECT_NEAR(mx, rate, 1e-9);
  EXPECT_EQ(abruptStarts, 4);
  EXPECT_EQ(abruptStops, 4);
}

// The camera keeps away from the surfaces it faces (depth valid), and stays inside the room.
TEST(SynthScenario, RoomCamerasKeepDistance) {
  for (ScenarioKind kind : {ScenarioKind::SlowPan, ScenarioKind::Spin, ScenarioKind::Pioneer, ScenarioKind::Rpy}) {
    const Scenario& sc = cached(kind, 160, 120);
    double minDepth = 1e9;
    for (int i = 0; i < sc.frames(); i += 3) {
      SE3 T = sc.poseAt(i);
      EXPECT_TRUE(std::abs(T.t.x()) < 3 && std::abs(T.t.z()) < 2.5 && T.t.y() < 0 && T.t.y() > -3);
      double mn;
      cv::minMaxLoc(sc.renderAt(i).depth, &mn);
      minDepth = std::min(minDepth, mn);
    }
    EXPECT_GE(minDepth, 0.8) << scenarioName(kind);
  }
}

TEST(SynthScenario, StreetTurnsNinetyDegreesAndClosesTheLoop) {
  const Scenario& sc = cached(ScenarioKind::StreetTurns, 160, 120);
  const int n = sc.frames();
  EXPECT_GT(n, 350);
  std::vector<double> yaw;
  for (int i = 0; i < n; ++i) yaw.push_back(yawOf(sc.poseAt(i)));
  for (int i = 1; i < n; ++i)  // unwrap
    while (yaw[i] - yaw[i - 1] > kPi) yaw[i] -= 2 * kPi;
  for (int i = 1; i < n; ++i)
    while (yaw[i] - yaw[i - 1] < -kPi) yaw[i] += 2 * kPi;
  // straight stretches (constant heading for >= 15 frames) and the heading change between them
  std::vector<double> plateaus;
  int run = 0;
  for (int i = 1; i < n; ++i) {
    if (std::abs(yaw[i] - yaw[i - 1]) < 1e-9) {
      if (++run == 15) plateaus.push_back(yaw[i]);
    } else {
      run = 0;
    }
  }
  ASSERT_EQ(plateaus.size(), 5u);
  for (std::size_t k = 1; k < plateaus.size(); ++k) EXPECT_NEAR(std::abs(plateaus[k] - plateaus[k - 1]), kPi / 2, 1e-6);
  auto rot = rotationPerFrame(sc);
  EXPECT_NEAR(*std::max_element(rot.begin(), rot.end()), 0.15, 1e-6);
  // speed about 1 m/frame on the straights, camera height 1.65 above the ground (y = 1.65)
  EXPECT_NEAR((sc.poseAt(20).t - sc.poseAt(19).t).norm(), 1.0, 1e-3);
  expectSamePose(sc.poseAt(0), SE3::identity(), 1e-12);
  // the loop returns to the start
  EXPECT_LT((sc.poseAt(n - 1).t - sc.poseAt(0).t).norm(), 1.5);
  EXPECT_LT((sc.poseAt(sc.scriptFrames()).t - sc.poseAt(0).t).norm(), 1e-6);
  EXPECT_GT(pathLength(sc), 300.0);
  // truncation keeps the path
  ScenarioOptions o;
  o.width = 64;
  o.height = 48;
  o.frames = 50;
  Scenario shortRun(ScenarioKind::StreetTurns, o);
  EXPECT_EQ(shortRun.frames(), 50);
  expectSamePose(shortRun.poseAt(49), sc.poseAt(49), 1e-12);
}

// rpy (like TUM fr1_rpy): fast rotation about all three axes, median ~2 and peak ~6 degrees/frame,
// a few millimetres of translation per frame.
TEST(SynthScenario, RpyRotatesFastAboutAllThreeAxes) {
  const Scenario& sc = cached(ScenarioKind::Rpy, 160, 120);
  EXPECT_EQ(sc.frames(), 360);
  EXPECT_DOUBLE_EQ(sc.fps(), 30.0);
  EXPECT_DOUBLE_EQ(sc.rate(), 0.105);
  EXPECT_EQ(cached(ScenarioKind::Rpy, 640, 480).camera().width, 640);  // default size 640x480
  auto rot = rotationPerFrame(sc);
  ASSERT_EQ(rot.size(), 359u);
  std::vector<double> sorted = rot;
  std::sort(sorted.begin(), sorted.end());
  const double median = sorted[sorted.size() / 2], mx = sorted.back();
  EXPECT_GE(median, 0.030);
  EXPECT_LE(median, 0.042);
  EXPECT_GE(mx, 0.09);
  EXPECT_LE(mx, 0.12);
  EXPECT_NEAR(mx, 0.105, 1e-3);  // the peak is the rate
  // all three axes contribute: the spread of each Euler angle (R = Ry(yaw) Rx(pitch) Rz(roll)) and
  // each camera-axis component of the relative rotations
  std::vector<double> yaw, pitch, roll;
  Eigen::Vector3d axisSum = Eigen::Vector3d::Zero();
  double total = 0;
  for (int i = 0; i < sc.frames(); ++i) {
    const Eigen::Matrix3d R = sc.poseAt(i).R;
    yaw.push_back(std::atan2(R(0, 2), R(2, 2)));
    pitch.push_back(-std::asin(R(1, 2)));
    roll.push_back(std::atan2(R(1, 0), R(1, 1)));
    if (i > 0) {
      const Eigen::Vector3d w = logSO3(sc.poseAt(i - 1).R.transpose() * R);
      axisSum += w.cwiseAbs();
      total += w.norm();
    }
  }
  auto stddev = [](const std::vector<double>& v) {
    double m = 0, q = 0;
    for (double x : v) m += x;
    m /= v.size();
    for (double x : v) q += (x - m) * (x - m);
    return std::sqrt(q / v.size());
  };
  EXPECT_GT(stddev(yaw), 0.1);
  EXPECT_GT(stddev(pitch), 0.1);
  EXPECT_GT(stddev(roll), 0.1);
  for (int k = 0; k < 3; ++k) EXPECT_GT(axisSum[k], 0.25 * total) << "camera axis " << k;
  // yaw about a heading facing the +z wall, within roughly +-40 degrees; pitch and roll within 30
  for (int i = 0; i < sc.frames(); ++i) {
    EXPECT_LT(std::abs(yaw[i]), 0.75) << i;
    EXPECT_LT(std::abs(pitch[i] + 0.1), 0.55) << i;
    EXPECT_LT(std::abs(roll[i]), 0.55) << i;
  }
  // little translation: ~2.5 mm/frame (fr1_rpy: 0.06 m/s), the centre drifts over 8-20 cm per
  // axis (fr1_rpy's first 12 s: 9 / 15 / 21 cm) and stays within 15 cm of its mean
  const double path = pathLength(sc);
  EXPECT_GT(path / (sc.frames() - 1), 0.001);
  EXPECT_LT(path / (sc.frames() - 1), 0.0035);
  EXPECT_LT(path, 1.5);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (int i = 0; i < sc.frames(); ++i) {
    EXPECT_LT((sc.poseAt(i).t - Eigen::Vector3d(0, -1.45, 0)).norm(), 0.15) << i;
    lo = lo.cwiseMin(sc.poseAt(i).t);
    hi = hi.cwiseMax(sc.poseAt(i).t);
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(hi(k) - lo(k), 0.07) << "axis " << k;
    EXPECT_LT(hi(k) - lo(k), 0.25) << "axis " << k;
  }
  // the script repeats exactly after 360 frames
  for (double s : {0.0, 17.5, 200.0}) expectSamePose(sc.poseAt(s + 360), sc.poseAt(s), 1e-9);
}

TEST(SynthScenario, RpyRateScalesThePeakAndThePathIgnoresTheSeed) {
  ScenarioOptions o;
  o.width = 64;
  o.height = 48;
  o.rate = 0.05;
  Scenario slow(ScenarioKind::Rpy, o);
  auto rot = rotationPerFrame(slow);
  const double mx = *std::max_element(rot.begin(), rot.end());
  EXPECT_NEAR(mx, 0.05, 0.005);
  std::sort(rot.begin(), rot.end());
  EXPECT_NEAR(rot[rot.size() / 2], 0.05 / 0.105 * 0.036, 0.006);  // the median scales too
  // translation does not depend on the rate, the path not on the seed; the same seed renders the same
  const Scenario& def = cached(ScenarioKind::Rpy, 160, 120);
  EXPECT_NEAR(pathLength(slow), pathLength(def), 1e-12);
  o.rate = 0.0;
  o.seed = 7;
  o.frames = 20;
  Scenario other(ScenarioKind::Rpy, o), same(ScenarioKind::Rpy, o);
  for (int i : {0, 9, 19}) expectSamePose(other.poseAt(i), def.poseAt(i), 1e-12);
  EXPECT_EQ(maxAbsDiff(other.renderFrame(5).colour, same.renderFrame(5).colour), 0.0);
  EXPECT_EQ(maxAbsDiff(other.renderFrame(5).depth, same.renderFrame(5).depth), 0.0);
  // blur and noise apply as elsewhere
  o.blurSamples = 5;
  o.noiseSigma = 3.0;
  o.width = 160;
  o.height = 120;
  Scenario sharp(ScenarioKind::Rpy, [&] { ScenarioOptions p = o; p.blurSamples = 1; p.noiseSigma = 0; return p; }());
  Scenario effects(ScenarioKind::Rpy, o);
  const int frame = 15;
  RenderedImage a = sharp.renderFrame(frame), b = effects.renderFrame(frame);
  cv::Mat diff;
  cv::absdiff(a.grey, b.grey, diff);
  EXPECT_GT(cv::mean(diff)[0], 2.0);
  EXPECT_EQ(maxAbsDiff(a.depth, b.depth), 0.0);
  EXPECT_EQ(maxAbsDiff(effects.renderFrame(frame).grey, b.grey), 0.0);
}

TEST(SynthScenario, ScenarioNamesRoundTrip) {
  const auto& names = scenarioNames();
  ASSERT_EQ(names.size(), 5u);
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(static_cast<std::size_t>(parseScenarioKind(names[i])), i) << names[i];
    EXPECT_EQ(scenarioName(parseScenarioKind(names[i])), names[i]);
  }
  EXPECT_EQ(parseScenarioKind("rpy"), ScenarioKind::Rpy);
  EXPECT_EQ(scenarioName(ScenarioKind::Rpy), "rpy");
  EXPECT_EQ(names.back(), "rpy");  // appended: the earlier indices are unchanged
  EXPECT_EQ(scenarioName(ScenarioKind::StreetTurns), "street-turns");
  EXPECT_EQ(defaultLayout(ScenarioKind::Rpy), SequenceLayout::Tum);
  try {
    parseScenarioKind("roll");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rpy"), std::string::npos) << e.what();
  }
}

TEST(SynthScenario, PlanarMotionHeadingIsExactIntegral) {
  PlanarMotion m({{10, 0.0, 0.2, 1.0, 1.0}, {5, 0.2, 0.2, 1.0, 0.0}}, Eigen::Vector2d::Zero(), 0.0, false);
  EXPECT_NEAR(m.heading(10), 1.0, 1e-12);
  EXPECT_NEAR(m.heading(15), 2.0, 1e-12);
  EXPECT_NEAR(m.heading(5), 0.25, 1e-12);
  EXPECT_NEAR(m.omega(12), 0.2, 1e-12);
  EXPECT_NEAR(m.speed(12.5), 0.5, 1e-12);
  // straight line at heading 0 moves along +z
  PlanarMotion line({{10, 0, 0, 0.5, 0.5}}, Eigen::Vector2d(1, 2), 0.0, true);
  EXPECT_LT((line.position(4) - Eigen::Vector2d(1, 4)).norm(), 1e-9);
  EXPECT_LT((line.position(14) - Eigen::Vector2d(1, 9)).norm(), 1e-9);  // second lap continues
}

TEST(SynthEffects, NoiseAndBlurChangeTheImage) {
  ScenarioOptions o;
  o.width = 160;
  o.height = 120;
  const Scenario& sharp = cached(ScenarioKind::Spin, 160, 120);
  o.noiseSigma = 5.0;
  Scenario noisy(ScenarioKind::Spin, o);
  o.noiseSigma = 0.0;
  o.blurSamples = 5;
  Scenario blurred(ScenarioKind::Spin, o);
  const int frame = 50;  // inside a fast burst
  RenderedImage s = sharp.renderFrame(frame), n = noisy.renderFrame(frame), b = blurred.renderFrame(frame);
  cv::Mat diff;
  cv::absdiff(s.grey, n.grey, diff);
  double meanNoise = cv::mean(diff)[0];
  EXPECT_NEAR(meanNoise, 5.0 * std::sqrt(2.0 / kPi), 0.6);  // E|N(0, 5)|
  EXPECT_EQ(maxAbsDiff(noisy.renderFrame(frame).grey, n.grey), 0.0);  // deterministic
  EXPECT_GT(maxAbsDiff(noisy.renderFrame(frame + 1).grey, sharp.renderFrame(frame + 1).grey), 0.0);
  cv::absdiff(s.grey, b.grey, diff);
  EXPECT_GT(cv::mean(diff)[0], 3.0);
  EXPECT_EQ(maxAbsDiff(s.depth, b.depth), 0.0);  // depth is the exact pose's
  EXPECT_EQ(maxAbsDiff(s.depth, n.depth), 0.0);
  // blur lowers the image gradient energy
  auto energy = [](const cv::Mat& g) {
    cv::Mat dx;
    cv::Sobel(g, dx, CV_32F, 1, 0);
    return cv::norm(dx, cv::NORM_L2);
  };
  EXPECT_LT(energy(b.grey), 0.8 * energy(s.grey));
}

TEST(SynthEffects, JpegLeavesBlockArtefactsAndKeepsDepth) {
  ScenarioOptions o;
  o.width = 160;
  o.height = 120;
  const Scenario& sharp = cached(ScenarioKind::Spin, 160, 120);
  o.jpegQuality = 75;
  Scenario jpeg(ScenarioKind::Spin, o);
  o.jpegQuality = 10;
  Scenario worse(ScenarioKind::Spin, o);
  const int frame = 20;
  RenderedImage s = sharp.renderFrame(frame), j = jpeg.renderFrame(frame), w = worse.renderFrame(frame);
  // the same image, a few grey levels off, more so at a lower quality; depth untouched
  cv::Mat diff;
  cv::absdiff(s.colour, j.colour, diff);
  const double at75 = cv::mean(diff)[0];
  cv::absdiff(s.colour, w.colour, diff);
  const double at10 = cv::mean(diff)[0];
  EXPECT_GT(at75, 0.3);
  EXPECT_LT(at75, 15.0);  // 160x120 colourful walls: dense corners, chroma subsampling
  std::printf("  mean |colour - jpeg| at quality 75: %.2f, at 10: %.2f grey levels\n", at75, at10);
  EXPECT_GT(at10, 1.5 * at75);
  EXPECT_EQ(maxAbsDiff(s.depth, j.depth), 0.0);
  EXPECT_EQ(maxAbsDiff(jpeg.renderFrame(frame).colour, j.colour), 0.0);  // deterministic
  // grey follows the decoded colour
  cv::Mat grey;
  cv::cvtColor(j.colour, grey, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(maxAbsDiff(grey, j.grey), 0.0);
  // 8x8 blocks: the error jumps more across block borders than inside blocks, at quality 10
  cv::Mat e;
  cv::absdiff(s.grey, w.grey, e);
  e.convertTo(e, CV_32F);
  double across = 0, inside = 0;
  int nAcross = 0, nInside = 0;
  for (int y = 0; y < e.rows; ++y)
    for (int x = 1; x < e.cols; ++x) {
      const double step = std::abs(e.at<float>(y, x) - e.at<float>(y, x - 1));
      if (x % 8 == 0) {
        across += step;
        ++nAcross;
      } else {
        inside += step;
        ++nInside;
      }
    }
  EXPECT_GT(across / nAcross, 1.2 * inside / nInside);
  o.jpegQuality = 101;
  EXPECT_THROW(Scenario(ScenarioKind::Spin, o), Error);
}

TEST(SynthEffects, DepthNoiseGrowsWithTheSquareOfTheDepthAndLeavesTheImage) {
  ScenarioOptions o;
  o.width = 160;
  o.height = 120;
  const Scenario& exact = cached(ScenarioKind::Pioneer, 160, 120);  // floor near, walls far
  o.depthNoise = 0.0014;
  Scenario noisy(ScenarioKind::Pioneer, o);
  const int frame = 20;
  RenderedImage e = exact.renderFrame(frame), n = noisy.renderFrame(frame);
  EXPECT_EQ(maxAbsDiff(e.colour, n.colour), 0.0);  // the image is untouched
  // the error over the exact depth, normalised by depthNoise * z^2, is a unit Gaussian wherever
  // there is depth; where there is none there is still none
  double sum = 0, sumSq = 0;
  std::vector<std::pair<float, float>> zErr;  // (z, |error|)
  for (int y = 0; y < e.depth.rows; ++y)
    for (int x = 0; x < e.depth.cols; ++x) {
      const float z = e.depth.at<float>(y, x), zn = n.depth.at<float>(y, x);
      if (!(z > 0)) {
        EXPECT_EQ(zn, 0.0f);
        continue;
      }
      const double r = (zn - z) / (o.depthNoise * z * z);
      sum += r;
      sumSq += r * r;
      zErr.emplace_back(z, std::abs(zn - z));
    }
  const double count = static_cast<double>(zErr.size());
  ASSERT_GT(count, 10000);
  EXPECT_NEAR(sum / count, 0.0, 0.05);
  EXPECT_NEAR(std::sqrt(sumSq / count), 1.0, 0.05);
  // the nearest and the farthest quarter of the pixels: the mean error grows as the mean z^2
  // (by z alone: a wall facing the camera has thousands of pixels at one z, and ties sorted by error
  // would bias the quarters)
  std::stable_sort(zErr.begin(), zErr.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  auto quarter = [&](std::size_t from) {
    double z2 = 0, err = 0;
    const std::size_t q = zErr.size() / 4;
    for (std::size_t i = from; i < from + q; ++i) z2 += double(zErr[i].first) * zErr[i].first, err += zErr[i].second;
    return std::pair<double, double>(z2 / q, err / q);
  };
  const auto nearQ = quarter(0), farQ = quarter(zErr.size() - zErr.size() / 4);
  ASSERT_GT(farQ.first, 1.5 * nearQ.first) << "too little depth range in the frame to test";
  EXPECT_NEAR(farQ.second / nearQ.second, farQ.first / nearQ.first, 0.15 * farQ.first / nearQ.first);
  EXPECT_EQ(maxAbsDiff(noisy.renderFrame(frame).depth, n.depth), 0.0);  // deterministic
  EXPECT_GT(maxAbsDiff(noisy.renderFrame(frame + 1).depth - exact.renderFrame(frame + 1).depth,
                       n.depth - e.depth),
            0.0);  // a new draw every frame
  o.depthNoise = -0.001;
  EXPECT_THROW(Scenario(ScenarioKind::Spin, o), Error);
  o.depthNoise = 0.2;
  EXPECT_THROW(Scenario(ScenarioKind::Spin, o), Error);
}

TEST(SynthEffects, DepthDistortionIsOneSmoothPatternInEveryFrame) {
  ScenarioOptions o;
  o.width = 160;
  o.height = 120;
  const Scenario& exact = cached(ScenarioKind::Pioneer, 160, 120);
  o.depthDistortion = 0.004;
  Scenario bent(ScenarioKind::Pioneer, o);
  const cv::Mat pattern = depthDistortionPattern(160, 120, o.seed);
  double lo, hi;
  cv::minMaxLoc(pattern, &lo, &hi);
  EXPECT_GE(lo, -1.0);
  EXPECT_LE(hi, 1.0);
  EXPECT_GT(hi - lo, 0.8);  // it bends the depth, not just offsets it
  // smooth: neighbouring pixels differ by far less than the range
  cv::Mat dx;
  cv::absdiff(pattern.colRange(1, 160), pattern.colRange(0, 159), dx);
  cv::minMaxLoc(dx, nullptr, &hi);
  EXPECT_LT(hi, 0.05);
  // every frame: depth error / z^2 is the same pattern times the amount
  for (int frame : {0, 200}) {
    RenderedImage e = exact.renderFrame(frame), b = bent.renderFrame(frame);
    EXPECT_EQ(maxAbsDiff(e.colour, b.colour), 0.0);
    int checked = 0;
    for (int y = 0; y < 120; y += 7)
      for (int x = 0; x < 160; x += 7) {
        const float z = e.depth.at<float>(y, x);
        if (!(z > 0)) continue;
        EXPECT_NEAR((b.depth.at<float>(y, x) - z) / (z * z), 0.004 * pattern.at<float>(y, x), 1e-5) << x << "," << y;
        ++checked;
      }
    EXPECT_GT(checked, 300);
  }
  EXPECT_GT(cv::norm(pattern, depthDistortionPattern(160, 120, o.seed + 1), cv::NORM_INF), 0.1);  // per seed
  o.depthDistortion = 0.2;
  EXPECT_THROW(Scenario(ScenarioKind::Pioneer, o), Error);
}

TEST(SynthScenario, OptionsAreValidated) {
  ScenarioOptions o;
  o.frames = 1;
  EXPECT_THROW(Scenario(ScenarioKind::Spin, o), Error);
  o = {};
  o.rate = -0.1;
  EXPECT_THROW(Scenario(ScenarioKind::Spin, o), Error);
  o = {};
  o.width = 8;
  o.height = 8;
  EXPECT_THROW(Scenario(ScenarioKind::Spin, o), Error);
  o = {};
  o.blurSamples = 0;
  EXPECT_THROW(Scenario(ScenarioKind::Spin, o), Error);
  o = {};
  o.start = -1;
  EXPECT_THROW(Scenario(ScenarioKind::Spin, o), Error);
  o.start = 400;  // past spin's 300-frame script
  EXPECT_THROW(Scenario(ScenarioKind::Spin, o), Error);
  o = {};
  o.burstFrames = 40;
  EXPECT_THROW(Scenario(ScenarioKind::Pioneer, o), Error);  // sustained bursts are spin's
  o.burstFrames = -1;
  EXPECT_THROW(Scenario(ScenarioKind::Spin, o), Error);
  o = {};
  o.burstRamp = 5;  // without --burst-frames
  EXPECT_THROW(Scenario(ScenarioKind::Spin, o), Error);
  o = {};
  o.texture = TextureStyle::Plain;
  EXPECT_THROW(Scenario(ScenarioKind::StreetTurns, o), Error);
  EXPECT_THROW(parseScenarioKind("spinning"), Error);
  EXPECT_EQ(parseScenarioKind("street-turns"), ScenarioKind::StreetTurns);
  EXPECT_THROW(parseSequenceLayout("euroc"), Error);
}

TEST(SynthWriter, TumLayout) {
  test::TempDir dir("synth_tum");
  ScenarioOptions o;
  o.width = 160;
  o.height = 120;
  o.frames = 6;
  Scenario sc(ScenarioKind::Spin, o);
  fs::path out = dir / "seq";
  SequenceSummary s = writeSequence(sc, out, SequenceLayout::Tum);
  EXPECT_EQ(s.frames, 6);
  EXPECT_NEAR(s.seconds, 0.2, 1e-12);
  EXPECT_GT(s.renderFps, 0);
  for (const char* f : {"rgb.txt", "depth.txt", "associations.txt", "groundtruth.txt", "settings.yaml"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_EQ(countLines(out / "rgb.txt", true), 6u);
  EXPECT_EQ(countLines(out / "rgb.txt", false), 9u);  // three '#' header lines
  EXPECT_EQ(countLines(out / "associations.txt", true), 6u);
  EXPECT_TRUE(fs::exists(out / "rgb" / "1000.000000.png"));
  EXPECT_TRUE(fs::exists(out / "depth" / "1000.166667.png"));
  for (const auto& e : fs::recursive_directory_iterator(out))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();

  cv::Mat rgb = cv::imread((out / "rgb" / "1000.033333.png").string(), cv::IMREAD_UNCHANGED);
  cv::Mat d16 = cv::imread((out / "depth" / "1000.033333.png").string(), cv::IMREAD_UNCHANGED);
  RenderedImage ref = sc.renderFrame(1);
  ASSERT_EQ(rgb.type(), CV_8UC3);
  ASSERT_EQ(d16.type(), CV_16U);
  EXPECT_EQ(maxAbsDiff(rgb, ref.colour), 0.0);
  cv::Mat d;
  d16.convertTo(d, CV_32F, 1.0 / kDepthMapFactor);
  EXPECT_LT(maxAbsDiff(d, ref.depth), 0.6 / kDepthMapFactor);

  Trajectory gt = readTumTrajectory(out / "groundtruth.txt");
  ASSERT_EQ(gt.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(gt[i].timestamp, 1000.0 + i / 30.0, 1e-6);
    expectSamePose(gt[i].T_wc, sc.poseAt(i), 1e-7);
  }
  std::string yaml = test::readText(out / "settings.yaml");
  EXPECT_EQ(yaml.rfind("%YAML:1.0\n", 0), 0u);
  for (const char* key : {"Camera.fx: 131.25", "Camera.cx: 79.5", "Camera.cy: 59.5", "Camera.fps: 30.0",
                          "DepthMapFactor: 5000.0", "ORBextractor.nFeatures:", "ThDepth:", "Camera.bf:", "Camera.k3: 0.0"})
    EXPECT_NE(yaml.find(key), std::string::npos) << key;

  // a previous synth output is replaced; a foreign non-empty folder is refused
  o.frames = 3;
  Scenario shorter(ScenarioKind::Spin, o);
  writeSequence(shorter, out, SequenceLayout::Tum);
  EXPECT_EQ(countLines(out / "rgb.txt", true), 3u);
  EXPECT_FALSE(fs::exists(out / "rgb" / "1000.166667.png"));
  test::writeText(dir / "other" / "notes.txt", "mine");
  EXPECT_THROW(writeSequence(shorter, dir / "other", SequenceLayout::Tum), Error);
  EXPECT_TRUE(fs::exists(dir / "other" / "notes.txt"));
}

TEST(SynthWriter, KittiLayout) {
  test::TempDir dir("synth_kitti");
  ScenarioOptions o;
  o.width = 200;
  o.height = 60;
  o.frames = 5;
  Scenario sc(ScenarioKind::StreetTurns, o);
  fs::path out = dir / "seq";
  writeSequence(sc, out, SequenceLayout::Kitti);
  for (const char* f : {"times.txt", "calib.txt", "poses.txt", "settings.yaml", "image_0/000000.png", "image_0/000004.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_FALSE(fs::exists(out / "image_0/000005.png"));
  cv::Mat g = cv::imread((out / "image_0/000002.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(g.type(), CV_8UC1);
  EXPECT_EQ(maxAbsDiff(g, sc.renderFrame(2).grey), 0.0);
  Trajectory traj = readKittiTrajectory(out / "poses.txt", out / "times.txt");
  ASSERT_EQ(traj.size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_NEAR(traj[i].timestamp, i * 0.1, 1e-9);
    expectSamePose(traj[i].T_wc, sc.poseAt(i), 1e-7);
  }
  std::string calib = test::readText(out / "calib.txt");
  EXPECT_EQ(calib.rfind("P0: ", 0), 0u);
  EXPECT_NE(calib.find("\nP1: "), std::string::npos);
  char bf[64];
  std::snprintf(bf, sizeof bf, "%.12e", -sc.camera().fx * 0.54);
  EXPECT_NE(calib.find(bf), std::string::npos);
  std::string yaml = test::readText(out / "settings.yaml");
  EXPECT_NE(yaml.find("ORBextractor.nFeatures: 2000"), std::string::npos);
  EXPECT_NE(yaml.find("Camera.fps: 10.0"), std::string::npos);
  EXPECT_EQ(yaml.find("DepthMapFactor"), std::string::npos);
}

TEST(SynthCli, BadValuesAreOneLineErrors) {
  test::TempDir dir("synth_cli");
  std::string out = (dir / "o").string();
  struct Case {
    std::string args, needle;
  };
  for (const Case& c : {Case{"synth nope --out " + out, "unknown scenario"},
                        Case{"synth spin --out " + out + " --size 10x", "--size"},
                        Case{"synth spin --out " + out + " --size 640", "--size"},
                        Case{"synth spin --out " + out + " --frames 1", "--frames"},
                        Case{"synth spin --out " + out + " --rate -0.1", "--rate"},
                        Case{"synth spin --out " + out + " --layout euroc", "layout"},
                        Case{"synth spin --out " + out + " --start -5", "--start"},
                        Case{"synth spin --out " + out + " --start 500", "--start"},
                        Case{"synth pioneer --out " + out + " --burst-frames 40", "--burst-frames"},
                        Case{"synth spin --out " + out + " --burst-onset 10", "--burst-onset"},
                        Case{"synth spin --out " + out + " --burst-frames 40 --burst-ramp -2", "--burst-ramp"},
                        Case{"synth spin --out " + out + " --texture wood", "--texture"},
                        Case{"synth spin --out " + out + " --room-scale 9", "--room-scale"},
                        Case{"synth spin --out " + out + " --depth-noise -0.001", "--depth-noise"},
                        Case{"synth spin --out " + out + " --depth-distortion 0.5", "--depth-distortion"},
                        Case{"synth street-turns --out " + out + " --room-scale 2", "--room-scale"},
                        Case{"synth street-turns --out " + out + " --texture plain", "--texture"}}) {
    auto r = test::runCli(c.args);
    EXPECT_EQ(r.exitCode, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.needle), std::string::npos) << c.args << "\n" << r.output;
  }
  auto ok = test::runCli("synth slow-pan --out " + out + " --frames 3 --size 64x48 --quiet");
  EXPECT_EQ(ok.exitCode, 0) << ok.output;
  EXPECT_NE(ok.output.find("frames/s"), std::string::npos) << ok.output;
  EXPECT_TRUE(fs::exists(dir / "o" / "groundtruth.txt"));
}

TEST(SynthCli, RpyWritesTumLayout) {
  test::TempDir dir("synth_cli_rpy");
  const fs::path out = dir / "rpy";
  auto r = test::runCli("synth rpy --frames 10 --size 160x120 --quiet --out " + out.string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("synth rpy: 10 frames 160x120"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("tum layout"), std::string::npos) << r.output;
  EXPECT_EQ(countLines(out / "groundtruth.txt", true), 10u);
  EXPECT_EQ(countLines(out / "rgb.txt", true), 10u);
  EXPECT_EQ(countLines(out / "associations.txt", true), 10u);
  EXPECT_TRUE(fs::exists(out / "depth" / "1000.300000.png"));
  EXPECT_TRUE(fs::exists(out / "rgb" / "1000.300000.png"));
  EXPECT_NE(test::readText(out / "settings.yaml").find("DepthMapFactor: 5000.0"), std::string::npos);
  Trajectory gt = readTumTrajectory(out / "groundtruth.txt");
  ASSERT_EQ(gt.size(), 10u);
  ScenarioOptions o;
  o.width = 160;
  o.height = 120;
  o.frames = 10;
  Scenario sc(ScenarioKind::Rpy, o);
  for (int i = 0; i < 10; ++i) expectSamePose(gt[i].T_wc, sc.poseAt(i), 1e-6);
}

TEST(SynthScenario, RepeatedFacadesLookTheSameFromTheTurnedPlace) {
  // --repeat-facades: the buildings near the start, turned half way round about the block's centre
  // onto the third street. A camera on the first street and the camera turned with them see the
  // same near facades (exactly: textures, patches and shading are copied), the far views differ.
  ScenarioOptions o;
  o.width = 320;
  o.height = 120;
  o.repeatFacades = 30;
  const Scenario repeated(ScenarioKind::StreetTurns, o);
  o.repeatFacades = 0;
  const Scenario plain(ScenarioKind::StreetTurns, o);
  // the block's centre: the middle of the lap's extent (its straights are the extremes)
  Eigen::Vector3d lo = repeated.poseAt(0).t, hi = lo;
  for (int i = 1; i < repeated.frames(); ++i) {
    lo = lo.cwiseMin(repeated.poseAt(i).t);
    hi = hi.cwiseMax(repeated.poseAt(i).t);
  }
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  Eigen::Matrix3d half;  // half a turn about the vertical (y) axis
  half << -1, 0, 0, 0, 1, 0, 0, 0, -1;
  const SE3 here = repeated.poseAt(15);
  const SE3 there(half * here.R, half * (here.t - centre) + centre);
  auto sideDifference = [&](const Scenario& sc) {
    Renderer renderer(sc.scene());
    const RenderedImage a = renderer.renderImage(here, sc.camera());
    const RenderedImage b = renderer.renderImage(there, sc.camera());
    const cv::Rect left(0, 0, 25, 80), right(295, 0, 25, 80);  // the nearest facades, above the ground
    cv::Mat d;
    cv::absdiff(a.grey, b.grey, d);
    return std::max(cv::mean(d(left))[0], cv::mean(d(right))[0]);
  };
  EXPECT_LT(sideDifference(repeated), 1.0);
  EXPECT_GT(sideDifference(plain), 15.0);
  // and the copies stand in another place with other surroundings: the views differ as a whole
  Renderer renderer(repeated.scene());
  cv::Mat d;
  cv::absdiff(renderer.renderImage(here, repeated.camera()).grey, renderer.renderImage(there, repeated.camera()).grey, d);
  EXPECT_GT(cv::mean(d(cv::Rect(120, 0, 80, 60)))[0], 5.0) << "the far view (upper middle) is the same too";
  o.repeatFacades = -1;
  EXPECT_THROW(Scenario(ScenarioKind::StreetTurns, o), Error);
  o.repeatFacades = 30;
  EXPECT_THROW(Scenario(ScenarioKind::Pioneer, o), Error);  // the street scenario's
}
