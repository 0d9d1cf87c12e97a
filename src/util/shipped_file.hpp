#pragma once
// Files the project ships under models/ (the sepconv network, the bag-of-words vocabulary), found
// without configuration: in $INTERPSLAM_MODEL_DIR, then models/ beside the executable and up to
// three folders above it (build/, build/tests/ and build/bench/ of a checkout), then ./models and
// ../models of the current directory.
#include <string>

namespace interpslam {

// The canonical path of models/<name>, or "" when it is in none of those places.
std::string findShippedFile(const std::string& name);

}  // namespace interpslam
