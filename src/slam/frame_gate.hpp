#pragma once
// FrameGate: where loop closing may change the map under tracking's feet. Tracking holds the gate
// for each frame it tracks (System::track) and the interpolation layer for each real frame with its
// attempts (the synthesized frames, snapshots and restores of one real frame): enter() / leave(),
// nested, on the tracking thread only. Loop closing closes it to correct the map (close() waits
// until no frame is inside and keeps new ones out until open()), so that a correction never lands
// between two steps of a frame or inside an attempt that may be thrown away. Lock order: the gate,
// then Map::mutex().
#include <condition_variable>
#include <mutex>

namespace interpslam {

class FrameGate {
 public:
  void enter() {
    std::unique_lock lock(mutex_);
    if (depth_ == 0) cv_.wait(lock, [this] { return !closed_ && closing_ == 0; });
    ++depth_;
  }
  // Returns true when this was the outermost frame.
  bool leave() {
    std::lock_guard lock(mutex_);
    const bool outermost = --depth_ == 0;
    if (outermost) cv_.notify_all();
    return outermost;
  }
  void close() {
    std::unique_lock lock(mutex_);
    ++closing_;
    cv_.wait(lock, [this] { return depth_ == 0 && !closed_; });
    --closing_;
    closed_ = true;
  }
  void open() {
    std::lock_guard lock(mutex_);
    closed_ = false;
    cv_.notify_all();
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  int depth_ = 0;
  int closing_ = 0;  // closers waiting
  bool closed_ = false;
};

// Holds a gate closed for a scope.
class ClosedGate {
 public:
  explicit ClosedGate(FrameGate& gate) : gate_(gate) { gate_.close(); }
  ~ClosedGate() { gate_.open(); }
  ClosedGate(const ClosedGate&) = delete;
  ClosedGate& operator=(const ClosedGate&) = delete;

 private:
  FrameGate& gate_;
};

}  // namespace interpslam
