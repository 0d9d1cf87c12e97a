#include "run/sequence_runner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <iomanip>
#include <numeric>
#include <sstream>
#include <thread>

#include "io/trajectory.hpp"
#include "slam/system.hpp"
#include "util/atomic_file.hpp"
#include "util/interrupt.hpp"
#include "util/error.hpp"
#include "util/progress.hpp"
#include "util/shipped_file.hpp"
#include "vocabulary/vocabulary.hpp"

namespace interpslam {

namespace fs = std::filesystem;

namespace {

TimingStats timing(std::vector<double> v) {
  TimingStats t;
  if (v.empty()) return t;
  t.mean = std::accumulate(v.begin(), v.end(), 0.0) / v.size();
  std::sort(v.begin(), v.end());
  t.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  t.p95 = v[std::min(v.size() - 1, static_cast<std::size_t>(std::ceil(0.95 * v.size())) - 1)];
  t.max = v.back();
  return t;
}

nlohmann::json toJson(const TimingStats& t) {
  return {{"median", t.median}, {"mean", t.mean}, {"p95", t.p95}, {"max", t.max}};
}

}  // namespace

InterpolationConfig interpolationConfig(const Settings& settings, const RunOptions& o) {
  InterpolationConfig c;
  const InterpolationSettings& in = settings.interpolation;
  std::string policy = o.policy ? *o.policy : (in.policy.empty() ? "adaptive" : in.policy);
  try {
    c.scheduler.policy = parseInterpolationPolicy(policy);
  } catch (const Error&) {  // the settings reader checked Interpolation.policy: the flag's value
    throw Error("--interp: '" + policy + "' is not one of off, paper, always, adaptive");
  }
  c.interpolator = o.interpolator ? *o.interpolator : (in.interpolator.empty() ? "flow" : in.interpolator);
  const auto& names = interpolatorNames();
  if (std::find(names.begin(), names.end(), c.interpolator) == names.end())
    throw Error("--interpolator: '" + c.interpolator + "' is not one of blend, flow, sepconv");
  c.scheduler.threshold.beta = o.beta ? *o.beta : in.beta;
  if (!(c.scheduler.threshold.beta > 0) || c.scheduler.threshold.beta >= 3.14159)
    throw Error("--beta: must be in (0, pi) radians");
  c.scheduler.threshold.betaPerSecond = o.betaPerSecond ? o.betaPerSecond : in.betaPerSecond;
  if (c.scheduler.threshold.betaPerSecond && !(*c.scheduler.threshold.betaPerSecond > 0))
    throw Error("--beta-per-second: must be positive");
  c.scheduler.maxFrames = o.maxInterpolated ? *o.maxInterpolated : in.maxFrames;
  if (c.scheduler.maxFrames < 1 || c.scheduler.maxFrames > 16) throw Error("--max-interp: must be in 1..16");
  c.interpolatorOptions.modelPath = o.modelPath;
  if (o.interpolationScale) {
    if (*o.interpolationScale != 1 && *o.interpolationScale != 2)
      throw Error("--interp-scale: must be 1 (full size) or 2 (half size), got " + std::to_string(*o.interpolationScale));
    if (*o.interpolationScale != 1 && c.interpolator != "flow")
      throw Error("--interp-scale: applies to the flow interpolator only (this run uses " + c.interpolator + ")");
    c.interpolatorOptions.flowWorkScale = *o.interpolationScale;
  }
  return c;
}

RunSummary runSequence(const RunOptions& o) {
  // --- check everything before any work
  Settings settings = loadSettings(o.settings);
  DatasetOptions dopt;
  dopt.depthMapFactor = settings.depthMapFactor;
  dopt.fps = settings.fps;
  dopt.useDepth = o.mode != "mono" || o.depthCheck;
  auto dataset = openDataset(o.dataset, o.format, dopt);
  bool rgbd = o.mode == "rgbd" || (o.mode.empty() && dataset->hasDepth());
  if (o.depthCheck && o.mode != "mono") throw Error("--depth-check: needs --mode mono (it checks a monocular map's scale)");
  if (o.depthCheck && !dataset->hasDepth())
    throw Error(o.dataset.string(), "--depth-check needs depth images, and this dataset has none");
  if (o.mode != "" && o.mode != "mono" && o.mode != "rgbd")
    throw Error("--mode: '" + o.mode + "' is not one of mono, rgbd");
  if (rgbd && !dataset->hasDepth())
    throw Error(o.dataset.string(), "--mode rgbd needs depth images, and this dataset has none");
  if (rgbd && settings.bf <= 0)
    throw Error(o.settings.string(), "key Camera.bf: missing or zero (needed for RGB-D)");
  if (o.stride < 1) throw Error("--stride: must be a positive number of frames");
  if (dataset->size() < 2) throw Error(o.dataset.string(), "needs at least 2 frames");
  if ((dataset->size() + o.stride - 1) / o.stride < 2)
    throw Error("--stride: " + std::to_string(o.stride) + " leaves fewer than 2 of the " +
                std::to_string(dataset->size()) + " frames of " + o.dataset.string());
  if (o.readoutTime) {
    // a rolling shutter reads its rows within one frame interval of the camera (before --stride)
    if (!(*o.readoutTime >= 0 && *o.readoutTime <= 1.0 / settings.fps)) {
      std::ostringstream os;
      os << "--readout-time: must be in 0 .. " << 1.0 / settings.fps
         << " s (one frame interval at the settings' Camera.fps), got " << *o.readoutTime;
      throw Error(os.str());
    }
    settings.readoutTime = *o.readoutTime;
  }
  // a shutter nobody named: RGB-D (a Kinect-like sensor, most of them rolling) estimates it while
  // tracking; monocular keeps a global shutter (there the correction is not established:
  // docs/measurements.md "Rolling shutter")
  const bool readoutAuto = o.readoutAuto || (rgbd && !o.readoutTime && !settings.hasReadoutTime);
  if (o.stride > 1) settings.fps = std::max(1.0, settings.fps / static_cast<double>(o.stride));
  // image size: the settings' when given, else the first image's
  {
    FrameData first = dataset->load(0);
    if (settings.camera.width > 0 && settings.camera.height > 0 &&
        (first.image.cols != settings.camera.width || first.image.rows != settings.camera.height))
      throw Error(first.imagePath.string(), "image is " + std::to_string(first.image.cols) + "x" +
                                                std::to_string(first.image.rows) + " but " + o.settings.string() +
                                                " says " + std::to_string(settings.camera.width) + "x" +
                                                std::to_string(settings.camera.height));
    settings.camera.width = first.image.cols;
    settings.camera.height = first.image.rows;
  }
  dopt.expectedWidth = settings.camera.width;
  dopt.expectedHeight = settings.camera.height;
  dataset = openDataset(o.dataset, dataset->format(), dopt);
  InterpolationConfig ic = interpolationConfig(settings, o);
  const bool allowKeyframes = o.allowKeyframes.value_or(settings.interpolation.allowKeyframes);
  if (o.realtime && o.sequential)
    throw Error("--realtime: needs local mapping on its own thread (not --sequential)");
  if (o.fitInterval && !o.realtime)
    throw Error("--fit-interval yes: needs --realtime (it fits the plan to a live camera's frame interval)");
  ic.scheduler.fitFrameInterval = o.fitInterval;
  if (o.retrackOnset) ic.scheduler.retrackOnset = *o.retrackOnset;
  if (o.monoGuards != "yes" && o.monoGuards != "no")
    throw Error("--mono-guards: expected yes or no, got '" + o.monoGuards + "'");
  if (o.farPoints != "yes" && o.farPoints != "no")
    throw Error("--far-points: expected yes or no, got '" + o.farPoints + "'");
  if (o.fallback != "sturdy" && o.fallback != "orbslam2")
    throw Error("--fallback: expected sturdy or orbslam2, got '" + o.fallback + "'");
  if (o.synthesizedWeight && !(*o.synthesizedWeight > 0 && *o.synthesizedWeight <= 1))
    throw Error("--synthesized-weight: must be in (0, 1], got " + std::to_string(*o.synthesizedWeight));
  const double synthesizedWeight = o.synthesizedWeight.value_or(
      settings.interpolation.synthesizedWeight.value_or(LocalMappingOptions{}.synthesizedObservationWeight));
  std::shared_ptr<const Vocabulary> vocabulary;
  std::string vocabularyPath;
  // --vocab, else the settings' Vocabulary.file, else the shipped one
  const std::string vocabularyChoice = o.vocabulary.empty() ? settings.vocabulary : o.vocabulary;
  if (vocabularyChoice != "none") {
    vocabularyPath = vocabularyChoice.empty() ? findShippedFile(kShippedVocabulary) : vocabularyChoice;
    if (vocabularyPath.empty())
      throw Error(std::string(kShippedVocabulary),
                  "vocabulary not found in $INTERPSLAM_MODEL_DIR or models/ beside the executable; pass --vocab FILE "
                  "or --vocab none");
    vocabulary = std::make_shared<const Vocabulary>(Vocabulary::load(vocabularyPath));
  }

  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec || !fs::is_directory(o.out)) throw Error(o.out.string(), "cannot create output folder");

