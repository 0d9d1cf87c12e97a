#pragma once
// The interpslam command line: one file per subcommand (cmd_<name>.cpp), each registering itself
// with addXxxCommand(). A command's action returns the exit code; bad input is reported by
// throwing interpslam::Error (main prints one line and exits 2). The CLI holds no algorithm.
#include <functional>
#include <vector>

#include <CLI/CLI.hpp>

#include "util/error.hpp"

namespace interpslam::cli {

struct Command {
  CLI::App* app;
  std::function<int()> run;
};
using Commands = std::vector<Command>;

void addEvalCommand(CLI::App& root, Commands& cmds);
void addSynthCommand(CLI::App& root, Commands& cmds);
void addDemoCommand(CLI::App& root, Commands& cmds);
void addRunCommand(CLI::App& root, Commands& cmds);
void addInterpCommand(CLI::App& root, Commands& cmds);
void addVocabCommand(CLI::App& root, Commands& cmds);
void addCompareCommand(CLI::App& root, Commands& cmds);

}  // namespace interpslam::cli
