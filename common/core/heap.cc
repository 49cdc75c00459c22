#include "core/heap.h"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace mnemo {

bool KeepFrameBuffersInHeap() {
#if defined(__GLIBC__)
  // Setting either threshold by hand also turns off glibc's dynamic raising of them.
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, static_cast<int>(kHeapMmapThresholdBytes)) == 1;
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, static_cast<int>(kHeapTrimThresholdBytes)) == 1;
  return mmap_ok && trim_ok;
#else
  return true;
#endif
}

}  // namespace mnemo
