// A deliberate data race: two threads increment one plain int. Built and run only with
// INTERPSLAM_SANITIZE=thread: the test passes only when ThreadSanitizer reports it.
#include <cstdio>
#include <thread>

namespace {
int counter = 0;  // unsynchronized on purpose

void bump() {
  for (int i = 0; i < 10000; ++i) counter = counter + 1;
}
}  // namespace

int main() {
  std::thread a(bump), b(bump);
  a.join();
  b.join();
  std::printf("no report: %d\n", counter);
  return 0;
}
