#pragma once
// Interruption of long work by SIGINT (Ctrl-C) or SIGTERM: while an InterruptGuard lives and
// armInterrupts() has been called, either signal only sets a flag (interruptSignal()), which the
// work polls at a safe point (`run` after each frame) to stop and write what it has so far.
// Before armInterrupts() (setup: reading settings, dataset, vocabulary, model, where nothing is
// polled and nothing is yet worth saving) a signal takes its default action at once, so a setup
// that blocks or hangs still ends on SIGTERM. The handler is one-shot: a second signal of the
// same kind takes the default action at once (a second Ctrl-C kills). The previous handlers come
// back when the guard goes.
namespace interpslam {

class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
};

// From now on (until the guard goes) a signal is caught and polled instead of ending the process.
void armInterrupts();

// The signal that asked to stop (SIGINT or SIGTERM), 0 if none since the guard was made.
int interruptSignal();
// "SIGINT", "SIGTERM", or "signal N".
const char* interruptSignalName(int signal);

}  // namespace interpslam
