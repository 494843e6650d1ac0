#include "common/process.h"

#include <gtest/gtest.h>

#include <cstring>
#include <memory>

namespace gamatr {
namespace {

// The peak follows a touched allocation, and a reset brings it back to the
// current resident set once the allocation is gone.
TEST(ProcessTest, PeakResidentFollowsAnAllocationAndResets) {
  ASSERT_TRUE(ResetPeakResident());
  const int64_t base = PeakResidentBytes();
  ASSERT_GT(base, 0);
  constexpr size_t kBytes = 96u << 20;
  {
    std::unique_ptr<char[]> block(new char[kBytes]);
    std::memset(block.get(), 1, kBytes);
    volatile char sink = block[kBytes - 1];
    (void)sink;
    EXPECT_GE(PeakResidentBytes(), base + (int64_t{80} << 20));
  }
  // A block this large is its own mapping and goes back on delete.
  ASSERT_TRUE(ResetPeakResident());
  EXPECT_LT(PeakResidentBytes(), base + (int64_t{40} << 20));
}

}  // namespace
}  // namespace gamatr
