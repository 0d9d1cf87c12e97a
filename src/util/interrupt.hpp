#pragma once
// Interruption of long work by SIGINT (Ctrl-C) or SIGTERM: while an InterruptGuard lives, either
// signal only sets a flag (interruptSignal()), which the work polls at a safe point (`run` after
// each frame) to stop and write what it has so far. The handler is one-shot: a second signal of
// the same kind takes the default action at once (a second Ctrl-C kills). The previous handlers
// come back when the guard goes.
namespace interpslam {

class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};

// The signal that asked to stop (SIGINT or SIGTERM), 0 if none since the guard was made.
int interruptSignal();
// "SIGINT", "SIGTERM", or "signal N".
const char* interruptSignalName(int signal);

}  // namespace interpslam
