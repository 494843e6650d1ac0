#include "common/blas.h"

#include <dlfcn.h>

namespace gamatr {

std::string LoadedBlasCore() {
  // Looked up at run time: a process without OpenBLAS has no such symbol.
  using CoreName = char* (*)();
  auto fn =
      reinterpret_cast<CoreName>(dlsym(RTLD_DEFAULT, "openblas_get_corename"));
  const char* name = fn ? fn() : nullptr;
  return name ? name : "";
}

}  // namespace gamatr
