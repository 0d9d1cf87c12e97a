#include "slam/interpolating_tracker.hpp"

#include <chrono>

namespace interpslam {

namespace {

// The fraction s of a motion V (slerp of the rotation from identity, translation scaled).
SE3 fractionOf(const SE3& V, double s) { return interpolate(SE3(), V, s); }

// A running mean that starts at the first sample.
void updateMean(double& mean, double sample) { mean = mean > 0 ? 0.8 * mean + 0.2 * sample : sample; }

}  // namespace

InterpolatingTracker::InterpolatingTracker(System& system, const InterpolationConfig& config,
                                           const PinholeCamera& camera)
    : system_(system), scheduler_(config.scheduler), camera_(camera) {
  if (config.scheduler.policy != InterpolationPolicy::Off)
    interpolator_ = makeInterpolator(config.interpolator, config.interpolatorOptions);
}

InterpolatingTracker::Attempt InterpolatingTracker::attempt(int n, const cv::Mat& image, const cv::Mat& depth,
                                                            double timestamp, bool hint, RealFrameReport& report,
                                                            const std::optional<SE3>& given) {
  Attempt a;
  Tracking& tracking = system_.tracking();
  // The motion between the real frames that the synthesized frames split: the motion model's in
  // the planned attempt (and when the real frame is tried directly); in a retry, where the motion
  // model has just failed (a turn that started or stopped suddenly), the rotation measured from
  // the two images, with the motion model's translation. It gives the interpolator its rotation
  // hint and the tracker the motion prior of the first synthesized step.
  std::optional<SE3> motion = given ? given : realVelocity_;
  if (!given && !hint && n > 0) {
    if (!imageRotationTried_) {
      imageRotation_ = rotationFromImageShift(prevImage_, image, camera_);
      imageRotationTried_ = true;
    }
    if (imageRotation_) motion = SE3(*imageRotation_, realVelocity_ ? realVelocity_->t : Eigen::Vector3d::Zero());
  }
  if (motion) tracking.setVelocity(fractionOf(*motion, 1.0 / (n + 1)));
  ++report.attempts;
  const std::uint64_t pairKey = ++pairKeys_;  // one pair and hint for every synthesized frame below
  for (int j = 1; j <= n; ++j) {
    const double t = static_cast<double>(j) / (n + 1);
    InterpolationInput in;
    in.image0 = prevImage_;
    in.image1 = image;
    if (!prevDepth_.empty() && !depth.empty()) {
      in.depth0 = prevDepth_;
      in.depth1 = depth;
    }
    in.t = t;
    in.camera = &camera_;
    if (motion && (hint || imageRotation_)) in.R_10 = motion->R;
    in.pairKey = pairKey;
    auto t0 = std::chrono::steady_clock::now();
    InterpolationOutput out = interpolator_->interpolate(in);
    const double interpolationMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    report.interpolationMs += interpolationMs;
    ++report.synthesizedTotal;
    FrameResult r = system_.track(out.image, out.depth, prevTime_ + t * (timestamp - prevTime_), /*synthetic=*/true);
    updateMean(synthesizedMs_, interpolationMs + r.trackMs);
    a.synthetic.push_back(r);
    if (!r.tracked) return a;  // the run of synthesized frames broke: this attempt failed
  }
  a.real = system_.track(image, depth, timestamp, /*synthetic=*/false);
  updateMean(realMs_, a.real.trackMs);
  a.ok = a.real.tracked;
  return a;
}

InterpolatingTracker::Verdict InterpolatingTracker::judge(const Attempt& a, RealFrameReport& report) const {
  if (!a.ok) return Verdict::Failed;
  if (!a.synthetic.empty() && a.real.T_cw && prevPose_ && realVelocity_ &&
      scheduler_.implausible((*realVelocity_) * (*prevPose_), *a.real.T_cw)) {
    ++report.implausible;
    return Verdict::Failed;
  }
  return scheduler_.collapsed(a.real.inliers, lastInliers_) ? Verdict::Collapsed : Verdict::Accepted;
}

void InterpolatingTracker::followMapCorrections() {
  const std::size_t n = system_.mapCorrections();
  if (n == mapCorrections_) return;
  const Similarity Sinv = system_.correctionSince(mapCorrections_).inverse();
  mapCorrections_ = n;
  for (std::optional<SE3>* T : {&prevPose_, &prevPrevPose_})
    if (*T) **T = (Similarity(**T) * Sinv).toSE3();
  if (realVelocity_) realVelocity_->t /= Sinv.scale;
}

RealFrameReport InterpolatingTracker::process(const cv::Mat& image, const cv::Mat& depth, double timestamp) {
  System::FrameScope scope(system_);
  followMapCorrections();
  RealFrameReport report;
  Tracking& tracking = system_.tracking();
  imageRotationTried_ = false;
  imageRotation_.reset();
  const bool trackingOk = tracking.state() == TrackingState::Ok && havePrev_ && prevPose_;
  const double dt = havePrev_ ? timestamp - prevTime_ : 0.0;
  // the paper's detection on the last two real frames; constant velocity predicts the same rotation
  const double thetaLast = prevPose_ && prevPrevPose_ ? relativeRotation(*prevPrevPose_, *prevPose_) : -1.0;
  report.thetaPredicted = realVelocity_ ? rotationAngle(realVelocity_->R) : -1.0;
  const int wanted = trackingOk && interpolator_ ? scheduler_.planned(thetaLast, report.thetaPredicted, dt) : 0;
  const int planned = scheduler_.fitted(wanted, 1000.0 * dt, realMs_, synthesizedMs_);
  report.planCut = planned < wanted;
  const std::vector<int> retries = trackingOk && interpolator_ ? scheduler_.retries(planned) : std::vector<int>{};

  Attempt accepted;
  if (planned == 0 && retries.empty()) {
    accepted = attempt(0, image, depth, timestamp, true, report);
  } else {
    // Attempts are tried from the same state; a real frame's keyframe waits until its attempt is
    // accepted (a refused attempt leaves nothing in the map but its synthesized keyframes, which
    // restore() takes out again).
    const Tracking::Snapshot snap = tracking.snapshot();
    tracking.setAllowReset(false);
    tracking.setDeferRealKeyFrame(true);
    // the best attempt whose real frame tracked but whose inliers fell below the collapse threshold
    struct Candidate {
      int n;
      bool hint;
      int inliers;
    };
    std::optional<Candidate> best;
    bool bestIsCurrent = false;  // the best candidate is the attempt just run (nothing restored since)
    auto consider = [&](const Attempt& a, int n, bool hint) {
      const Verdict v = judge(a, report);
      bestIsCurrent = false;
      if (v == Verdict::Collapsed && (!best || a.real.inliers > best->inliers)) {
        best = Candidate{n, hint, a.real.inliers};
        bestIsCurrent = true;
      }
      return v == Verdict::Accepted;
    };
    accepted = attempt(planned, image, depth, timestamp, true, report);
    bool good = consider(accepted, planned, true);
    // A turn's onset (adaptive): the motion model predicted too little rotation to plan a
    // synthesized frame, but the real frame tracked turned by more than beta. It is tracked again
    // through the frames adaptive plans for that rotation, their hint the rotation just tracked
    // (the motion model's translation), and that attempt is kept when it is accepted.
    if (good && planned == 0 && scheduler_.options().retrackOnset && accepted.real.T_cw && prevPose_) {
      const SE3 measured = (*accepted.real.T_cw) * prevPose_->inverse();
      const int n = scheduler_.planned(-1.0, rotationAngle(measured.R), dt);
      if (n > 0) {
        tracking.restore(snap);
        const SE3 motion(measured.R, realVelocity_ ? realVelocity_->t : Eigen::Vector3d::Zero());
        Attempt onset = attempt(n, image, depth, timestamp, true, report, motion);
        if (judge(onset, report) == Verdict::Accepted) {
          accepted = std::move(onset);
          report.onsetRetracked = true;
        } else {  // the direct attempt again, as it was
          tracking.restore(snap);
          accepted = attempt(planned, image, depth, timestamp, true, report);
          good = consider(accepted, planned, true);
        }
      }
    }
    for (std::size_t k = 0; !good && k < retries.size(); ++k) {
      tracking.restore(snap);
      Attempt a = attempt(retries[k], image, depth, timestamp, false, report);
      report.retried = true;
      good = consider(a, retries[k], false);
      if (good || bestIsCurrent) accepted = std::move(a);
    }
    if (!good && best && !bestIsCurrent) {
      // no attempt was convincing: the one that tracked with the most inliers (re-run)
      tracking.restore(snap);
      accepted = attempt(best->n, image, depth, timestamp, best->hint, report);
    }
    if (!good && (!best || !accepted.ok)) {
      // every attempt failed (with paper/always: a synthesized frame or the real frame after them
      // did not track): the frame is tracked (or lost) as without interpolation
      tracking.restore(snap);
      tracking.setAllowReset(true);
      accepted = attempt(0, image, depth, timestamp, false, report);
    }
    tracking.setAllowReset(true);
    if (accepted.ok && system_.commitDeferredKeyFrame()) accepted.real.newKeyFrame = true;
    tracking.setDeferRealKeyFrame(false);
  }
  report.result = accepted.real;
  report.synthesized = static_cast<int>(accepted.synthetic.size());
  report.syntheticResults = std::move(accepted.synthetic);
  report.fired = report.synthesizedTotal > 0;

  // bookkeeping for the next real frame
  if (report.result.tracked && report.result.T_cw) {
    if (prevPose_ && trackingOk) {
      realVelocity_ = (*report.result.T_cw) * prevPose_->inverse();
      report.theta = rotationAngle(realVelocity_->R);
      prevPrevPose_ = prevPose_;
    } else {
      realVelocity_.reset();
      prevPrevPose_.reset();
    }
    prevPose_ = report.result.T_cw;
    if (realVelocity_) tracking.setVelocity(realVelocity_);
    lastInliers_ = report.result.inliers;
  } else {
    prevPose_.reset();
    prevPrevPose_.reset();
    realVelocity_.reset();
    lastInliers_ = 0;
  }
  prevImage_ = image;
  prevDepth_ = depth;
  prevTime_ = timestamp;
  havePrev_ = true;
  return report;
}

}  // namespace interpslam
