#include "synth/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "geometry/rolling_shutter.hpp"
#include "synth/random.hpp"
#include "util/error.hpp"

namespace interpslam {

namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Matrix3d rotY(double a) {
  Eigen::Matrix3d R;
  R << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return R;
}
Eigen::Matrix3d rotX(double a) {
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return R;
}
Eigen::Matrix3d rotZ(double a) {
  Eigen::Matrix3d R;
  R << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return R;
}

// camera orientation from yaw (about world y), pitch (about camera x; > 0 looks up), roll
Eigen::Matrix3d orientation(double yaw, double pitch, double roll) { return rotY(yaw) * rotX(pitch) * rotZ(roll); }

double wave(double s, double amplitude, double period, double phase = 0.0) {
  return amplitude * std::sin(2 * kPi * s / period + phase);
}

PlanarMotion spinScript(double r) {
  const double w = 0.01;
  std::vector<MotionSegment> segs = {
      {40, w, w, 0, 0},                      // slow
      {28, r, r, 0, 0}, {8, r, w, 0, 0},     // SUDDEN onset at 40, ramped stop
      {35, w, w, 0, 0},                      // slow
      {9, w, r, 0, 0}, {22, r, r, 0, 0},     // RAMPED onset at 111, sudden stop at 142
      {35, w, w, 0, 0},                      // slow
      {18, -r, -r, 0, 0}, {8, -r, w, 0, 0},  // SUDDEN onset (turning back) at 177
      {30, w, w, 0, 0},                      // slow
      {10, w, r, 0, 0}, {25, r, r, 0, 0}, {10, r, w, 0, 0},  // RAMPED onset at 233
      {22, w, w, 0, 0},                      // slow to frame 300
  };
  return PlanarMotion(std::move(segs), Eigen::Vector2d::Zero(), 0.0, true);
}

// Sustained bursts: slow, a long burst at r (sudden or ramped onset, sudden stop into 0.3 r), 0.3 r,
// then a sudden stop; one period of this repeats.
PlanarMotion sustainedSpinScript(double r, int burst, int onset, int ramp) {
  const double w = 0.01, after = 0.3 * r;
  std::vector<MotionSegment> segs;
  if (onset > 0) segs.push_back({static_cast<double>(onset), w, w, 0, 0});
  if (ramp > 0) segs.push_back({static_cast<double>(ramp), w, r, 0, 0});
  segs.push_back({static_cast<double>(burst), r, r, 0, 0});
  segs.push_back({40, after, after, 0, 0});
  return PlanarMotion(std::move(segs), Eigen::Vector2d::Zero(), 0.0, true);
}

PlanarMotion pioneerScript(double r) {
  const double side = 1.2, speed = 0.015;
  std::vector<MotionSegment> segs;
  for (int k = 0; k < 4; ++k) {
    if (k == 0) segs.push_back({5, 0, 0, 0, 0});           // standing
    segs.push_back({side / speed, 0, 0, speed, speed});    // drive (abrupt start and stop)
    segs.push_back({5, 0, 0, 0, 0});                       // standing
    const double turn = kPi / 2 / r;
    segs.push_back({turn, r, r, 0, 0});                    // turn on the spot, abrupt
    // stand until the next whole frame so that every turn starts exactly at a frame
    segs.push_back({5 + std::ceil(turn) - turn, 0, 0, 0, 0});
  }
  return PlanarMotion(std::move(segs), Eigen::Vector2d(-0.6, -0.6), 0.0, true);
}

PlanarMotion streetScript(double r) {
  const double cruise = 1.0, turnSpeed = 0.6, brake = 10;
  const double quarter = kPi / 2 / r;                 // frames of a 90-degree turn at full rate
  const double ramp = std::min(6.0, 0.4 * quarter);  // onset / offset of the yaw rate
  const double hold = quarter - ramp;                 // ramps contribute ramp * r in total
  auto corner = [&](std::vector<MotionSegment>& s) {
    s.push_back({brake, 0, 0, cruise, turnSpeed});
    s.push_back({ramp, 0, r, turnSpeed, turnSpeed});
    s.push_back({hold, r, r, turnSpeed, turnSpeed});
    s.push_back({ramp, r, 0, turnSpeed, turnSpeed});
    s.push_back({brake, 0, 0, turnSpeed, cruise});
  };
  auto straight = [&](std::vector<MotionSegment>& s, double metres) { s.push_back({metres / cruise, 0, 0, cruise, cruise}); };
  std::vector<MotionSegment> segs;
  straight(segs, 40);
  corner(segs);
  straight(segs, 50);
  corner(segs);
  straight(segs, 80);
  corner(segs);
  straight(segs, 50);
  corner(segs);
  straight(segs, 40);
  return PlanarMotion(std::move(segs), Eigen::Vector2d::Zero(), 0.0, true);
}

// rpy: roll, pitch, yaw offsets (radians, before the amplitude scale) at the script position s.
// Every period divides 360 frames, so the script repeats exactly after 360 frames. The fast
// oscillations of each axis are modulated by a smooth burst envelope (roll peaks at frame 60,
// pitch at 180, yaw at 300) so that fast and moderate stretches alternate as in fr1_rpy.
Eigen::Vector3d rpyAngles(double s) {
  auto burst = [s](double centre) {
    const double c = 0.5 * (1 + std::cos(2 * kPi * (s - centre) / 360));
    return 0.1 + 0.9 * c * c * c;
  };
  const double yaw = wave(s, 0.18, 180, 0.3) + burst(300) * (wave(s, 0.36, 30, 0.5) + wave(s, 0.13, 24, 2.0));
  const double pitch = wave(s, 0.10, 120, 1.0) + burst(180) * (wave(s, 0.27, 36, 0.5) + wave(s, 0.095, 20, 2.0));
  const double roll = wave(s, 0.08, 90, 2.0) + burst(60) * (wave(s, 0.27, 30, 0.5) + wave(s, 0.095, 20, 2.0));
  return {roll, pitch, yaw};
}

constexpr double kRpyScript = 360;

SE3 rpyPose(double s, double scale) {
  const Eigen::Vector3d a = scale * rpyAngles(s);
  // heading 0 faces the +z wall; slightly looking down
  const Eigen::Matrix3d R = orientation(a.z(), -0.10 + a.y(), a.x());
  // the centre drifts over 8-20 cm per axis at about 2.5 mm/frame, as fr1_rpy's first 12 s
  // (ranges 9 / 15 / 21 cm, 6 cm/s): enough baseline for a monocular start
  Eigen::Vector3d c(wave(s, 0.04, 360, 0.3) + wave(s, 0.008, 40, 1.1), -1.45 + wave(s, 0.06, 180, 0.8),
                    wave(s, 0.09, 360, 1.0) + wave(s, 0.008, 45, 2.0));
  return {R, c};
}

// The amplitude scale whose peak rotation between consecutive integer script positions (over one
// full period) is `rate`: proportional, refined for the slight non-linearity.
double rpyScaleFor(double rate) {
  auto peak = [](double scale) {
    double mx = 0;
    Eigen::Matrix3d prev = rpyPose(0, scale).R;
    for (int i = 1; i <= static_cast<int>(kRpyScript); ++i) {
      Eigen::Matrix3d cur = rpyPose(i, scale).R;
      mx = std::max(mx, rotationAngle(prev.transpose() * cur));
      prev = cur;
    }
    return mx;
  };
  double scale = 1.0;
  for (int it = 0; it < 4; ++it) {
    const double p = peak(scale);
    if (!(p > 1e-12)) break;
    scale *= rate / p;
  }
  return scale;
}

StreetLayout streetLayoutFor(const PlanarMotion& m) {
  // the straights lie on x = X0 (first/last), z = Z1 (second), x = X1 (third), z = Z0 (fourth)
  const auto& segs = m.segments();
  std::vector<Eigen::Vector2d> mids;
  for (std::size_t i = 0; i < segs.size(); ++i)
    if (segs[i].omega0 == 0 && segs[i].omega1 == 0 && segs[i].speed0 == segs[i].speed1)
      mids.push_back(m.position(m.segmentStart(i) + segs[i].frames / 2));
  const double X0 = mids[0].x(), Z1 = mids[1].y(), X1 = mids[2].x(), Z0 = mids[3].y();
  StreetLayout L;
  const double margin = 55;
  L.roadX = {X0 - margin, X0, 0.5 * (X0 + X1), X1, X1 + margin};
  L.roadZ = {Z0 - margin, Z0, 0.5 * (Z0 + Z1), Z1, Z1 + margin};
  L.roadHalfWidth = 8.0;
  L.groundY = 1.65;
  L.minX = X0 - 2 * margin;
  L.maxX = X1 + 2 * margin;
  L.minZ = Z0 - 2 * margin;
  L.maxZ = Z1 + 2 * margin;
  return L;
}

void requireOption(bool ok, const std::string& option, const std::string& problem) {
  if (!ok) throw Error(option + ": " + problem);
}

}  // namespace

