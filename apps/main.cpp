// interpslam: visual SLAM that stays on track in fast rotation by frame interpolation.
#include <cstdio>
#include <exception>
#include <iostream>

#include "commands.hpp"
#include "util/error.hpp"

int main(int argc, char** argv) {
  using namespace interpslam;
  CLI::App root{"interpslam: visual SLAM (ORB-SLAM2 family) that tracks through fast rotation by "
                "synthesizing intermediate frames"};
  root.require_subcommand(1);
  root.set_version_flag("--version", "interpslam 0.1.0");
  cli::Commands cmds;
  cli::addSynthCommand(root, cmds);
  cli::addRunCommand(root, cmds);
  cli::addEvalCommand(root, cmds);
  cli::addDemoCommand(root, cmds);
  cli::addInterpCommand(root, cmds);
  cli::addVocabCommand(root, cmds);
  cli::addCompareCommand(root, cmds);
  try {
    root.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return root.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "interpslam: error: %s (see --help)\n", e.what());
    return 2;
  }
  try {
    for (auto& c : cmds)
      if (c.app->parsed()) return c.run();
  } catch (const Error& e) {
    std::fprintf(stderr, "interpslam: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "interpslam: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
