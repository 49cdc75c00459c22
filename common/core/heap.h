#pragma once
// How a process's heap treats frame-sized buffers (a raw RGB-D frame is three buffers of
// 0.6-0.9 MB; a lent one 2.2 MB).
//
// glibc's defaults hand them back to the kernel: a block above the mmap threshold (128 KiB at
// first, raised to the largest block freed so far) is a fresh mapping, and a thread arena's heap
// shrinks with madvise(MADV_DONTNEED) once its free top passes the trim threshold. Every frame
// then page-faults its buffers in anew: measured on `bench scale` (perf, W = 2), page faults under
// a memmove were 6-9% of the memory's CPU, and the memory's CPU per episode grew by half from
// W = 1 to W = 2. Keeping such blocks in the heap took W = 2 from 115-125 to 131-132 episodes per
// minute, at about 26 MB more resident memory in the memory service. Only where the bytes live
// changes, never what is computed.
#include <cstddef>

namespace mnemo {

/// Blocks up to this size come from the heap, never a mapping of their own.
inline constexpr std::size_t kHeapMmapThresholdBytes = std::size_t{32} << 20;
/// A heap gives memory back only once this much is free at its top.
inline constexpr std::size_t kHeapTrimThresholdBytes = std::size_t{64} << 20;

/// Sets the two thresholds above (glibc's mallopt; a no-op elsewhere). Call it first in main(),
/// before threads create their arenas. Returns false if the C library refused either value.
bool KeepFrameBuffersInHeap();

}  // namespace mnemo