const std::vector<std::string>& scenarioNames() {
  static const std::vector<std::string> names = {"slow-pan", "spin", "pioneer", "street-turns", "rpy"};
  return names;
}

ScenarioKind parseScenarioKind(const std::string& name) {
  if (name == "slow-pan") return ScenarioKind::SlowPan;
  if (name == "spin") return ScenarioKind::Spin;
  if (name == "pioneer") return ScenarioKind::Pioneer;
  if (name == "street-turns") return ScenarioKind::StreetTurns;
  if (name == "rpy") return ScenarioKind::Rpy;
  throw Error("unknown scenario '" + name + "' (expected slow-pan, spin, pioneer, street-turns or rpy)");
}

std::string scenarioName(ScenarioKind kind) { return scenarioNames()[static_cast<int>(kind)]; }

TextureStyle parseRoomTexture(const std::string& name) {
  if (name == "colourful") return TextureStyle::Colourful;
  if (name == "plain") return TextureStyle::Plain;
  throw Error("--texture: unknown texture '" + name + "' (expected colourful or plain)");
}

std::string roomTextureName(TextureStyle style) {
  return style == TextureStyle::Plain ? "plain" : style == TextureStyle::Muted ? "muted" : "colourful";
}

Scenario::Scenario(ScenarioKind kind, const ScenarioOptions& options) : kind_(kind), options_(options) {
  ScenarioOptions& o = options_;
  requireOption(o.frames == 0 || o.frames >= 2, "--frames", "must be at least 2 (got " + std::to_string(o.frames) + ")");
  requireOption(o.frames <= 1000000, "--frames", "too large (got " + std::to_string(o.frames) + ")");
  requireOption((o.width == 0) == (o.height == 0), "--size", "give both width and height");
  requireOption(o.width == 0 || (o.width >= 16 && o.width <= 8192 && o.height >= 16 && o.height <= 8192), "--size",
                "width and height must be in 16..8192 (got " + std::to_string(o.width) + "x" +
                    std::to_string(o.height) + ")");
  requireOption(std::isfinite(o.rate) && o.rate >= 0, "--rate", "must be a positive number of rad/frame");
  requireOption(o.rate <= 1.0, "--rate", "at most 1.0 rad/frame (got " + std::to_string(o.rate) + ")");
  requireOption(std::isfinite(o.noiseSigma) && o.noiseSigma >= 0 && o.noiseSigma <= 100, "--noise",
                "sigma must be in 0..100 grey levels");
  requireOption(o.blurSamples >= 1 && o.blurSamples <= 64, "--blur", "samples must be in 1..64 (1: no blur)");
  requireOption(o.jpegQuality >= 0 && o.jpegQuality <= 100, "--jpeg",
                "quality must be in 1..100 (0: none), got " + std::to_string(o.jpegQuality));
  requireOption(std::isfinite(o.depthNoise) && o.depthNoise >= 0 && o.depthNoise <= 0.1, "--depth-noise",
                "sigma at 1 m must be in 0..0.1 metres (Kinect v1: about 0.0014)");
  requireOption(std::isfinite(o.depthDistortion) && o.depthDistortion >= 0 && o.depthDistortion <= 0.1,
                "--depth-distortion", "amount at 1 m must be in 0..0.1 metres");
  requireOption(std::isfinite(o.exposure) && o.exposure >= 0 && o.exposure <= 1, "--exposure",
                "must be in 0..1 frame intervals");
  requireOption(std::isfinite(o.start) && o.start >= 0 && o.start <= 1000000, "--start",
                "must be a script position of 0 or more frames");
  requireOption(o.burstFrames >= 0 && o.burstFrames <= 100000, "--burst-frames",
                "must be in 0..100000 frames (got " + std::to_string(o.burstFrames) + ")");
  requireOption(o.burstOnset >= 0 && o.burstOnset <= 100000, "--burst-onset",
                "must be in 0..100000 frames (got " + std::to_string(o.burstOnset) + ")");
  requireOption(o.burstRamp >= 0 && o.burstRamp <= 100000, "--burst-ramp",
                "must be in 0..100000 frames (got " + std::to_string(o.burstRamp) + ")");
  requireOption(o.texture == TextureStyle::Colourful || o.texture == TextureStyle::Plain, "--texture",
                "expected colourful or plain");
  requireOption(o.texture == TextureStyle::Colourful || kind != ScenarioKind::StreetTurns, "--texture",
                "applies to the room scenarios only");
  requireOption(std::isfinite(o.roomScale) && o.roomScale >= 0.5 && o.roomScale <= 4, "--room-scale",
                "must be in 0.5..4 (times the 6 x 5 m room)");
  requireOption(o.roomScale == 1.0 || kind != ScenarioKind::StreetTurns, "--room-scale",
                "applies to the room scenarios only");
  requireOption(std::isfinite(o.repeatFacades) && o.repeatFacades >= 0 && o.repeatFacades <= 1000,
                "--repeat-facades", "must be in 0..1000 metres");
  requireOption(o.repeatFacades == 0 || kind == ScenarioKind::StreetTurns, "--repeat-facades",
                "applies to the street-turns scenario only");
  const bool sustained = o.burstFrames > 0;
  requireOption(!sustained || kind == ScenarioKind::Spin, "--burst-frames", "applies to the spin scenario only");
  requireOption(sustained || (o.burstOnset == 40 && o.burstRamp == 0), o.burstRamp ? "--burst-ramp" : "--burst-onset",
                "needs --burst-frames (sustained bursts of the spin scenario)");

  const bool street = kind == ScenarioKind::StreetTurns;
  if (o.width == 0) {
    o.width = street ? 1241 : 640;
    o.height = street ? 376 : 480;
  }
  if (o.rate == 0)
    o.rate = kind == ScenarioKind::SlowPan ? 0.008 : street ? 0.15 : kind == ScenarioKind::Rpy ? 0.105 : 0.10;
  fps_ = street ? 10.0 : 30.0;
  requireOption(std::isfinite(o.readoutTime) && o.readoutTime >= 0 && o.readoutTime <= 1.0 / fps_, "--readout-time",
                "must be in 0 .. one frame interval (" + std::to_string(1.0 / fps_) + " s), got " +
                    std::to_string(o.readoutTime));
  camera_.width = o.width;
  camera_.height = o.height;
  camera_.fx = camera_.fy = street ? 0.57 * o.width : 525.0 * o.width / 640.0;
  camera_.cx = (o.width - 1) / 2.0;
  camera_.cy = (o.height - 1) / 2.0;

  switch (kind) {
    case ScenarioKind::SlowPan: scriptFrames_ = 300; break;
    case ScenarioKind::Spin:
      motion_ = sustained ? sustainedSpinScript(o.rate, o.burstFrames, o.burstOnset, o.burstRamp) : spinScript(o.rate);
      scriptFrames_ = motion_.duration();
      break;
    case ScenarioKind::Pioneer:
      motion_ = pioneerScript(o.rate);
      scriptFrames_ = motion_.duration();
      break;
    case ScenarioKind::StreetTurns:
      motion_ = streetScript(o.rate);
      scriptFrames_ = motion_.duration();
      break;
    case ScenarioKind::Rpy:
      rpyScale_ = rpyScaleFor(o.rate);
      scriptFrames_ = kRpyScript;
      break;
  }
  // spin and slow-pan: 300 frames, rpy 360; pioneer and street: a full lap (ending on the start pose)
  requireOption(o.start < scriptFrames_ - 1, "--start",
                "past the end of the script (" + std::to_string(static_cast<int>(scriptFrames_)) + " frames)");
  if (o.frames == 0 && sustained) {
    o.frames = static_cast<int>(std::ceil(2 * scriptFrames_ - o.start - 1e-9));  // two bursts
  } else if (o.frames == 0) {
    o.frames = static_cast<int>(std::ceil(scriptFrames_ - o.start - 1e-9)) +
               (kind == ScenarioKind::Spin || kind == ScenarioKind::SlowPan || kind == ScenarioKind::Rpy ? 0 : 1);
  }
  RoomLayout room;
  room.textures = o.texture;
  room.xMin *= o.roomScale;
  room.xMax *= o.roomScale;
  room.zMin *= o.roomScale;
  room.zMax *= o.roomScale;
  StreetLayout streets;
  if (street) {
    streets = streetLayoutFor(motion_);
    streets.repeatZ = o.repeatFacades;
  }
  scene_ = std::make_shared<const Scene>(street ? buildStreetScene(o.seed, streets) : buildRoomScene(o.seed, room));
  if (o.depthDistortion > 0) depthPattern_ = depthDistortionPattern(o.width, o.height, o.seed);
}

