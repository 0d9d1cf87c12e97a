#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include "commands.hpp"
#include "run/sequence_runner.hpp"
#include "util/interrupt.hpp"
#include "util/parse.hpp"

namespace interpslam::cli {

namespace {

// A yes|no option's value: unset when not given (empty); an error line naming the option otherwise.
std::optional<bool> yesNo(const std::string& option, const std::string& value) {
  if (value.empty()) return std::nullopt;
  if (value == "yes") return true;
  if (value == "no") return false;
  throw Error(option + ": expected yes or no, got '" + value + "'");
}

}  // namespace

void addRunCommand(CLI::App& root, Commands& cmds) {
  auto* app = root.add_subcommand("run", "Run SLAM on a dataset (TUM, KITTI, EuRoC or a folder of images)");
  auto o = std::make_shared<RunOptions>();
  auto format = std::make_shared<std::string>();
  auto maxFrames = std::make_shared<long>(-1);
  app->add_option("--dataset", o->dataset, "Dataset folder in its native layout")->required();
  app->add_option("--format", *format, "tum|kitti|euroc|folder (default: detected from the files)");
  app->add_option("--settings", o->settings,
                  "ORB-SLAM2 settings YAML (default: the dataset folder's settings.yaml, as synth and the shared "
                  "sequences have)");
  app->add_option("--mode", o->mode, "mono|rgbd (default: rgbd when the dataset has depth)");
  app->add_flag("--sequential", o->sequential, "Run local mapping inline: bit-for-bit repeatable runs");
  app->add_option("--seed", o->seed, "Seed for RANSAC (default 0)");
  app->add_option("--out", o->out, "Output folder (trajectory.txt, keyframes.txt, stats.json)")->required();
  app->add_option("--max-frames", *maxFrames, "Stop after N frames");
  auto stride = std::make_shared<long>(1);
  app->add_option("--stride", *stride, "Use every N-th frame (faster motion per frame; default 1)");
  app->add_flag("--quiet", o->quiet, "No progress line");
  auto policy = std::make_shared<std::string>(), interp = std::make_shared<std::string>();
  auto beta = std::make_shared<double>(-1), betaPs = std::make_shared<double>(-1);
  auto maxInterp = std::make_shared<int>(-1);
  auto interpScale = std::make_shared<int>(1);
  auto allowKf = std::make_shared<std::string>();
  auto synthWeight = std::make_shared<double>(-1);
  app->add_option("--interp", *policy, "Interpolation policy off|paper|always|adaptive (default: settings, else adaptive)");
  app->add_option("--interpolator", *interp, "blend|flow|sepconv (default: settings, else flow)");
  app->add_option("--beta", *beta, "Rotation threshold, rad per frame (default: Interpolation.beta, 0.03)");
  app->add_option("--beta-per-second", *betaPs, "Rotation threshold in rad/s (replaces --beta)");
  app->add_option("--max-interp", *maxInterp, "Most synthesized frames between two real frames (default 4)");
  app->add_option("--interp-scale", *interpScale,
                  "1|2: the flow interpolator's working resolution, 1 full size (default) or 2 half size (about "
                  "twice as fast, less accurate on real images: for a live camera with --realtime)");
  app->add_option("--allow-keyframes", *allowKf, "yes|no: may synthesized frames become keyframes");
  app->add_option("--synthesized-weight", *synthWeight,
                  "Local bundle adjustment: information of a synthesized keyframe's observations relative to a real "
                  "one's, in (0, 1] (default: Interpolation.synthesizedWeight, else 1; 0.25: twice the pixel sigma)");
  app->add_option("--model", o->modelPath, "sepconv ONNX model (default: the shipped one)");
  app->add_flag("--realtime", o->realtime,
                "Feed frames at the dataset's own rate (by timestamp) as a live camera would; threaded runs only");
  auto fitInterval = std::make_shared<std::string>();
  auto retrackOnset = std::make_shared<std::string>();
  app->add_option("--retrack-onset", *retrackOnset,
                  "yes|no: adaptive tracks a real frame again through synthesized frames when it turned by more "
                  "than beta where the motion model predicted less (a turn's onset; default no)");
  app->add_option("--fit-interval", *fitInterval,
                  "yes|no: with --realtime, cut adaptive's planned synthesized frames to as many as fit in a frame "
                  "interval at their measured cost (default no; retries are not cut)");
  app->add_option("--mono-guards", o->monoGuards,
                  "yes|no: monocular scale guards (rotation-dominant keyframe pairs, keyframe spacing while "
                  "rotating; default yes); no: ORB-SLAM2's rules exactly");
  app->add_option("--far-points", o->farPoints,
                  "yes|no: RGB-D keyframes take points beyond ThDepth until they hold 300, and a keyframe is made "
                  "when fewer than 100 points with a depth are tracked (default yes); no: ORB-SLAM2's rules exactly");
  app->add_flag("--depth-check", o->depthCheck,
                "Monocular runs on a dataset with depth: compare each new keyframe's point depths with the "
                "measured depth (its scale, map units per metre, in stats.json and the summary)");
  app->add_option("--vocab", o->vocabulary,
                  "Bag-of-words vocabulary for relocalization over the whole map and loop closing: ISVOC1 binary or "
                  "DBoW2 text (ORB-SLAM2's ORBvoc.txt); none: recent keyframes only, no loop closing (default: the "
                  "shipped one)");
  app->add_flag("--no-loop", o->noLoop,
                "No loop closing (also the settings' loopClosing: 0); relocalization still uses the vocabulary");
  auto readout = std::make_shared<std::string>();
  app->add_option("--readout-time", *readout,
                  "Rolling shutter readout, seconds from the first row to the last (0: a global shutter), or auto: "
                  "estimated while tracking from the settings' value; tracking corrects keypoints for it, e.g. 0.02 "
                  "for a Kinect v1. Default: the settings' Camera.readoutTime; without it, auto for RGB-D and 0 "
                  "monocular");
  app->add_option("--fallback", o->fallback,
                  "sturdy|orbslam2: the reference-keyframe fallback when the motion model fails (default sturdy)");
  cmds.push_back({app, [o, format, maxFrames, stride, policy, interp, beta, betaPs, maxInterp, interpScale, allowKf, synthWeight, fitInterval, retrackOnset, readout, app] {
                    if (o->settings.empty()) {
                      const std::filesystem::path own = o->dataset / "settings.yaml";
                      std::error_code ec;
                      if (!std::filesystem::is_directory(o->dataset, ec))
                        throw Error(o->dataset.string() + ": dataset folder not found");
                      if (!std::filesystem::is_regular_file(own, ec))
                        throw Error("--settings is required: " + o->dataset.string() + " has no settings.yaml");
                      o->settings = own;
                    }
                    if (!policy->empty()) o->policy = *policy;
                    if (!interp->empty()) o->interpolator = *interp;
                    // given or not by count(), not by a sentinel value (--beta -1 must be refused)
                    if (app->count("--beta")) o->beta = *beta;
                    if (app->count("--beta-per-second")) o->betaPerSecond = *betaPs;
                    if (app->count("--max-interp")) o->maxInterpolated = *maxInterp;
                    if (app->count("--interp-scale")) o->interpolationScale = *interpScale;
                    if (app->count("--synthesized-weight")) o->synthesizedWeight = *synthWeight;
                    if (app->count("--readout-time")) {
                      if (*readout == "auto") {
                        o->readoutAuto = true;
                      } else {
                        const std::optional<double> v = parseFinite(*readout);
                        if (!v) throw Error("--readout-time: '" + *readout + "' is not a number of seconds or auto");
                        o->readoutTime = *v;
                      }
                    }
                    o->allowKeyframes = yesNo("--allow-keyframes", *allowKf);
                    o->fitInterval = yesNo("--fit-interval", *fitInterval).value_or(false);
                    o->retrackOnset = yesNo("--retrack-onset", *retrackOnset);
                    if (!format->empty()) o->format = parseDatasetFormat(*format);
                    if (app->count("--max-frames")) {
                      if (*maxFrames <= 0) throw Error("--max-frames: must be a positive number");
                      o->maxFrames = static_cast<std::size_t>(*maxFrames);
                    }
                    if (*stride < 1) throw Error("--stride: must be a positive number of frames");
                    o->stride = static_cast<std::size_t>(*stride);
                    InterruptGuard interrupt;  // SIGINT / SIGTERM: stop between frames, write what was done (armed at the first frame)
                    RunSummary s = runSequence(*o);
                    std::printf("%s", formatRunSummary(s).c_str());
                    if (const int sig = interruptSignal(); sig && !s.interruptedBy.empty()) {
                      std::fflush(stdout);
                      std::fprintf(stderr, "interpslam: run interrupted by %s after %zu of %zu frames; wrote the frames so far\n",
                                   interruptSignalName(sig), s.frames, s.plannedFrames);
                      return 128 + sig;  // the shell's convention for a command stopped by a signal
                    }
                    return 0;
                  }});
}

}  // namespace interpslam::cli
