#include "commands.hpp"

namespace interpslam::cli {

void addSynthCommand(CLI::App& root, Commands& cmds) {
  auto* app = root.add_subcommand("synth", "(being written)");
  cmds.push_back({app, [] { return 1; }});
}

}  // namespace interpslam::cli