SE3 Scenario::scriptPose(double s) const {
  const double r = options_.rate;
  switch (kind_) {
    case ScenarioKind::SlowPan: {
      const double period = 400;
      const double yaw = 0.3 + r * period / (2 * kPi) * std::sin(2 * kPi * s / period);
      const double pitch = -0.08 + wave(s, 0.06, 530);
      const double roll = wave(s, 0.02, 610, 1.0);
      Eigen::Vector3d c(wave(s, 0.4, 600), -1.5 + wave(s, 0.05, 350), -0.3 + wave(s, 0.25, 450, 0.7));
      return {orientation(yaw, pitch, roll), c};
    }
    case ScenarioKind::Spin: {
      const double yaw = motion_.heading(s);
      const double pitch = -0.08 + wave(s, 0.04, 90) + wave(s, 0.01, 45, 0.4);
      const double roll = wave(s, 0.025, 70, 0.5);
      Eigen::Vector3d c(wave(s, 0.06, 97, 0.3) + wave(s, 0.03, 41), -1.45 + wave(s, 0.03, 73),
                        wave(s, 0.06, 113, 1.0) + wave(s, 0.03, 37, 2.0));
      return {orientation(yaw, pitch, roll), c};
    }
    case ScenarioKind::Pioneer: {
      Eigen::Vector2d p = motion_.position(s);
      return {rotY(motion_.heading(s)), Eigen::Vector3d(p.x(), -0.4, p.y())};
    }
    case ScenarioKind::StreetTurns: {
      Eigen::Vector2d p = motion_.position(s);
      return {rotY(motion_.heading(s)), Eigen::Vector3d(p.x(), 0.0, p.y())};
    }
    case ScenarioKind::Rpy: return rpyPose(s, rpyScale_);
  }
  return {};
}

