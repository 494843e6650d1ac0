// Process-wide set-up shared by the tools and services.
// Thread safety: call once from main before starting threads.
#ifndef GAMATR_COMMON_PROCESS_H_
#define GAMATR_COMMON_PROCESS_H_

#include <cstdint>
#include <string>

#include "common/status.h"

namespace gamatr {

namespace tool {
// The error a tool's main turns into its message and exit code: thrown at
// the edge, caught once in main.
struct Failure {
  int code;
  std::string msg;
};
// Throws Failure{code, message} if `s` is an error.
inline void Check(const Status& s, int code = 2) {
  if (!s.ok()) throw Failure{code, s.message()};
}
}  // namespace tool

// Keeps freed memory in the heap instead of returning it to the kernel on
// every large free: training allocates and frees many tensors of the same
// sizes each iteration, and page faults on fresh mmaps dominated otherwise.
void TuneAllocator();

// The peak resident set of this process (VmHWM of /proc/self/status) in
// bytes; -1 if it cannot be read.
int64_t PeakResidentBytes();
// Resets the peak to the current resident set (writes 5 to
// /proc/self/clear_refs); false if the kernel refuses.
bool ResetPeakResident();

}  // namespace gamatr

#endif  // GAMATR_COMMON_PROCESS_H_
