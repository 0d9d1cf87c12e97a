#include "commands.hpp"

namespace interpslam::cli {

void addEvalCommand(CLI::App& root, Commands& cmds) {
  auto* app = root.add_subcommand("eval", "(being written)");
  cmds.push_back({app, [] { return 1; }});
}

}  // namespace interpslam::cli
