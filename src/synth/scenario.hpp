#pragma once
// Scripted synthetic sequences: a scene, a camera (intrinsics, frame rate) and a camera path
// T_wc(s) over the continuous frame index s, plus the image effects (noise, motion blur).
//
//   slow-pan      RGB-D room, gentle sinusoidal pan (peak `rate`, default 0.008 rad/frame) with
//                 slow translation; the easy control. 30 Hz, 640x480, 300 frames.
//   spin          handheld in the room (like TUM fr1_360): slow stretches at 0.01 rad/frame and
//                 bursts of yaw at `rate` (default 0.10), two with a SUDDEN onset (the rate jumps
//                 in one frame, at frames 40 and 177), two RAMPED (9-10 frames, starting at frames
//                 111 and 233), plus small smooth translation / pitch / roll wobble. 30 Hz, 300 frames.
//                 With `burstFrames` > 0 the yaw script is SUSTAINED bursts instead, repeated: `burstOnset`
//                 slow frames (0.01 rad/frame), then `burstFrames` at `rate` (a sudden onset, or ramped
//                 over `burstRamp` frames), then 40 frames at 0.3 x `rate` (0.03 at the default) and a
//                 sudden stop; the same wobble. 40 frames at 0.10 turn the camera 230 degrees, into
//                 parts of the room it has never seen. Default frames: two bursts.
//   pioneer       robot camera 0.4 m above the floor, looking horizontally, driving a 1.2 m square
//                 at 0.015 m/frame and turning 90 degrees on the spot at `rate` (default 0.10) with
//                 abrupt start and stop (like TUM fr2_pioneer_360). 30 Hz, one lap (430 frames).
//   street-turns  monocular driving at 1.65 m camera height, 1 m/frame cruise (0.6 in turns) at
//                 10 Hz, four sharp right turns of 90 degrees with peak yaw rate `rate` (default
//                 0.15) around a rectangular block loop that returns exactly to the start (loop
//                 closing). 1241x376, f = 0.57 W; default frames: one full lap (~407).
//   rpy           handheld RGB-D in the room turned fast about all three axes with little
//                 translation (like TUM fr1_rpy): roll, pitch and yaw are sums of sines (periods
//                 20-180 frames, the fast ones in bursts that move from roll to pitch to yaw) around
//                 a heading facing the furniture of the +z wall; amplitudes about 24 degrees (roll,
//                 pitch) and 35 degrees (yaw), scaled so that the PEAK rotation between frames is
//                 `rate` (default 0.105, median then ~0.034 rad/frame); the centre drifts over
//                 8-20 cm per axis (~2.5 mm/frame, like fr1_rpy's 0.06 m/s). 30 Hz, 640x480, 360
//                 frames (the script repeats exactly).
//
// World frame (all scenes): y down, x/z horizontal; the street path starts at the origin with the
// identity pose (like KITTI poses). The path does not depend on the seed (the seed picks the
// textures, furniture, buildings and noise). With fewer frames than the default the path is
// TRUNCATED (same speed, not compressed); with more, it continues (the scripts repeat).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "geometry/pinhole_camera.hpp"
#include "geometry/se3.hpp"
#include "io/trajectory.hpp"
#include "synth/planar_motion.hpp"
#include "synth/renderer.hpp"
#include "synth/scene.hpp"

