// Process-wide set-up shared by the tools and services.
// Thread safety: call once from main before starting threads.
#ifndef GAMATR_COMMON_PROCESS_H_
#define GAMATR_COMMON_PROCESS_H_

namespace gamatr {

// Keeps freed memory in the heap instead of returning it to the kernel on
// every large free: training allocates and frees many tensors of the same
// sizes each iteration, and page faults on fresh mmaps dominated otherwise.
void TuneAllocator();

}  // namespace gamatr

#endif  // GAMATR_COMMON_PROCESS_H_
