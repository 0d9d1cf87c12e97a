// A deliberate signed integer overflow. Built and run only with INTERPSLAM_SANITIZE containing
// "undefined": the test passes only when UndefinedBehaviorSanitizer reports it.
#include <climits>
#include <cstdio>

int main(int argc, char**) {
  volatile int big = INT_MAX;
  const int sum = big + argc;  // argc is 1: INT_MAX + 1
  std::printf("no report: %d\n", sum);
  return 0;
}
