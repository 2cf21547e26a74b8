#pragma once
// Timing helpers every benchmark shares: wall and thread CPU seconds, and the
// min/median/max of repeated runs (the figures the closing notes quote).
#include <time.h>

#include <algorithm>
#include <chrono>
#include <vector>

namespace auvsurvey::bench {

using Clock = std::chrono::steady_clock;

inline double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// CPU time of the calling thread: less disturbed than wall time on a shared machine.
inline double cpu_seconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

struct Spread {
  double min, median, max;
};
inline Spread spread(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return {v.front(), v[v.size() / 2], v.back()};
}

}  // namespace auvsurvey::bench
