#pragma once
// The run loop of `interpslam run` (and `demo`), on the application side above the library
// (src/run/, docs/architecture.md): runs the SLAM system (System + InterpolatingTracker) over a
// dataset and writes its outputs: trajectory.txt (TUM format, T_wc of every tracked real frame),
// keyframes.txt (TUM format), stats.json (per frame and totals; its schema lives here, next to the
// command that documents it). It feeds frames as fast as tracking takes them or, with realtime, at
// their timestamps, and draws the progress line. All input is checked before any work; outputs are
// written atomically at the end, so a failed run leaves nothing half-written; a run stopped by
// SIGINT / SIGTERM (polled between frames: util/interrupt.hpp) writes the frames it has. RunOptions mirrors
// the command line, so its errors name the flags (--stride, --interp, ...); the library below
// names option fields and settings keys.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "io/dataset.hpp"
#include "io/settings.hpp"
#include "slam/interpolating_tracker.hpp"

namespace interpslam {

struct RunOptions {
  std::filesystem::path dataset;
  std::optional<DatasetFormat> format;
  std::filesystem::path settings;
  std::string mode;  // "mono", "rgbd" or "" (RGB-D when the dataset has depth)
  bool sequential = false;
  std::uint64_t seed = 0;
  std::filesystem::path out;
  bool quiet = false;
  std::optional<std::size_t> maxFrames;
  // Use every stride-th frame of the dataset (1: all): the same camera moving stride times faster
  // per frame; the settings' Camera.fps is divided by it.
  std::size_t stride = 1;
  // Interpolation: command-line choices override the settings file's Interpolation.* keys.
  std::optional<std::string> policy;        // off|paper|always|adaptive
  std::optional<std::string> interpolator;  // blend|flow|sepconv
  std::optional<double> beta, betaPerSecond;
  std::optional<int> maxInterpolated;
  // The flow interpolator's working resolution (FlowInterpolatorOptions::workScale): 1 full size
  // (default), 2 half size (about twice as fast; for a live camera)
  std::optional<int> interpolationScale;
  std::optional<bool> allowKeyframes;
  std::string modelPath;                    // sepconv ONNX
  // The reference-keyframe fallback when the motion model fails: "sturdy" (default: ratio retry,
  // PnP, relocalization candidates at once) or "orbslam2" (the reference keyframe only, ratio 0.7,
  // pose from the last frame's: the exact baseline)
  std::string fallback = "sturdy";
  // Threaded runs only: feed each frame no earlier than its timestamp after the first frame's (as
  // ORB-SLAM2's examples do), so local mapping gets the time a live camera would give it. Without
  // it frames come as fast as tracking takes them and local mapping falls behind.
  bool realtime = false;
  // With realtime: cut adaptive's planned synthesized frames to what fits in a frame interval
  // (SchedulerOptions::fitFrameInterval); off by default; true without realtime is an error.
  bool fitInterval = false;
  // Adaptive: track a turn's onset again through synthesized frames (SchedulerOptions::retrackOnset;
  // unset: the default, no)
  std::optional<bool> retrackOnset;
  // Monocular runs on a dataset with depth images: check the map's scale against the measured
  // depth at every new keyframe (System::lastKeyFrameDepthScale). The depth is read for this only;
  // tracking never sees it.
  bool depthCheck = false;
  // Monocular scale guards: "yes" (default) or "no" (useOrbSlam2MonocularRules: ORB-SLAM2's keyframe
  // and triangulation rules exactly)
  std::string monoGuards = "yes";
  // RGB-D keyframes beyond ThDepth: "yes" (default) or "no" (useOrbSlam2RgbdKeyFrameRules: ORB-SLAM2's rules)
  std::string farPoints = "yes";
  // LocalMappingOptions::synthesizedObservationWeight (unset: Interpolation.synthesizedWeight of the
  // settings, else the default)
  std::optional<double> synthesizedWeight;
  // Bag-of-words vocabulary for place recognition (relocalization over the whole map): a file in
  // either format (ISVOC1 binary, or DBoW2 text such as ORB-SLAM2's ORBvoc.txt), "" for the shipped
  // models/orb-vocabulary-k10l5.isvoc unless the settings' Vocabulary.file names one, "none" for
  // none (relocalization tries recent keyframes only, no loop closing).
  std::string vocabulary;
  // Rolling shutter readout in seconds (Settings::readoutTime; unset: the settings' Camera.readoutTime)
  std::optional<double> readoutTime;
  bool readoutAuto = false;  // --readout-time auto: estimated while tracking (TrackingOptions::estimateReadout)
  // Loop closing off (also the settings' loopClosing: 0). Without a vocabulary no loop is detected.
  bool noLoop = false;
};

// The interpolation configuration of a run: defaults, then the settings' Interpolation.* keys,
// then the options. Throws Error for bad values.
InterpolationConfig interpolationConfig(const Settings& settings, const RunOptions& options);

struct TimingStats {
  double median = 0, mean = 0, p95 = 0, max = 0;
};

struct RunSummary {
  std::string mode;
  std::size_t plannedFrames = 0;  // the frames the run was to process (--max-frames, --stride)
  // SIGINT / SIGTERM stopped the run between frames ("SIGINT", "SIGTERM"; empty: it ran to the end);
  // frames then counts the ones processed, and the outputs hold them
  std::string interruptedBy;
  std::size_t frames = 0, tracked = 0, lost = 0, relocalized = 0, resets = 0, initializations = 0;
  std::size_t keyFrames = 0, mapPoints = 0;
  std::size_t placeRelocalized = 0;  // relocalizations (and rescues) through the place index
  std::size_t loopsClosed = 0, mapsMerged = 0, globalBundleAdjustments = 0;
  std::optional<std::size_t> firstTrackedFrame;
  TimingStats trackingMs, extractMs;
  double meanMatches = 0, meanInliers = 0;
  double wallSeconds = 0, fps = 0;
  std::string policy, interpolator;
  int interpolationScale = 1;  // the flow interpolator's FlowInterpolatorOptions::workScale
  double beta = 0;
  double readoutTime = 0;  // the rolling shutter readout tracking corrected for at the end (0: none)
  bool readoutEstimated = false;  // --readout-time auto, or RGB-D without a readout named
  std::vector<std::pair<double, double>> readoutTrace;  // when estimated: (timestamp, estimate) at each step
  std::size_t synthesizedFrames = 0, synthesizedAccepted = 0, framesInterpolated = 0, retried = 0, implausible = 0;
  std::size_t onsetRetracked = 0;  // real frames tracked again at a turn's onset (SchedulerOptions::retrackOnset)
  std::size_t discardedKeyFrames = 0;  // made during attempts that were thrown away, taken out again
  bool fitInterval = false;            // SchedulerOptions::fitFrameInterval was on
  std::size_t plansCut = 0;            // real frames whose plan it cut
  double interpolationMsPerFrame = 0;
  // depthCheck: the keyframes' map-units-per-metre scale (median, smallest, largest of those with
  // enough measured depth, and how many)
  std::size_t depthChecked = 0;
  double depthScaleMedian = 0, depthScaleMin = 0, depthScaleMax = 0;
  std::filesystem::path trajectoryFile, keyFramesFile, statsFile;
};

RunSummary runSequence(const RunOptions& options);

// A few lines for a terminal: frames tracked, lost, keyframes, tracking time, where the files are.
std::string formatRunSummary(const RunSummary& s);

}  // namespace interpslam
