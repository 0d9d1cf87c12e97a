#include "test_support.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "util/error.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

namespace interpslam::test {

namespace fs = std::filesystem;

TempDir::TempDir(const std::string& tag) {
  static std::atomic<int> counter{0};
  std::random_device rd;
  path_ = fs::temp_directory_path() /
          ("interpslam-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-" +
           std::to_string(rd() % 100000));
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

CommandResult runCli(const std::string& args) { return runShell(std::string("'") + INTERPSLAM_CLI + "' " + args); }

double evalAteRmse(const fs::path& groundTruth, const fs::path& trajectory) {
  const CommandResult e = runCli("eval '" + groundTruth.string() + "' '" + trajectory.string() + "' --json");
  if (e.exitCode != 0) {
    ADD_FAILURE() << "eval exited " << e.exitCode << ": " << e.output;
    return std::numeric_limits<double>::quiet_NaN();
  }
  return nlohmann::json::parse(e.output)["rmse"].get<double>();
}

CommandResult runShell(const std::string& command) {
  const std::string cmd = command + " 2>&1";
  CommandResult r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) throw std::runtime_error("popen failed");
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  int status = ::pclose(p);
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

void expectOneLineError(const CommandResult& r, const std::string& mustContain, const std::string& context) {
  EXPECT_EQ(r.exitCode, 2) << context << "\n" << r.output;
  std::string out = r.output;
  while (!out.empty() && out.back() == '\n') out.pop_back();
  EXPECT_FALSE(out.empty()) << context;
  EXPECT_EQ(out.find('\n'), std::string::npos) << context << "\n" << r.output;
  EXPECT_EQ(out.rfind("interpslam: error: ", 0), 0u) << context << "\n" << r.output;
  EXPECT_NE(out.find(mustContain), std::string::npos)
      << context << "\nexpected '" << mustContain << "' in: " << r.output;
}

void writeText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream o(path);
  o << text;
}

std::string readText(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path sharedDataDir() { return fs::path(INTERPSLAM_SHARED_DIR) / "data"; }

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace interpslam::test
