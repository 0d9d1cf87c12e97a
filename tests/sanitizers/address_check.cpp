// A deliberate heap-buffer-overflow. Built and run only with INTERPSLAM_SANITIZE containing
// "address": the test passes only when AddressSanitizer reports it (tests/CMakeLists.txt), so a
// sanitizer build that does not instrument is noticed.
#include <cstdio>

int main(int argc, char**) {
  int* p = new int[4];
  volatile int* v = p;
  v[3 + argc] = 1;  // argc is 1: index 4, one past the end (not visible to the optimizer)
  std::printf("no report: %d\n", v[3 + argc]);
  delete[] p;
  return 0;
}
