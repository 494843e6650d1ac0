// Clocks shared by the libraries and tools, in seconds as doubles, and the
// host name.
// Thread safety: pure functions.
#ifndef GAMATR_COMMON_CLOCK_H_
#define GAMATR_COMMON_CLOCK_H_

#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <string>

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

// Monotonic nanoseconds (latency measurements).
inline int64_t MonotonicNanos() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Nanoseconds since the Unix epoch (timestamps compared across processes).
inline int64_t WallNanos() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// This machine's host name ("" if unknown).
inline std::string HostName() {
  char host[256] = {0};
  if (::gethostname(host, sizeof host - 1) != 0) return "";
  return host;
}

}  // namespace gamatr

#endif  // GAMATR_COMMON_CLOCK_H_
