#include <cstdio>

#include "commands.hpp"
#include "slam/sequence_runner.hpp"

namespace interpslam::cli {

void addRunCommand(CLI::App& root, Commands& cmds) {
  auto* app = root.add_subcommand("run", "Run SLAM on a dataset (TUM, KITTI, EuRoC or a folder of images)");
  auto o = std::make_shared<RunOptions>();
  auto format = std::make_shared<std::string>();
  auto maxFrames = std::make_shared<long>(-1);
  app->add_option("--dataset", o->dataset, "Dataset folder in its native layout")->required();
  app->add_option("--format", *format, "tum|kitti|euroc|folder (default: detected from the files)");
  app->add_option("--settings", o->settings, "ORB-SLAM2 settings YAML")->required();
  app->add_option("--mode", o->mode, "mono|rgbd (default: rgbd when the dataset has depth)");
  app->add_flag("--sequential", o->sequential, "Run local mapping inline: bit-for-bit repeatable runs");
  app->add_option("--seed", o->seed, "Seed for RANSAC (default 0)");
  app->add_option("--out", o->out, "Output folder (trajectory.txt, keyframes.txt, stats.json)")->required();
  app->add_option("--max-frames", *maxFrames, "Stop after N frames");
  app->add_flag("--quiet", o->quiet, "No progress line");
  cmds.push_back({app, [o, format, maxFrames] {
                    if (!format->empty()) o->format = parseDatasetFormat(*format);
                    if (*maxFrames == 0 || *maxFrames < -1) throw Error("--max-frames: must be a positive number");
                    if (*maxFrames > 0) o->maxFrames = static_cast<std::size_t>(*maxFrames);
                    RunSummary s = runSequence(*o);
                    std::printf("%s", formatRunSummary(s).c_str());
                    return 0;
                  }});
}

}  // namespace interpslam::cli
