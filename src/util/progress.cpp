#include "util/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace interpslam {

Progress::Progress(std::string label, std::size_t total, bool quiet, std::string unit)
    : label_(std::move(label)),
      total_(total),
      unit_(std::move(unit)),
      active_(!quiet && ::isatty(STDERR_FILENO)),
      start_(std::chrono::steady_clock::now()),
      last_(start_ - std::chrono::seconds(1)) {}

Progress::~Progress() { finish(); }

double Progress::elapsedSeconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::update(std::size_t done) {
  if (!active_) return;
  auto now = std::chrono::steady_clock::now();
  if (done < total_ && now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  double el = elapsedSeconds();
  double fps = el > 0 ? done / el : 0.0;
  double eta = fps > 0 ? (total_ - done) / fps : 0.0;
  if (unit_ == "frames")
    std::fprintf(stderr, "\r%s  %zu/%zu frames  %.1f fps  ETA %.0f s   ", label_.c_str(), done, total_, fps, eta);
  else if (done == 0)
    std::fprintf(stderr, "\r%s  %zu/%zu %s  ETA ?   ", label_.c_str(), done, total_, unit_.c_str());
  else
    std::fprintf(stderr, "\r%s  %zu/%zu %s  ETA %.0f s   ", label_.c_str(), done, total_, unit_.c_str(), eta);
  std::fflush(stderr);
  drawn_ = true;
}

void Progress::finish() {
  if (drawn_) {
    std::fprintf(stderr, "\n");
    drawn_ = false;
  }
}

}  // namespace interpslam
