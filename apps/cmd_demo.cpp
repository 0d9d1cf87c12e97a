#include "commands.hpp"

namespace interpslam::cli {

void addDemoCommand(CLI::App& root, Commands& cmds) {
  auto* app = root.add_subcommand("demo", "(being written)");
  cmds.push_back({app, [] { return 1; }});
}

}  // namespace interpslam::cli