namespace interpslam {

enum class ScenarioKind { SlowPan, Spin, Pioneer, StreetTurns, Rpy };

// "slow-pan", "spin", "pioneer", "street-turns", "rpy" (in enum order).
const std::vector<std::string>& scenarioNames();
ScenarioKind parseScenarioKind(const std::string& name);  // throws Error naming the choices
std::string scenarioName(ScenarioKind kind);

struct ScenarioOptions {
  int frames = 0;              // 0: the scenario's default
  std::uint64_t seed = 1;
  int width = 0, height = 0;   // 0: the scenario's default (640x480 room, 1241x376 street)
  double rate = 0.0;           // peak angular rate of the fast parts (rad/frame); 0: default
  double noiseSigma = 0.0;     // Gaussian image noise, grey levels (same value on B, G, R)
  int blurSamples = 1;         // motion blur: average of this many renders over the exposure
  double exposure = 0.5;       // exposure interval in frame intervals (centred on the frame time)
  // A rolling shutter: seconds from the first row's exposure to the last's (0..1/fps), the middle
  // row at the frame's time (geometry/rolling_shutter.hpp); colour and depth alike. 0: global shutter.
  double readoutTime = 0.0;
  double start = 0.0;          // script position of frame 0 (frames into the script): skips its beginning
  // spin only: sustained bursts (see above); 0 keeps spin's scripted bursts
  int burstFrames = 0;
  int burstOnset = 40;         // slow frames before each sustained burst
  int burstRamp = 0;           // frames over which a sustained burst's rate ramps up (0: sudden)
  // room scenarios: the surfaces' texture style (colourful: dense saturated shapes; plain: painted
  // walls with faint shading and a few sparse shapes, far fewer corners)
  TextureStyle texture = TextureStyle::Colourful;
  // room scenarios: the room's width and length (6 x 5 m) times this (0.5..4); the camera path and
  // the ceiling height stay. At 2 most walls lie beyond an RGB-D camera's ThDepth (3.1 m for TUM
  // settings), where keyframes add fewer points (docs/measurements.md "Sustained bursts").
  double roomScale = 1.0;
  // 1..100: each frame's colour image passes through JPEG at this quality (the blocking and ringing
  // of recompressed RGB, as TUM's JPEG-recompressed sequences have); 0: none (lossless frames)
  int jpegQuality = 0;
  // RGB-D depth noise like a Kinect v1's (Khoshelham and Elberink 2012: axial sigma grows with the
  // square of the depth, 1.4 mm at 1 m, 13 mm at 3 m for `0.0014`): each valid depth pixel gets
  // zero-mean Gaussian noise of sigma depthNoise * z^2 metres (z in metres), deterministic per
  // (seed, frame); 0: exact depth.
  double depthNoise = 0.0;
  // RGB-D depth distortion like an uncalibrated Kinect v1's (Smisek et al. 2011, Herrera et al. 2012:
  // a fixed, smooth pattern over the image whose error grows with z^2): every frame's depth z at
  // pixel (u, v) becomes z + depthDistortion * z^2 * p(u, v), with p in -1..1 the same in every frame
  // (a radial bowl plus two low-frequency waves whose phases come from the seed). The same point
  // seen at another pixel has another error, so the map bends as the camera moves. 0: none.
  double depthDistortion = 0.0;
  // street-turns only: the buildings along the first street whose middles lie within this many
  // metres of the start reappear, turned half way round, along the third street (a false-loop
  // trap: the same facades in another place; StreetLayout::repeatZ). 0: none.
  double repeatFacades = 0.0;
};

// "colourful" | "plain" (the room texture styles a scenario can use)
TextureStyle parseRoomTexture(const std::string& name);  // throws Error naming the choices
std::string roomTextureName(TextureStyle style);

class Scenario {
 public:
  // Validates the options (throws Error naming the option) and builds the scene.
  explicit Scenario(ScenarioKind kind, const ScenarioOptions& options = {});

  ScenarioKind kind() const { return kind_; }
  std::string name() const { return scenarioName(kind_); }
  const ScenarioOptions& options() const { return options_; }  // with defaults filled in
  const PinholeCamera& camera() const { return camera_; }
  const Scene& scene() const { return *scene_; }
  int frames() const { return options_.frames; }
  double rate() const { return options_.rate; }
  double fps() const { return fps_; }
  bool isStreet() const { return kind_ == ScenarioKind::StreetTurns; }
  // Frames of one pass of the script (the default frame count is derived from it).
  double scriptFrames() const { return scriptFrames_; }

  // Camera pose T_wc at the continuous frame index s (frame i is at s = i, time i / fps; with
  // options.start, frame 0 is the script's pose at `start`).
  SE3 poseAt(double s) const { return scriptPose(s + options_.start); }
  double timeAt(double s) const { return s / fps_; }

  // Frame i with the configured blur and noise; depth is the exact depth at pose i, with
  // depthNoise's noise and depthDistortion's pattern where they are set.
  RenderedImage renderFrame(int i) const;
  // A sharp, noise-free render at any pose on the path (e.g. the midpoint s = i + 0.5).
  RenderedImage renderAt(double s) const;
  RenderedImage renderPose(const SE3& T_wc) const;

  // Ground truth of frames 0 .. frames()-1, timestamps t0 + i / fps.
  Trajectory groundTruth(double t0 = 0.0) const;

 private:
  SE3 scriptPose(double s) const;  // at the script position s
  ScenarioKind kind_;
  ScenarioOptions options_;
  PinholeCamera camera_;
  double fps_ = 30.0;
  double scriptFrames_ = 300.0;
  PlanarMotion motion_;
  double rpyScale_ = 1.0;  // rpy: factor on the rotation amplitudes that makes the peak `rate`
  cv::Mat depthPattern_;   // depthDistortion's p(u, v); empty without it
  std::shared_ptr<const Scene> scene_;
};

// Rotation angle between consecutive frames (frames()-1 values), radians.
std::vector<double> rotationPerFrame(const Scenario& scenario);
// Sum of the camera centre displacements between consecutive frames, metres.
double pathLength(const Scenario& scenario);

// Adds zero-mean Gaussian noise (sigma grey levels, the same value on every channel, so the grey
// image gets sigma too), deterministic per (seed, frame). colourF is CV_32FC3.
void addImageNoise(cv::Mat& colourF, double sigma, std::uint64_t seed, int frame);
// Adds zero-mean Gaussian noise of sigma sigmaAt1m * z^2 metres to every depth pixel z > 0 (0 stays
// 0: no depth), deterministic per (seed, frame); noisy depths stay positive. depth is CV_32F metres.
void addDepthNoise(cv::Mat& depth, double sigmaAt1m, std::uint64_t seed, int frame);
// The fixed pattern p(u, v) of ScenarioOptions::depthDistortion (CV_32F, the image's size, values in
// -1..1, deterministic per seed) and its application: z += amount * z^2 * p where z > 0.
cv::Mat depthDistortionPattern(int width, int height, std::uint64_t seed);
void addDepthDistortion(cv::Mat& depth, const cv::Mat& pattern, double amount);

}  // namespace interpslam
