#include "common/blas.h"

#include <gtest/gtest.h>

namespace gamatr {
namespace {

// The process with OpenBLAS is checked by tests/train_cli_test.sh
// (gamatr-train --bench-update names the kernels OPENBLAS_CORETYPE chose).
TEST(BlasTest, AProcessWithoutOpenBlasHasNoCore) {
  EXPECT_EQ(LoadedBlasCore(), "");  // common_test links no BLAS
}

}  // namespace
}  // namespace gamatr
