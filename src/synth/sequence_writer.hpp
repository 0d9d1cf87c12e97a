#pragma once
// Writes a rendered scenario as a dataset on disk, with exact ground truth:
//
//   TUM RGB-D layout: rgb/<t>.png (colour), depth/<t>.png (uint16, depth * 5000, 0 = no depth or
//     beyond 13.1 m),
//     rgb.txt, depth.txt ('#' header lines like TUM), associations.txt ("t rgb/t.png t depth/t.png"),
//     groundtruth.txt (TUM format, T_wc), settings.yaml. Timestamps start at 1000.0, step 1/fps.
//   KITTI odometry layout: image_0/000000.png (grey), times.txt (from 0), calib.txt (P0, and P1
//     with -fx * 0.54 m baseline), poses.txt (KITTI format, T_wc), settings.yaml.
//
// settings.yaml is ORB-SLAM2 format. Images are written through a temporary file and renamed,
// so nothing half-written is left. Overwrite rule: the output folder may not exist, may be
// empty, or may hold a previous synth output (marked by the file `.interpslam-synth`), whose
// known files and folders are then removed first; any other non-empty folder is refused (Error).
#include <filesystem>
#include <functional>
#include <string>

#include "synth/scenario.hpp"

namespace interpslam {

enum class SequenceLayout { Tum, Kitti };
SequenceLayout parseSequenceLayout(const std::string& name);  // "tum" | "kitti"; throws Error
std::string sequenceLayoutName(SequenceLayout layout);
// tum for the room scenarios, kitti for street-turns.
SequenceLayout defaultLayout(ScenarioKind kind);

constexpr double kTumStartTime = 1000.0;
constexpr double kKittiBaseline = 0.54;
constexpr double kDepthMapFactor = 5000.0;

struct SequenceSummary {
  std::filesystem::path out;
  SequenceLayout layout = SequenceLayout::Tum;
  int frames = 0;
  int width = 0, height = 0;
  double seconds = 0.0;        // sequence duration (frames / fps)
  double fps = 0.0;            // sequence frame rate
  double renderSeconds = 0.0;  // time spent rendering (without PNG encoding)
  double renderFps = 0.0;      // frames rendered per second
  double totalSeconds = 0.0;   // wall time of the whole write
  double pathLength = 0.0;     // metres
  double maxRotationPerFrame = 0.0;  // radians
};

// The ORB-SLAM2 settings file for the scenario in the given layout.
std::string settingsYaml(const Scenario& scenario, SequenceLayout layout);

// Renders and writes all frames; progress(done, total) is called after each frame.
SequenceSummary writeSequence(const Scenario& scenario, const std::filesystem::path& out, SequenceLayout layout,
                              const std::function<void(int, int)>& progress = {});

}  // namespace interpslam
