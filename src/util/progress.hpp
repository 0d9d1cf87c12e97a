#pragma once
// A one-line progress display for long work: "label  done/total frames  fps  ETA" (another unit,
// e.g. "runs": "label  done/total runs  ETA", the rate left out). It draws only when stderr is a
// terminal and it is not quiet; redraws at most 10 times a second.
#include <chrono>
#include <cstddef>
#include <string>

namespace interpslam {

class Progress {
 public:
  Progress(std::string label, std::size_t total, bool quiet, std::string unit = "frames");
  ~Progress();  // ends the line if anything was drawn
  void update(std::size_t done);
  void finish();
  bool active() const { return active_; }
  double elapsedSeconds() const;

 private:
  std::string label_;
  std::size_t total_;
  std::string unit_;
  bool active_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_;
};

}  // namespace interpslam
