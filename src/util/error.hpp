#pragma once
// interpslam::Error: the one exception type for bad input (I/O, parsing, validation).
// The message names the file (and line or key) and the problem; the CLI prints it on one line
// and exits with code 2.
#include <stdexcept>
#include <string>

namespace interpslam {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
  // "<file>: <problem>"
  Error(const std::string& file, const std::string& problem) : std::runtime_error(file + ": " + problem) {}
  // "<file>:<line>: <problem>"
  Error(const std::string& file, int line, const std::string& problem)
      : std::runtime_error(file + ":" + std::to_string(line) + ": " + problem) {}
};

// For the validate() of options structs: throws Error("<option>: must be <range>, got <value>")
// unless ok, where option names the field (e.g. "LocalMappingOptions::fuseRadius").
void requireOptionRange(bool ok, const std::string& option, const std::string& range, double value);

}  // namespace interpslam
