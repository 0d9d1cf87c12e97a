#include "util/interrupt.hpp"

#include <csignal>

#include <atomic>

namespace interpslam {
namespace {

std::atomic<int> g_signal{0};
std::atomic<bool> g_armed{false};
static_assert(std::atomic<int>::is_always_lock_free, "the handler may only touch a lock-free atomic");
static_assert(std::atomic<bool>::is_always_lock_free, "the handler may only touch a lock-free atomic");
struct sigaction g_oldInt, g_oldTerm;

extern "C" void onInterrupt(int sig) {
  if (g_armed.load()) {
    g_signal.store(sig);
    return;
  }
  // not armed yet: SA_RESETHAND has put back the default action; the signal raised again is
  // delivered when this handler returns (raise is async-signal-safe)
  std::raise(sig);
}

void install(int sig, struct sigaction* old) {
  struct sigaction sa {};
  sa.sa_handler = onInterrupt;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;  // one-shot: the next one takes the default action
  sigaction(sig, &sa, old);
}

}  // namespace

InterruptGuard::InterruptGuard() {
  g_signal.store(0);
  g_armed.store(false);
  install(SIGINT, &g_oldInt);
  install(SIGTERM, &g_oldTerm);
}

InterruptGuard::~InterruptGuard() {
  g_armed.store(false);
  sigaction(SIGINT, &g_oldInt, nullptr);
  sigaction(SIGTERM, &g_oldTerm, nullptr);
}

void armInterrupts() { g_armed.store(true); }

int interruptSignal() { return g_signal.load(); }

const char* interruptSignalName(int signal) {
  switch (signal) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "a signal";
  }
}

}  // namespace interpslam
