// Fuzz target: the JSON evaluation case of gamatr-env eval (env::EvalCase).
#include <cstdint>
#include <string>

#include "env/eval_case.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string out;
  (void)gamatr::env::EvalCase(
      std::string(reinterpret_cast<const char*>(data), size), &out);
  return 0;
}
