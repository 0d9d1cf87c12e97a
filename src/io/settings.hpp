#pragma once
// Settings from ORB-SLAM2-style YAML files, read unchanged (Camera.*, ThDepth, DepthMapFactor,
// ORBextractor.*), plus our own Interpolation.* keys. Unknown keys (Viewer.*, stereo rectification)
// are ignored. Every key we use is validated: a wrong type or range throws interpslam::Error
// naming the file and the key.
#include <filesystem>
#include <optional>
#include <string>

#include "geometry/pinhole_camera.hpp"

namespace interpslam {

struct OrbSettings {
  int nFeatures = 1000;
  double scaleFactor = 1.2;
  int nLevels = 8;
  int iniThFAST = 20;
  int minThFAST = 7;
};

struct InterpolationSettings {
  double beta = 0.03;                   // rad per frame (paper: 0.03 on KITTI)
  std::optional<double> betaPerSecond;  // rad/s; when set, beta = betaPerSecond / fps-derived interval
  int maxFrames = 4;                    // most synthesized frames between two real ones
  bool allowKeyframes = true;           // may synthesized frames become keyframes (docs/how-it-works.md "Synthesized keyframes")
  // local BA information of a synthesized keyframe's observations, (0, 1] (unset: program default)
  std::optional<double> synthesizedWeight;
  std::string policy;                   // off|paper|always|adaptive (empty: program default)
  std::string interpolator;             // blend|flow|sepconv (empty: program default)
};

struct Settings {
  std::filesystem::path file;
  PinholeCamera camera;       // width/height 0 when the file does not give them
  double fps = 30.0;
  double bf = 0.0;            // baseline * fx (pixels * metres); needed for RGB-D/stereo
  // Camera.readoutTime (our key): a rolling shutter's readout, seconds from the first row to the
  // last, in 0 .. 1 / fps; 0: a global shutter. Tracking corrects keypoints for it
  // (geometry/rolling_shutter.hpp). Unset (hasReadoutTime false): `run` estimates it for RGB-D.
  double readoutTime = 0.0;
  bool hasReadoutTime = false;
  bool rgb = true;            // colour order of the images: 1 RGB, 0 BGR (ORB-SLAM2's Camera.RGB)
  double thDepth = 40.0;      // close/far threshold in baselines (ORB-SLAM2's ThDepth)
  double depthMapFactor = 5000.0;
  bool hasDepthMapFactor = false;
  OrbSettings orb;
  InterpolationSettings interpolation;
  // loop closing on (1) or off (0); unset: on (ORB-SLAM3's key "loopClosing")
  std::optional<bool> loopClosing;
  // Vocabulary.file: the bag-of-words vocabulary (either format; a relative path is relative to the
  // settings file's folder; "none": none); empty: unset (run --vocab overrides it)
  std::string vocabulary;

  double baseline() const { return camera.fx > 0 ? bf / camera.fx : 0.0; }
  // ORB-SLAM2: points closer than bf * ThDepth / fx metres are "close".
  double closeDepthMetres() const { return baseline() * thDepth; }
};

// Throws Error("<file>: ...") for a missing/unreadable/malformed file and Error("<file>: key <k>: ...")
// for a missing required key (Camera.fx/fy/cx/cy) or a value of the wrong type or range.
Settings loadSettings(const std::filesystem::path& path);

// Writes settings in the ORB-SLAM2 format (atomic). Interpolation.* keys are written too.
void writeSettings(const std::filesystem::path& path, const Settings& s, const std::string& comment = "");

}  // namespace interpslam
