// Clocks shared by the libraries and tools, in seconds as doubles.
// Thread safety: pure functions.
#ifndef GAMATR_COMMON_CLOCK_H_
#define GAMATR_COMMON_CLOCK_H_

#include <chrono>

namespace gamatr {

// Monotonic seconds (for timeouts and rates).
inline double MonotonicSeconds() {
  return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Seconds since the Unix epoch (for records).
inline double WallSeconds() {
  return std::chrono::duration<double>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace gamatr

#endif  // GAMATR_COMMON_CLOCK_H_