  // --- run
  SystemOptions so;
  so.vocabulary = vocabulary;
  so.rgbd = rgbd;
  so.sequential = o.sequential;
  so.tracking.seed = o.seed;
  so.tracking.estimateReadout = readoutAuto;
  so.tracking.keyFrames.syntheticKeyFrames = allowKeyframes;
  if (o.monoGuards == "no") useOrbSlam2MonocularRules(so);
  if (o.farPoints == "no") useOrbSlam2RgbdKeyFrameRules(so);
  so.mapping.synthesizedObservationWeight = synthesizedWeight;
  if (o.fallback == "orbslam2") useOrbSlam2Fallback(so.tracking);
  so.loop.enabled = !o.noLoop && settings.loopClosing.value_or(true);
  so.loop.seed = o.seed;
  System system(settings, so);
  InterpolatingTracker tracker(system, ic, settings.camera);
  std::size_t n = (dataset->size() + o.stride - 1) / o.stride;
  if (o.maxFrames) n = std::min(n, *o.maxFrames);
  RunSummary s;
  s.plannedFrames = n;
  s.mode = rgbd ? "rgbd" : "mono";
  s.policy = toString(ic.scheduler.policy);
  s.interpolator = ic.interpolator;
  s.interpolationScale = ic.interpolatorOptions.flowWorkScale;
  s.beta = ic.scheduler.threshold.beta;
  s.readoutEstimated = readoutAuto;
  s.fitInterval = ic.scheduler.fitFrameInterval;
  double interpMs = 0;
  Progress progress("interpslam run", n, o.quiet);
  nlohmann::json perFrame = nlohmann::json::array();
  std::vector<double> trackMs, extractMs;
  double matches = 0, inliers = 0;
  auto t0 = std::chrono::steady_clock::now();
  double firstStamp = 0.0;
  std::vector<double> depthScales;
  armInterrupts();  // from here a signal stops the run between frames and keeps what was done
  for (std::size_t i = 0; i < n; ++i) {
    // SIGINT / SIGTERM under an InterruptGuard (`run`): stop between frames, keep what was done
    if (const int sig = interruptSignal()) {
      s.interruptedBy = interruptSignalName(sig);
      break;
    }
    const std::size_t index = i * o.stride;
    FrameData f = dataset->load(index);
    if (o.realtime) {
      if (i == 0) firstStamp = f.timestamp;
      std::this_thread::sleep_until(t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                             std::chrono::duration<double>(f.timestamp - firstStamp)));
    }
    RealFrameReport rep = tracker.process(f.image, o.depthCheck ? cv::Mat() : f.depth, f.timestamp);
    const FrameResult& r = rep.result;
    s.synthesizedFrames += rep.synthesizedTotal;
    s.synthesizedAccepted += rep.synthesized;
    s.framesInterpolated += rep.fired;
    s.retried += rep.retried;
    s.onsetRetracked += rep.onsetRetracked;
    s.implausible += rep.implausible;
    s.plansCut += rep.planCut;
    interpMs += rep.interpolationMs;
    ++s.frames;
    if (r.tracked) {
      ++s.tracked;
      if (!s.firstTrackedFrame) s.firstTrackedFrame = index;
    }
    if (r.state == TrackingState::Lost) ++s.lost;
    s.relocalized += r.relocalized;
    s.placeRelocalized += r.placeRelocalized;
    s.resets += r.reset;
    s.initializations += r.initialized;
    trackMs.push_back(r.trackMs);
    extractMs.push_back(r.extractMs);
    matches += r.matches;
    inliers += r.inliers;
    perFrame.push_back({{"index", index},
                        {"timestamp", r.timestamp},
                        {"state", toString(r.state)},
                        {"tracked", r.tracked},
                        {"keypoints", r.keypoints},
                        {"matches", r.matches},
                        {"inliers", r.inliers},
                        {"local_keyframes", r.localKeyFrames},
                        {"in_view", r.inView},
                        {"inliers_from_synthesized", r.inliersFromSynthesized},
                        {"inlier_age_median", r.inlierAgeMedian >= 0 ? nlohmann::json(r.inlierAgeMedian)
                                                                      : nlohmann::json(nullptr)},
                        {"researched", r.researched},
                        {"keyframe", r.newKeyFrame},
                        {"keyframe_median_depth", r.newKeyFrame ? nlohmann::json(system.tracking().lastKeyFrameMedianDepth())
                                                                : nlohmann::json(nullptr)},
                        {"relocalized", r.relocalized},
                        {"reference_fallback", r.referenceFallback},
                        {"reference_by_words", r.referenceByWords},
                        {"reference_retry", r.referenceRetry},
                        {"reference_pnp", r.referencePnP},
                        {"rescued", r.rescued},
                        {"place_relocalized", r.placeRelocalized},
                        {"reset", r.reset},
                        {"theta", rep.theta},
                        {"theta_predicted", rep.thetaPredicted},
                        {"interpolated", rep.fired},
                        {"synthesized", rep.synthesized},
                        {"synthesized_total", rep.synthesizedTotal},
                        {"attempts", rep.attempts},
                        {"retried", rep.retried},
                        {"onset_retracked", rep.onsetRetracked},
                        {"implausible", rep.implausible},
                        {"plan_cut", rep.planCut},
                        {"interp_ms", rep.interpolationMs},
                        {"track_ms", r.trackMs},
                        {"extract_ms", r.extractMs}});
    if (o.depthCheck) {
      std::optional<double> scale;
      if (r.newKeyFrame) scale = system.lastKeyFrameDepthScale(f.depth);
      if (scale) depthScales.push_back(*scale);
      perFrame.back()["keyframe_depth_scale"] = scale ? nlohmann::json(*scale) : nlohmann::json(nullptr);
    }
    progress.update(i + 1);
  }
  system.finish();
  progress.finish();
  s.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.fps = s.wallSeconds > 0 ? s.frames / s.wallSeconds : 0;
  s.trackingMs = timing(trackMs);
  s.extractMs = timing(extractMs);
  s.meanMatches = s.frames ? matches / s.frames : 0;
  s.meanInliers = s.frames ? inliers / s.frames : 0;
  if (!depthScales.empty()) {
    s.depthChecked = depthScales.size();
    s.depthScaleMin = *std::min_element(depthScales.begin(), depthScales.end());
    s.depthScaleMax = *std::max_element(depthScales.begin(), depthScales.end());
    std::vector<double> sorted = depthScales;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    s.depthScaleMedian = sorted[sorted.size() / 2];
  }
  s.readoutTime = system.tracking().readoutTime();
  s.readoutTrace = system.tracking().readoutTrace();
  s.keyFrames = system.numKeyFrames();
  s.mapPoints = system.numMapPoints();
  s.discardedKeyFrames = system.tracking().discardedKeyFrames();
  s.interpolationMsPerFrame = s.synthesizedFrames ? interpMs / s.synthesizedFrames : 0.0;

  // --- outputs (atomic)
  s.trajectoryFile = o.out / "trajectory.txt";
  s.keyFramesFile = o.out / "keyframes.txt";
  s.statsFile = o.out / "stats.json";
  writeTumTrajectory(s.trajectoryFile, system.trajectory());
  writeTumTrajectory(s.keyFramesFile, system.keyFrameTrajectory());
  LocalMappingStats ms = system.mappingStats();
  const LoopClosingStats ls = system.loopStats();
  nlohmann::json loops = nlohmann::json::array();
  for (const LoopRecord& l : ls.loops)
    loops.push_back({{"keyframe", l.keyFrameId},
                     {"loop_keyframe", l.loopKeyFrameId},
                     {"timestamp", l.timestamp},
                     {"loop_timestamp", l.loopTimestamp},
                     {"matches", l.matches},
                     {"correction_m", l.correctionMetres},
                     {"correction_deg", l.correctionDeg},
                     {"scale", l.scale},
                     {"merge", l.merge},
                     {"merged_keyframes", l.mergedKeyFrames}});
  const auto mapsMerged = std::count_if(ls.loops.begin(), ls.loops.end(), [](const LoopRecord& l) { return l.merge; });
  const nlohmann::json loopJson = {{"enabled", so.loop.enabled && vocabulary != nullptr},
                                   {"keyframes_checked", ls.keyFramesChecked},
                                   {"candidates", ls.candidates},
                                   {"rejected_by_geometry", ls.sim3Rejected},
                                   {"rejected_implausible_correction", ls.implausibleRejected},
                                   {"loops_closed", ls.loops.size() - static_cast<std::size_t>(mapsMerged)},
                                   {"maps_merged", mapsMerged},
                                   {"loops", loops},
                                   {"global_bundle_adjustments", ls.globalBundleAdjustments},
                                   {"global_bundle_aborted", ls.globalBundleAborted},
                                   {"detect_ms", ls.detectMs},
                                   {"correct_ms", ls.correctMs},
                                   {"global_bundle_ms", ls.globalBundleMs}};
  s.mapsMerged = static_cast<std::size_t>(mapsMerged);
  s.loopsClosed = ls.loops.size() - s.mapsMerged;
  s.globalBundleAdjustments = ls.globalBundleAdjustments;
  nlohmann::json kfDepths = nlohmann::json::array();
  for (const auto& k : system.keyFrameMedianDepths())
    kfDepths.push_back({{"timestamp", k.timestamp}, {"synthetic", k.synthetic}, {"median_depth", k.medianDepth}});
  nlohmann::json readoutTrace = nlohmann::json::array();
  for (const auto& [t, readout] : s.readoutTrace) readoutTrace.push_back({t, readout});
  nlohmann::json j = {
      {"dataset", o.dataset.string()},
      {"settings", o.settings.string()},
      {"mode", s.mode},
      {"sequential", o.sequential},
      {"seed", o.seed},
      {"stride", o.stride},
      {"readout_time", s.readoutTime},
      {"readout_estimated", s.readoutEstimated},
      {"readout_trace", readoutTrace},
      {"frames", s.frames},
      {"frames_planned", s.plannedFrames},
      {"interrupted", s.interruptedBy.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.interruptedBy)},
      {"tracked", s.tracked},
      {"lost", s.lost},
      {"relocalized", s.relocalized},
      {"place_relocalized", s.placeRelocalized},
      {"vocabulary", vocabularyPath.empty() ? nlohmann::json(nullptr) : nlohmann::json(vocabularyPath)},
      {"resets", s.resets},
      {"maps_archived", system.tracking().mapsArchived()},
      {"initializations", s.initializations},
      {"first_tracked_frame", s.firstTrackedFrame ? nlohmann::json(*s.firstTrackedFrame) : nlohmann::json(nullptr)},
      {"keyframes", s.keyFrames},
      {"map_points", s.mapPoints},
      {"tracking_ms", toJson(s.trackingMs)},
      {"extract_ms", toJson(s.extractMs)},
      {"matches_per_frame", s.meanMatches},
      {"inliers_per_frame", s.meanInliers},
      {"wall_seconds", s.wallSeconds},
      {"fps", s.fps},
      {"fallback", o.fallback},
      {"mono_guards", o.monoGuards == "yes"},
      {"far_points", o.farPoints == "yes"},
      {"realtime", o.realtime},
      {"interpolation",
       {{"policy", s.policy},
        {"interpolator", s.interpolator},
        {"work_scale", s.interpolationScale},
        {"beta", s.beta},
        {"allow_keyframes", allowKeyframes},
        {"synthesized_weight", synthesizedWeight},
        {"frames_interpolated", s.framesInterpolated},
        {"synthesized_frames", s.synthesizedFrames},
        {"synthesized_accepted", s.synthesizedAccepted},
        {"retried_frames", s.retried},
        {"onset_retracked", s.onsetRetracked},
        {"retrack_onset", ic.scheduler.retrackOnset},
        {"implausible_attempts", s.implausible},
        {"fit_interval", s.fitInterval},
        {"plans_cut", s.plansCut},
        {"discarded_keyframes", s.discardedKeyFrames},
        {"ms_per_synthesized_frame", s.interpolationMsPerFrame},
        {"total_ms", interpMs}}},
      {"local_mapping",
       {{"keyframes_processed", ms.keyFramesProcessed},
        {"points_triangulated", ms.pointsTriangulated},
        {"points_culled", ms.pointsCulled},
        {"points_fused", ms.pointsFused},
        {"keyframes_culled", ms.keyFramesCulled},
        {"pairs_rejected", ms.pairsRejected},
        {"points_rejected", ms.pointsRejected},
        {"bundle_adjustments", ms.bundleAdjustments},
        {"total_ms", ms.totalMs},
        {"bundle_ms", ms.bundleMs}}},
      {"loop_closing", loopJson},
      {"keyframe_depths", kfDepths},
      {"depth_check",
       o.depthCheck ? nlohmann::json({{"keyframes", s.depthChecked},
                                      {"median_scale", s.depthChecked ? nlohmann::json(s.depthScaleMedian) : nlohmann::json(nullptr)},
                                      {"min_scale", s.depthChecked ? nlohmann::json(s.depthScaleMin) : nlohmann::json(nullptr)},
                                      {"max_scale", s.depthChecked ? nlohmann::json(s.depthScaleMax) : nlohmann::json(nullptr)},
                                      {"drift", s.depthChecked ? nlohmann::json(s.depthScaleMax / s.depthScaleMin) : nlohmann::json(nullptr)}})
                    : nlohmann::json(nullptr)},
      {"per_frame", perFrame}};
  writeFileAtomic(s.statsFile, j.dump(1) + "\n");
  return s;
}

