#include "common/process.h"

#include <gtest/gtest.h>
#include <sys/mman.h>

#include <cstring>

namespace gamatr {
namespace {

// The peak follows a touched mapping, and a reset brings it back to the
// current resident set once the mapping is gone. The block is mapped
// directly, so that no allocator (a sanitizer's quarantine) keeps it.
TEST(ProcessTest, PeakResidentFollowsAnAllocationAndResets) {
  ASSERT_TRUE(ResetPeakResident());
  const int64_t base = PeakResidentBytes();
  ASSERT_GT(base, 0);
  constexpr size_t kBytes = 96u << 20;
  void* block = mmap(nullptr, kBytes, PROT_READ | PROT_WRITE,
                     MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  ASSERT_NE(block, MAP_FAILED);
  std::memset(block, 1, kBytes);
  EXPECT_GE(PeakResidentBytes(), base + (int64_t{80} << 20));
  ASSERT_EQ(munmap(block, kBytes), 0);
  ASSERT_TRUE(ResetPeakResident());
  EXPECT_LT(PeakResidentBytes(), base + (int64_t{40} << 20));
}

}  // namespace
}  // namespace gamatr
