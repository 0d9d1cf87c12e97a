#include "util/interrupt.hpp"

#include <csignal>

#include <atomic>

namespace interpslam {
namespace {

std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the handler may only touch a lock-free atomic");
struct sigaction g_oldInt, g_oldTerm;

extern "C" void onInterrupt(int sig) { g_signal.store(sig); }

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
  install(SIGINT, &g_oldInt);
  install(SIGTERM, &g_oldTerm);
}

InterruptGuard::~InterruptGuard() {
  sigaction(SIGINT, &g_oldInt, nullptr);
  sigaction(SIGTERM, &g_oldTerm, nullptr);
}

int interruptSignal() { return g_signal.load(); }

const char* interruptSignalName(int signal) {
  switch (signal) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "a signal";
  }
}

}  // namespace interpslam
