// toolframe::KeepFreedMemory really sets glibc's policy: after it, a 4 MiB block comes from the
// heap, not from a fresh mmap (glibc's default threshold is 128 KiB, raised dynamically only by
// frees of larger mmapped blocks). Until 2026-12-18 the function compiled to nothing (its
// __GLIBC__ test came before any libc header), which this test would have caught.
#include "toolframe/core/allocator.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace toolframe {
namespace {

TEST(Allocator, KeepFreedMemoryServesLargeBlocksFromTheHeap) {
#if defined(__GLIBC__)
  KeepFreedMemory();
  const int mapped_before = mallinfo2().hblks;
  void* block = std::malloc(4 << 20);
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, 4 << 20);
  EXPECT_EQ(mallinfo2().hblks, mapped_before) << "the 4 MiB block was mmapped";
  std::free(block);
#else
  GTEST_SKIP() << "not glibc: KeepFreedMemory does nothing";
#endif
}

}  // namespace
}  // namespace toolframe
