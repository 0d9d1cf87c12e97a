#include "util/shipped_file.hpp"

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "util/error.hpp"

namespace interpslam {

namespace fs = std::filesystem;

namespace {

constexpr const char* kSelf = "/proc/self/exe";

std::string findIn(const std::string& folder, const char* envVar, const std::string& name) {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv(envVar)) dirs.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink(kSelf, ec);
  if (!ec) {
    const fs::path dir = exe.parent_path();
    for (const char* up : {"..", "../..", "../../.."}) dirs.push_back(dir / up / folder);
    dirs.push_back(dir / folder);
  }
  dirs.emplace_back(folder);
  dirs.emplace_back(fs::path("..") / folder);
  for (const fs::path& d : dirs) {
    const fs::path candidate = d / name;
    if (fs::is_regular_file(candidate, ec)) return fs::weakly_canonical(candidate, ec).string();
  }
  return {};
}

}  // namespace

std::string findShippedFile(const std::string& name) { return findIn("models", "INTERPSLAM_MODEL_DIR", name); }

std::string findShippedConfig(const std::string& name) { return findIn("config", "INTERPSLAM_CONFIG_DIR", name); }

fs::path currentExecutable(const std::string& who) {
  std::error_code ec;
  fs::path p = fs::read_symlink(kSelf, ec);
  if (ec) throw Error(who + ": cannot find its own executable (" + kSelf + "): " + ec.message());
  return p;
}

}  // namespace interpslam
