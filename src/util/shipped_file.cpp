#include "util/shipped_file.hpp"

#include <cstdlib>
#include <filesystem>
#include <vector>

namespace interpslam {

namespace fs = std::filesystem;

std::string findShippedFile(const std::string& name) {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("INTERPSLAM_MODEL_DIR")) dirs.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path dir = exe.parent_path();
    for (const char* rel : {"../models", "../../models", "../../../models", "models"}) dirs.push_back(dir / rel);
  }
  dirs.emplace_back("models");
  dirs.emplace_back("../models");
  for (const fs::path& d : dirs) {
    const fs::path candidate = d / name;
    if (fs::is_regular_file(candidate, ec)) return fs::weakly_canonical(candidate, ec).string();
  }
  return {};
}

}  // namespace interpslam