std::string formatRunSummary(const RunSummary& s) {
  std::ostringstream os;
  char buf[512];
  std::snprintf(buf, sizeof buf, "frames %zu  tracked %zu (%.1f%%)  lost %zu  relocalized %zu  resets %zu\n", s.frames,
                s.tracked, s.frames ? 100.0 * s.tracked / s.frames : 0.0, s.lost, s.relocalized, s.resets);
  os << "mode " << s.mode;
  if (s.readoutTime > 0)
    os << ", rolling shutter corrected (readout " << std::setprecision(3) << s.readoutTime * 1000.0 << " ms" << (s.readoutEstimated ? ", estimated" : "") << ")";
  else if (s.readoutEstimated)
    os << ", rolling shutter estimated: none (readout 0 ms)";
  os << "\n" << buf;
  std::snprintf(buf, sizeof buf, "map: %zu keyframes, %zu points;  matches/frame %.0f, inliers/frame %.0f\n",
                s.keyFrames, s.mapPoints, s.meanMatches, s.meanInliers);
  os << buf;
  if (s.loopsClosed > 0 || s.mapsMerged > 0) {
    std::snprintf(buf, sizeof buf, "loops closed %zu, maps merged %zu, global bundle adjustments %zu\n",
                  s.loopsClosed, s.mapsMerged, s.globalBundleAdjustments);
    os << buf;
  }
  std::snprintf(buf, sizeof buf,
                "tracking time per frame: median %.1f ms, mean %.1f, p95 %.1f, max %.1f  (ORB extraction median "
                "%.1f ms)\n",
                s.trackingMs.median, s.trackingMs.mean, s.trackingMs.p95, s.trackingMs.max, s.extractMs.median);
  os << buf;
  if (s.policy != "off") {
    std::snprintf(buf, sizeof buf,
                  "interpolation %s (%s%s, beta %.3f rad): %zu real frames interpolated, %zu synthesized (%zu kept), "
                  "%zu retried, %zu onsets tracked again, %zu implausible poses refused, %zu keyframes of refused "
                  "attempts taken out, %.1f ms per synthesized frame\n",
                  s.policy.c_str(), s.interpolator.c_str(), s.interpolationScale == 2 ? " at half size" : "", s.beta, s.framesInterpolated, s.synthesizedFrames,
                  s.synthesizedAccepted, s.retried, s.onsetRetracked, s.implausible, s.discardedKeyFrames, s.interpolationMsPerFrame);
    os << buf;
    if (s.fitInterval) {
      std::snprintf(buf, sizeof buf, "  fitted to the frame interval (--fit-interval): %zu plans cut\n", s.plansCut);
      os << buf;
    }
  } else {
    os << "interpolation off\n";
  }
  if (s.depthChecked) {
    std::snprintf(buf, sizeof buf,
                  "depth check: %zu keyframes, map units per metre median %.3f, min %.3f, max %.3f (largest / "
                  "smallest %.2f)\n",
                  s.depthChecked, s.depthScaleMedian, s.depthScaleMin, s.depthScaleMax, s.depthScaleMax / s.depthScaleMin);
    os << buf;
  }
  std::snprintf(buf, sizeof buf, "wall %.1f s (%.1f frames/s)\n", s.wallSeconds, s.fps);
  os << buf;
  if (!s.interruptedBy.empty()) {
    std::snprintf(buf, sizeof buf, "interrupted by %s after %zu of %zu frames: the outputs hold those frames\n",
                  s.interruptedBy.c_str(), s.frames, s.plannedFrames);
    os << buf;
  }
  os << "wrote " << s.trajectoryFile.string() << ", " << s.keyFramesFile.string() << ", " << s.statsFile.string()
     << "\n";
  return os.str();
}

}  // namespace interpslam