RenderedImage Scenario::renderPose(const SE3& T_wc) const {
  return Renderer(*scene_).renderImage(T_wc, camera_);
}

RenderedImage Scenario::renderAt(double s) const { return renderPose(poseAt(s)); }

RenderedImage Scenario::renderFrame(int i) const {
  Renderer renderer(*scene_);
  const int S = options_.blurSamples;
  cv::Mat colour, depth;
  // the camera at frame position s; with a rolling shutter, one pose per row (row y exposed
  // readoutTime * (y - middle) / rows after the frame's time; the depth too)
  std::vector<SE3> rowPoses;
  auto render = [&](double s, cv::Mat* c, cv::Mat* d) {
    if (options_.readoutTime <= 0) return renderer.render(poseAt(s), camera_, c, d);
    const RollingShutter shutter{options_.readoutTime};
    rowPoses.resize(static_cast<std::size_t>(camera_.height));
    for (int y = 0; y < camera_.height; ++y) rowPoses[y] = poseAt(s + shutter.rowTime(y, camera_.height) * fps_);
    renderer.render(rowPoses, camera_, c, d);
  };
  if (S <= 1 || options_.exposure <= 0) {
    render(i, &colour, &depth);
  } else {
    // sub-frames spread evenly over the exposure interval centred on the frame time
    cv::Mat sub, subDepth;
    for (int j = 0; j < S; ++j) {
      double s = i + options_.exposure * ((j + 0.5) / S - 0.5);
      bool centre = (S % 2 == 1) && j == S / 2;
      render(s, &sub, centre ? &depth : nullptr);
      if (j == 0) colour = sub.clone();
      else colour += sub;
    }
    colour *= 1.0 / S;
    if (depth.empty()) render(i, nullptr, &depth);
  }
  if (options_.noiseSigma > 0) addImageNoise(colour, options_.noiseSigma, options_.seed, i);
  if (options_.depthNoise > 0) addDepthNoise(depth, options_.depthNoise, options_.seed, i);
  if (options_.depthDistortion > 0) addDepthDistortion(depth, depthPattern_, options_.depthDistortion);
  RenderedImage out = toRenderedImage(colour, depth);
  if (options_.jpegQuality > 0) {
    std::vector<std::uint8_t> bytes;
    cv::imencode(".jpg", out.colour, bytes, {cv::IMWRITE_JPEG_QUALITY, options_.jpegQuality});
    out.colour = cv::imdecode(bytes, cv::IMREAD_COLOR);
    cv::cvtColor(out.colour, out.grey, cv::COLOR_BGR2GRAY);
  }
  return out;
}

