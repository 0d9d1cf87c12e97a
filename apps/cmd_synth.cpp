// interpslam synth: render a scripted synthetic sequence with exact ground truth.
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "synth/scenario.hpp"
#include "synth/sequence_writer.hpp"
#include "util/error.hpp"
#include "util/progress.hpp"

namespace interpslam::cli {

namespace {

struct SynthArgs {
  std::string scenario;
  std::string out;
  int frames = 0;
  long long seed = 1;
  std::string size;
  double rate = 0.0;
  double noise = 0.0;
  int blur = 1;
  double exposure = 0.5;
  double readout = 0.0;
  double start = 0.0;
  int burstFrames = 0, burstOnset = 40, burstRamp = 0;
  std::string texture = "colourful";
  double roomScale = 1.0;
  double repeatFacades = 0.0;
  int jpeg = 0;
  double depthNoise = 0.0, depthDistortion = 0.0;
  std::string layout;
  bool quiet = false;
};

int parsePositive(const std::string& text, const std::string& what) {
  if (text.empty() || text.size() > 5 || text.find_first_not_of("0123456789") != std::string::npos)
    throw Error("--size: " + what + " '" + text + "' is not a whole number (expected WxH, e.g. 640x480)");
  return std::stoi(text);
}

int runSynth(const SynthArgs& a, const CLI::App& app) {
  ScenarioKind kind = parseScenarioKind(a.scenario);
  ScenarioOptions o;
  if (app.count("--frames")) {
    if (a.frames < 2) throw Error("--frames must be at least 2 (got " + std::to_string(a.frames) + ")");
    o.frames = a.frames;
  }
  if (a.seed < 0) throw Error("--seed must be non-negative (got " + std::to_string(a.seed) + ")");
  o.seed = static_cast<std::uint64_t>(a.seed);
  if (!a.size.empty()) {
    auto x = a.size.find('x');
    if (x == std::string::npos) throw Error("--size '" + a.size + "': expected WxH, e.g. 640x480");
    o.width = parsePositive(a.size.substr(0, x), "width");
    o.height = parsePositive(a.size.substr(x + 1), "height");
    if (o.width < 16 || o.height < 16 || o.width > 8192 || o.height > 8192)
      throw Error("--size '" + a.size + "': width and height must be in 16..8192");
  }
  if (app.count("--rate")) {
    if (!(a.rate > 0)) throw Error("--rate must be positive (rad/frame), got " + std::to_string(a.rate));
    o.rate = a.rate;
  }
  if (!(a.noise >= 0)) throw Error("--noise must be >= 0 grey levels, got " + std::to_string(a.noise));
  o.noiseSigma = a.noise;
  if (a.blur < 1) throw Error("--blur must be >= 1 sub-frames (1: no blur), got " + std::to_string(a.blur));
  o.blurSamples = a.blur;
  o.exposure = a.exposure;
  o.readoutTime = a.readout;
  if (!(a.start >= 0)) throw Error("--start must be >= 0 frames into the script, got " + std::to_string(a.start));
  o.start = a.start;
  o.burstFrames = a.burstFrames;
  o.burstOnset = a.burstOnset;
  o.burstRamp = a.burstRamp;
  o.texture = parseRoomTexture(a.texture);
  o.roomScale = a.roomScale;
  o.repeatFacades = a.repeatFacades;
  o.jpegQuality = a.jpeg;
  o.depthNoise = a.depthNoise;
  o.depthDistortion = a.depthDistortion;
  SequenceLayout layout = a.layout.empty() ? defaultLayout(kind) : parseSequenceLayout(a.layout);

  Scenario scenario(kind, o);
  Progress progress("synth " + scenario.name(), static_cast<std::size_t>(scenario.frames()), a.quiet);
  SequenceSummary s = writeSequence(scenario, a.out, layout,
                                    [&](int done, int) { progress.update(static_cast<std::size_t>(done)); });
  progress.finish();
  std::printf("synth %s: %d frames %dx%d (%.1f s at %.0f Hz), %s layout in %s\n", scenario.name().c_str(), s.frames,
              s.width, s.height, s.seconds, s.fps, sequenceLayoutName(s.layout).c_str(), s.out.string().c_str());
  char depthNoise[64] = "";
  if (o.depthNoise > 0 || o.depthDistortion > 0)
    std::snprintf(depthNoise, sizeof depthNoise, ", depth noise %.4f, distortion %.4f m at 1 m", o.depthNoise,
                  o.depthDistortion);
  std::printf("  path %.2f m, max rotation %.4f rad/frame, rate %.3f, noise %.1f, blur %d%s%s\n", s.pathLength,
              s.maxRotationPerFrame, scenario.rate(), o.noiseSigma, o.blurSamples,
              o.jpegQuality > 0 ? (", jpeg " + std::to_string(o.jpegQuality)).c_str() : "", depthNoise);
  std::printf("  render %.1f frames/s (%.1f ms/frame), total %.1f s\n", s.renderFps,
              s.frames > 0 ? 1000.0 * s.renderSeconds / s.frames : 0.0, s.totalSeconds);
  return 0;
}

}  // namespace

void addSynthCommand(CLI::App& root, Commands& cmds) {
  auto args = std::make_shared<SynthArgs>();
  auto* app = root.add_subcommand(
      "synth",
      "Render a synthetic sequence with exact ground truth.\n"
      "Scenarios: slow-pan (RGB-D room, gentle pan, 300 frames), spin (handheld in the room, bursts of fast\n"
      "yaw with sudden and ramped onsets, 300 frames), pioneer (robot camera 0.4 m high, drives and turns on\n"
      "the spot, one lap), street-turns (monocular driving, 90-degree turns around a block loop that returns\n"
      "to the start, one lap, 10 Hz), rpy (handheld in the room turned fast about roll, pitch and yaw with\n"
      "little translation, like TUM fr1_rpy, 360 frames). A smaller --frames truncates the path (it is not compressed); a larger\n"
      "one continues it (the scripts repeat).");
  app->add_option("scenario", args->scenario, "slow-pan | spin | pioneer | street-turns | rpy")->required();
  app->add_option("--out", args->out, "output folder (new, empty, or a previous synth output, which is replaced)")
      ->required();
  app->add_option("--frames", args->frames, "number of frames (default: the scenario's; >= 2)");
  app->add_option("--seed", args->seed, "seed for textures, scene layout and noise (default 1)");
  app->add_option("--size", args->size, "image size WxH (default 640x480 room, 1241x376 street)");
  app->add_option("--rate", args->rate,
                  "peak angular rate of the fast parts, rad/frame (default: spin/pioneer 0.10, street-turns 0.15, "
                  "slow-pan 0.008, rpy 0.105)");
  app->add_option("--noise", args->noise, "Gaussian image noise sigma in grey levels (default 0)");
  app->add_option("--blur", args->blur, "motion blur: sub-renders averaged over the exposure (default 1: none)");
  app->add_option("--exposure", args->exposure, "exposure for --blur, in frame intervals, 0..1 (default 0.5)");
  app->add_option("--readout-time", args->readout,
                  "rolling shutter: seconds from the first row's exposure to the last's, 0..1/fps (default 0: a global "
                  "shutter); colour and depth alike, e.g. 0.02 as a Kinect v1's colour camera");
  app->add_option("--start", args->start,
                  "begin this many frames into the scenario's script (default 0), e.g. 100 for spin's ramped onset");
  app->add_option("--burst-frames", args->burstFrames,
                  "spin: sustained bursts of this many frames at --rate (sudden onset), each after --burst-onset slow "
                  "frames and followed by 40 frames at 0.3 x --rate; default frames: two bursts (0: spin's scripted "
                  "bursts)");
  app->add_option("--burst-onset", args->burstOnset, "with --burst-frames: slow frames before each burst (default 40)");
  app->add_option("--texture", args->texture,
                  "room scenarios: colourful (dense saturated shapes, the default) or plain (painted walls, faint "
                  "shading, sparse shapes)");
  app->add_option("--room-scale", args->roomScale,
                  "room scenarios: the room's width and length times this, 0.5..4 (default 1: 6 x 5 m)");
  app->add_option("--repeat-facades", args->repeatFacades,
                  "street-turns: the buildings along the first street within this many metres of the start "
                  "reappear, turned half way round, along the third street (the same facades in another place: "
                  "a false-loop trap); default 0: none");
  app->add_option("--burst-ramp", args->burstRamp,
                  "with --burst-frames: frames over which each burst's rate ramps up (default 0: a sudden onset)");
  app->add_option("--jpeg", args->jpeg,
                  "JPEG quality 1..100: each colour frame passes through JPEG at it (the artefacts of recompressed "
                  "RGB, as in TUM's sequences; the files stay PNG); default 0: none");
  app->add_option("--depth-noise", args->depthNoise,
                  "RGB-D depth noise like a Kinect v1's: Gaussian, sigma = this x depth^2 metres (0.0014: 1.4 mm at "
                  "1 m, 13 mm at 3 m); default 0: exact depth");
  app->add_option("--depth-distortion", args->depthDistortion,
                  "RGB-D depth distortion like an uncalibrated Kinect v1's: a fixed smooth pattern p(u,v) in -1..1, "
                  "depth += this x depth^2 x p metres (0.002: up to 2 mm at 1 m, 18 mm at 3 m); default 0: none");
  app->add_option("--layout", args->layout, "tum | kitti (default: tum for room scenarios, kitti for street-turns)");
  app->add_flag("--quiet", args->quiet, "no progress line");
  cmds.push_back({app, [args, app] { return runSynth(*args, *app); }});
}

}  // namespace interpslam::cli
