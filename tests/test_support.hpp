#pragma once
// Helpers shared by the test programs.
#include <filesystem>
#include <functional>
#include <string>

namespace interpslam::test {

// A fresh empty directory under the system temp dir, removed when the object dies.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "t");
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

struct CommandResult {
  int exitCode = -1;
  std::string output;  // stdout and stderr together
};

// Runs the interpslam command line with the given argument string (shell syntax).
CommandResult runCli(const std::string& args);
// The command line's answer to bad input: exit code 2 and exactly one line of output, the
// "interpslam: error: " line, which contains mustContain (context: printed with a failure).
void expectOneLineError(const CommandResult& r, const std::string& mustContain, const std::string& context = "");

// Runs a shell command line (sh -c) with " 2>&1" appended: stdout and stderr together.
CommandResult runShell(const std::string& command);

// `interpslam eval GROUNDTRUTH TRAJECTORY --json`'s ATE rmse (m); a failed eval is a test failure
// (its output printed) and NaN, which fails every comparison after it.
double evalAteRmse(const std::filesystem::path& groundTruth, const std::filesystem::path& trajectory);

void writeText(const std::filesystem::path& path, const std::string& text);
std::string readText(const std::filesystem::path& path);

// The message of the interpslam::Error that f throws ("" when it throws none).
std::string errorOf(const std::function<void()>& f);

// ../shared/data beside the checkout (may not exist: realdata tests skip then).
std::filesystem::path sharedDataDir();

}  // namespace interpslam::test