Trajectory Scenario::groundTruth(double t0) const {
  Trajectory traj;
  traj.reserve(options_.frames);
  for (int i = 0; i < options_.frames; ++i) traj.push_back({t0 + i / fps_, poseAt(i)});
  return traj;
}

std::vector<double> rotationPerFrame(const Scenario& scenario) {
  std::vector<double> out;
  SE3 prev = scenario.poseAt(0);
  for (int i = 1; i < scenario.frames(); ++i) {
    SE3 cur = scenario.poseAt(i);
    out.push_back(rotationAngle(prev.R.transpose() * cur.R));
    prev = cur;
  }
  return out;
}

double pathLength(const Scenario& scenario) {
  double len = 0;
  Eigen::Vector3d prev = scenario.poseAt(0).t;
  for (int i = 1; i < scenario.frames(); ++i) {
    Eigen::Vector3d cur = scenario.poseAt(i).t;
    len += (cur - prev).norm();
    prev = cur;
  }
  return len;
}

void addImageNoise(cv::Mat& colourF, double sigma, std::uint64_t seed, int frame) {
  cv::RNG rng(mixSeed(mixSeed(seed, 0x6E6F697365ull), static_cast<std::uint64_t>(frame)));
  cv::Mat noise(colourF.rows, colourF.cols, CV_32F);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  for (int y = 0; y < colourF.rows; ++y) {
    auto* c = colourF.ptr<cv::Vec3f>(y);
    const float* n = noise.ptr<float>(y);
    for (int x = 0; x < colourF.cols; ++x) c[x] += cv::Vec3f(n[x], n[x], n[x]);
  }
}

