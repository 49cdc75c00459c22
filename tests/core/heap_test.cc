#include "core/heap.h"

#include <cstdlib>

#include <gtest/gtest.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace mnemo {
namespace {

#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__)
// Blocks the C library mapped on their own, now.
size_t MappedBlocks() { return mallinfo2().hblks; }

TEST(Heap, AFrameSizedBufferComesFromTheHeapOnceKeptThereAndNotFromAMappingOfItsOwn) {
  constexpr size_t kLentFrameBytes = 2'200'000;
  // glibc's default: a fresh mapping, page-faulted in anew each time (the cost this removes).
  // Set again by hand: a block freed earlier in this process may have raised the threshold.
  ASSERT_EQ(mallopt(M_MMAP_THRESHOLD, 128 * 1024), 1);
  const size_t before_default = MappedBlocks();
  void* a = std::malloc(kLentFrameBytes);
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(MappedBlocks(), before_default + 1);
  std::free(a);

  ASSERT_TRUE(KeepFrameBuffersInHeap());
  const size_t before = MappedBlocks();
  void* b = std::malloc(kLentFrameBytes);
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(MappedBlocks(), before);
  std::free(b);
  // Freed, it stays with the process: the next frame reuses the same pages.
  void* c = std::malloc(kLentFrameBytes);
  EXPECT_EQ(c, b);
  std::free(c);
}
#endif

}  // namespace
}  // namespace mnemo
