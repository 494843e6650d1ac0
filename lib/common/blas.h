// The BLAS behind LibTorch, for the record of a run or a benchmark.
// OpenBLAS built with DYNAMIC_ARCH (Debian's) picks its kernels once, when
// it is loaded, from the CPU or from OPENBLAS_CORETYPE; the update's speed
// depends on the choice (docs/benchmarks.md, "Update").
// Thread safety: safe to call from any thread.
#ifndef GAMATR_COMMON_BLAS_H_
#define GAMATR_COMMON_BLAS_H_

#include <string>

namespace gamatr {

// The kernels the loaded OpenBLAS runs, as openblas_get_corename names them
// (e.g. "Haswell", "SkylakeX", "Cooperlake"); "" if the process has no
// OpenBLAS.
std::string LoadedBlasCore();

}  // namespace gamatr

#endif  // GAMATR_COMMON_BLAS_H_