cv::Mat depthDistortionPattern(int width, int height, std::uint64_t seed) {
  cv::RNG rng(mixSeed(seed, 0x6469737474ull));
  // two waves of 0.5..1.5 cycles across the image in random directions and phases
  double fx[2], fy[2], phase[2];
  for (int k = 0; k < 2; ++k) {
    const double angle = rng.uniform(0.0, 2.0 * std::numbers::pi), cycles = rng.uniform(0.5, 1.5);
    fx[k] = cycles * std::cos(angle) / width;
    fy[k] = cycles * std::sin(angle) / width;
    phase[k] = rng.uniform(0.0, 2.0 * std::numbers::pi);
  }
  cv::Mat p(height, width, CV_32F);
  const double cx = 0.5 * width, cy = 0.5 * height, r2max = cx * cx + cy * cy;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double r2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / r2max;  // 0 at the centre, 1 at a corner
      double v = 0.6 * (2.0 * r2 - 1.0);
      for (int k = 0; k < 2; ++k) v += 0.2 * std::cos(2.0 * std::numbers::pi * (fx[k] * x + fy[k] * y) + phase[k]);
      p.at<float>(y, x) = static_cast<float>(v);
    }
  return p;
}

void addDepthDistortion(cv::Mat& depth, const cv::Mat& pattern, double amount) {
  const float a = static_cast<float>(amount);
  for (int y = 0; y < depth.rows; ++y) {
    float* d = depth.ptr<float>(y);
    const float* p = pattern.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x)
      if (d[x] > 0) d[x] = std::max(d[x] + a * d[x] * d[x] * p[x], 0.5f * d[x]);
  }
}

void addDepthNoise(cv::Mat& depth, double sigmaAt1m, std::uint64_t seed, int frame) {
  cv::RNG rng(mixSeed(mixSeed(seed, 0x6465707468ull), static_cast<std::uint64_t>(frame)));
  cv::Mat noise(depth.rows, depth.cols, CV_32F);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  const float k = static_cast<float>(sigmaAt1m);
  for (int y = 0; y < depth.rows; ++y) {
    float* d = depth.ptr<float>(y);
    const float* n = noise.ptr<float>(y);
    for (int x = 0; x < depth.cols; ++x) {
      if (!(d[x] > 0)) continue;
      const float z = d[x] + k * d[x] * d[x] * n[x];
      d[x] = std::max(z, 0.5f * d[x]);  // so a far tail of the Gaussian never makes a depth negative
    }
  }
}

}  // namespace interpslam
