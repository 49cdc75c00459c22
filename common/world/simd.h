#pragma once
// What the simulator's vector kernels (world/depth_noise.cc, world/renderer.cc) ask of the CPU,
// in one place: the target attributes they are compiled with and the run-time checks that pick
// them. Every kernel writes the same bits as its plain loop, so the choice changes speed only.
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define MNEMO_WORLD_SIMD 1
#define MNEMO_AVX2 __attribute__((target("avx2")))
#define MNEMO_AVX512 __attribute__((target("avx512f,avx512dq,avx512bw,avx512vl")))

namespace mnemo::world::simd {

inline bool HasAvx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}

// The subsets the kernels use: 64-bit multiplies and conversions (DQ), 16-bit masks (BW), and
// masked 128/256-bit forms (VL).
inline bool HasAvx512() {
  static const bool has = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                          __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl");
  return has;
}

}  // namespace mnemo::world::simd
#endif
