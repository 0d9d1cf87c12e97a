#pragma once
// Files the project ships, found without configuration. Under models/ (the sepconv network, the
// bag-of-words vocabulary): in $INTERPSLAM_MODEL_DIR, then models/ beside the executable and up to
// three folders above it (build/, build/tests/ and build/bench/ of a checkout), then ./models and
// ../models of the current directory. Under config/ (the paper's settings files and published
// results) the same way, with $INTERPSLAM_CONFIG_DIR.
#include <filesystem>
#include <string>

namespace interpslam {

// The canonical path of models/<name>, or "" when it is in none of those places.
std::string findShippedFile(const std::string& name);
// The canonical path of config/<name>, or "".
std::string findShippedConfig(const std::string& name);

// The running executable's path (/proc/self/exe; what `compare` and `demo` start their runs with,
// and where the search above begins). Throws Error naming `who` when it cannot be read.
std::filesystem::path currentExecutable(const std::string& who);

}  // namespace interpslam
