// Depth noise, the simulator's largest cost: two draws, a log, a square root and a cosine per
// valid pixel (perf on `mnemo bench scale`: half of camera_source's CPU). Every kernel here gives
// bit for bit the millimetres of `d + rng.Normal(0.0, sigma)` rounded (Rng::Normal's formula on its
// draws, in its order), so frames, op streams and outcomes do not depend on which one ran.
//
// The trick the fast kernels use: the result is an integer, so an approximation of the noisy depth
// decides it whenever it lies farther than its error bound from a rounding boundary or the clamp;
// otherwise the exact formula (std::log, std::cos) decides. Rng is splitmix64, a counter: the k-th
// draw from now is a function of state + k * gamma alone, so the vector kernels compute four
// (AVX2, doubles) or sixteen (AVX-512, floats with a per-lane bound) pixels' draws at once and the
// stream is the same as one pixel after another.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "world/renderer.h"
#include "world/simd.h"

namespace mnemo::world {
namespace {

constexpr uint64_t kGamma = 0x9e3779b97f4a7c15ull;  // splitmix64's increment (world/rng.h)

double SigmaMm(const NoiseOptions& o, uint16_t d) {
  const double z = d * 0.001;
  return o.depth_sigma_a_mm + o.depth_sigma_b_mm * (z - 0.4) * (z - 0.4);
}

// The reference: Rng::Normal's formula on draws u1, u2, rounded to millimetres and clamped.
uint16_t ExactNoisyDepth(uint16_t d, double sigma, double u1, double u2) {
  const double noisy = d + (0.0 + sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2));
  return static_cast<uint16_t>(std::clamp(noisy, 1.0, 65535.0) + 0.5);
}

// The reference for the valid pixel of rank `rank` in a batch whose draws start at counter `state`.
uint16_t ExactNoisyDepthAt(const NoiseOptions& o, uint16_t d, uint64_t state, uint64_t rank) {
  Rng draws;
  draws.set_state(state + 2 * rank * kGamma);
  const double u1 = 1.0 - draws.Uniform(), u2 = draws.Uniform();
  return ExactNoisyDepth(d, SigmaMm(o, d), u1, u2);
}

// The portable kernel. cosf is several times cheaper than cos and within |arg - float(arg)| + 1
// float ulp < 5e-7 of cos(arg) (glibc's cosf: < 0.6 ulp), so it decides whenever the noisy depth
// is farther than twice that error (times the scale, plus 1e-6 mm of slack for rounding) from a
// boundary: all but an estimated few pixels in 10^5 (2e-5-4e-5 at 1-3 m, not counted at run time).
uint16_t PortableNoisyDepth(uint16_t d, double sigma, Rng& rng) {
  const double u1 = 1.0 - rng.Uniform();  // Rng::Normal's draws, in its order
  const double u2 = rng.Uniform();
  const double scale = sigma * std::sqrt(-2.0 * std::log(u1));
  const double arg = 6.283185307179586 * u2;
  const double fast = d + scale * static_cast<double>(std::cos(static_cast<float>(arg)));
  const double margin = std::abs(scale) * 1e-6 + 1e-6;
  const double lo = fast - margin + 0.5, hi = fast + margin + 0.5;
  if (lo >= 1.5 && hi <= 65535.0 && std::floor(lo) == std::floor(hi)) return static_cast<uint16_t>(lo);
  return ExactNoisyDepth(d, sigma, u1, u2);
}

void PortableKernel(const NoiseOptions& o, Rng& rng, std::vector<uint16_t>* depth_mm) {
  for (auto& d : *depth_mm) {
    if (d != 0) d = PortableNoisyDepth(d, SigmaMm(o, d), rng);
  }
}

#ifdef MNEMO_WORLD_SIMD
// Four lanes of splitmix64's output mix. AVX2 has no 64-bit multiply: (a * b) mod 2^64 is
// lo(a) lo(b) + ((hi(a) lo(b) + lo(a) hi(b)) << 32).
MNEMO_AVX2 inline __m256i MulConst64(__m256i a, uint64_t b) {
  const __m256i bl = _mm256_set1_epi64x(static_cast<int64_t>(b & 0xffffffffull));
  const __m256i bh = _mm256_set1_epi64x(static_cast<int64_t>(b >> 32));
  const __m256i cross = _mm256_add_epi64(_mm256_mul_epu32(_mm256_srli_epi64(a, 32), bl), _mm256_mul_epu32(a, bh));
  return _mm256_add_epi64(_mm256_mul_epu32(a, bl), _mm256_slli_epi64(cross, 32));
}

MNEMO_AVX2 inline __m256i Mix(__m256i z) {
  z = MulConst64(_mm256_xor_si256(z, _mm256_srli_epi64(z, 30)), 0xbf58476d1ce4e5b9ull);
  z = MulConst64(_mm256_xor_si256(z, _mm256_srli_epi64(z, 27)), 0x94d049bb133111ebull);
  return _mm256_xor_si256(z, _mm256_srli_epi64(z, 31));
}

MNEMO_AVX2 inline __m256d c(double v) { return _mm256_set1_pd(v); }

// k[0] + z (k[1] + z (k[2] + ...)), by Horner's rule; no fused multiply-adds (see CMakeLists).
template <size_t N>
MNEMO_AVX2 inline __m256d Horner(__m256d z, const double (&k)[N]) {
  __m256d r = c(k[N - 1]);
  for (size_t i = N - 1; i-- > 0;) r = _mm256_add_pd(c(k[i]), _mm256_mul_pd(z, r));
  return r;
}

// Rng::Uniform exactly: (x >> 11) * 2^-53. The 53-bit integer is converted as two halves, each
// exact through the 2^52 exponent trick, and their sum is exact (it fits 53 bits).
MNEMO_AVX2 inline __m256d Uniform(__m256i x) {
  const __m256i v = _mm256_srli_epi64(x, 11);
  const __m256i magic = _mm256_set1_epi64x(0x4330000000000000ll);  // the bits of 2^52
  const __m256d two52 = _mm256_set1_pd(4503599627370496.0);
  const __m256d hi = _mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(_mm256_srli_epi64(v, 32), magic)), two52);
  const __m256d lo = _mm256_sub_pd(
      _mm256_castsi256_pd(_mm256_or_si256(_mm256_and_si256(v, _mm256_set1_epi64x(0xffffffffll)), magic)), two52);
  const __m256d n = _mm256_add_pd(_mm256_mul_pd(hi, _mm256_set1_pd(4294967296.0)), lo);
  return _mm256_mul_pd(n, _mm256_set1_pd(1.0 / 9007199254740992.0));
}

// log(x) for normal x > 0: fdlibm's e_log.c without its special cases (x = 2^k m, m in
// [sqrt(2)/2, sqrt(2)), f = m - 1, its degree-14 series in s = f / (2 + f)). fdlibm bounds its
// error by 1 ulp; the kernel assumes 1e-13 relative, and the bit-identity test checks the outcome.
MNEMO_AVX2 inline __m256d Log(__m256d x) {
  const __m256i bits = _mm256_castpd_si256(x);
  __m256i k = _mm256_sub_epi64(_mm256_srli_epi64(bits, 52), _mm256_set1_epi64x(1023));
  __m256d m = _mm256_castsi256_pd(_mm256_or_si256(_mm256_and_si256(bits, _mm256_set1_epi64x(0x000fffffffffffffll)),
                                                  _mm256_set1_epi64x(0x3ff0000000000000ll)));
  const __m256d big = _mm256_cmp_pd(m, _mm256_set1_pd(1.4142135623730951), _CMP_GT_OQ);
  m = _mm256_blendv_pd(m, _mm256_mul_pd(m, _mm256_set1_pd(0.5)), big);
  k = _mm256_sub_epi64(k, _mm256_castpd_si256(big));  // the mask is all ones (-1) where halved
  // k is in [-1074, 1024]: an exact double through the same exponent trick, offset by 2^11.
  const __m256d dk = _mm256_sub_pd(
      _mm256_castsi256_pd(_mm256_or_si256(_mm256_add_epi64(k, _mm256_set1_epi64x(2048)), _mm256_set1_epi64x(0x4330000000000000ll))),
      _mm256_set1_pd(4503599627370496.0 + 2048.0));
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d f = _mm256_sub_pd(m, one);  // exact (Sterbenz)
  const __m256d s = _mm256_div_pd(f, _mm256_add_pd(_mm256_set1_pd(2.0), f));
  const __m256d z = _mm256_mul_pd(s, s);
  const __m256d w = _mm256_mul_pd(z, z);
  const __m256d t1 = _mm256_mul_pd(w, Horner(w, {3.999999999940941908e-01, 2.222219843214978396e-01, 1.531383769920937332e-01}));
  const __m256d t2 = _mm256_mul_pd(
      z, Horner(w, {6.666666666666735130e-01, 2.857142874366239149e-01, 1.818357216161805012e-01, 1.479819860511658591e-01}));
  const __m256d r = _mm256_add_pd(t2, t1);
  const __m256d hfsq = _mm256_mul_pd(_mm256_mul_pd(c(0.5), f), f);
  // log = k ln2_hi - ((hfsq - (s (hfsq + R) + k ln2_lo)) - f)
  const __m256d inner = _mm256_add_pd(_mm256_mul_pd(s, _mm256_add_pd(hfsq, r)), _mm256_mul_pd(dk, c(1.90821492927058770002e-10)));
  return _mm256_sub_pd(_mm256_mul_pd(dk, c(6.93147180369123816490e-01)), _mm256_sub_pd(_mm256_sub_pd(hfsq, inner), f));
}

// cos(a) for a in [0, 2 pi): a = k pi/2 + x with |x| <= pi/4 (Cody-Waite with fdlibm's 33-bit
// pi/2, so k pi/2 is exact for k <= 4 and a - k pi/2 is exact by Sterbenz), then fdlibm's
// k_cos.c / k_sin.c polynomials by quadrant. Absolute error about 1e-16; assumed 1e-13.
MNEMO_AVX2 inline __m256d Cos(__m256d a) {
  const __m256d k = _mm256_round_pd(_mm256_mul_pd(a, c(6.36619772367581382433e-01)), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  const __m256d x = _mm256_sub_pd(_mm256_sub_pd(a, _mm256_mul_pd(k, c(1.57079632673412561417e+00))),
                                  _mm256_mul_pd(k, c(6.07710050650619224932e-11)));
  const __m256d z = _mm256_mul_pd(x, x);
  // k_cos: 1 - (z/2 - z r), r = z (C1 + z (C2 + ... + z C6))
  const __m256d rc = _mm256_mul_pd(z, Horner(z, {4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
                                                  -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11}));
  const __m256d cosx = _mm256_sub_pd(c(1.0), _mm256_sub_pd(_mm256_mul_pd(c(0.5), z), _mm256_mul_pd(z, rc)));
  // k_sin: x + x z (S1 + z (S2 + ... + z S6))
  const __m256d rs = Horner(z, {8.33333333332248946124e-03, -1.98412698298579493134e-04, 2.75573137070700676789e-06,
                                -2.50507602534068634195e-08, 1.58969099521155010221e-10});
  const __m256d sinx = _mm256_add_pd(x, _mm256_mul_pd(_mm256_mul_pd(z, x), _mm256_add_pd(c(-1.66666666666666324348e-01), _mm256_mul_pd(z, rs))));
  // Quadrant q = k mod 4: cos x, -sin x, -cos x, sin x.
  const __m256d q = _mm256_sub_pd(k, _mm256_mul_pd(c(4.0), _mm256_floor_pd(_mm256_mul_pd(k, c(0.25)))));
  const __m256d odd = _mm256_or_pd(_mm256_cmp_pd(q, c(1.0), _CMP_EQ_OQ), _mm256_cmp_pd(q, c(3.0), _CMP_EQ_OQ));
  const __m256d neg = _mm256_or_pd(_mm256_cmp_pd(q, c(1.0), _CMP_EQ_OQ), _mm256_cmp_pd(q, c(2.0), _CMP_EQ_OQ));
  const __m256d v = _mm256_blendv_pd(cosx, sinx, odd);
  return _mm256_xor_pd(v, _mm256_and_pd(neg, c(-0.0)));
}

// Four neighbouring pixels px[0..4), all valid, whose draws start at counter `state`: pixel l
// draws state + (2l + 1) gamma, then state + (2l + 2) gamma.
MNEMO_AVX2 void Avx2Four(const NoiseOptions& o, uint64_t state, __m128i in16, uint16_t* px) {
  const __m256i ctr = _mm256_add_epi64(_mm256_set1_epi64x(static_cast<int64_t>(state)),
                                       _mm256_setr_epi64x(static_cast<int64_t>(kGamma), static_cast<int64_t>(3 * kGamma),
                                                          static_cast<int64_t>(5 * kGamma), static_cast<int64_t>(7 * kGamma)));
  const __m256d d = _mm256_cvtepi32_pd(_mm_cvtepu16_epi32(in16));
  const __m256d z = _mm256_mul_pd(d, c(0.001));
  const __m256d t = _mm256_sub_pd(z, c(0.4));
  const __m256d sigma = _mm256_add_pd(c(o.depth_sigma_a_mm), _mm256_mul_pd(_mm256_mul_pd(c(o.depth_sigma_b_mm), t), t));
  const __m256d u1 = _mm256_sub_pd(c(1.0), Uniform(Mix(ctr)));
  const __m256d u2 = Uniform(Mix(_mm256_add_epi64(ctr, _mm256_set1_epi64x(static_cast<int64_t>(kGamma)))));
  const __m256d scale = _mm256_mul_pd(sigma, _mm256_sqrt_pd(_mm256_mul_pd(c(-2.0), Log(u1))));
  const __m256d fast = _mm256_add_pd(d, _mm256_mul_pd(scale, Cos(_mm256_mul_pd(c(6.283185307179586), u2))));
  // Both approximations within 1e-13 (above), the roundings of d + scale cos within 1e-10 mm.
  const __m256d abs_scale = _mm256_andnot_pd(c(-0.0), scale);
  const __m256d margin = _mm256_add_pd(_mm256_mul_pd(abs_scale, c(1e-12)), c(1e-9));
  const __m256d lo = _mm256_add_pd(_mm256_sub_pd(fast, margin), c(0.5));
  const __m256d hi = _mm256_add_pd(_mm256_add_pd(fast, margin), c(0.5));
  // NaN-safe: an ordered compare fails, so a lane that is not plainly inside goes the exact way.
  const __m256d ok = _mm256_and_pd(_mm256_and_pd(_mm256_cmp_pd(lo, c(1.5), _CMP_GE_OQ), _mm256_cmp_pd(hi, c(65535.0), _CMP_LE_OQ)),
                                   _mm256_cmp_pd(_mm256_floor_pd(lo), _mm256_floor_pd(hi), _CMP_EQ_OQ));
  const int ok_lanes = _mm256_movemask_pd(ok);
  const __m128i mm = _mm256_cvttpd_epi32(_mm256_and_pd(lo, ok));  // in [1, 65535] where ok
  if (ok_lanes == 0xf) {
    _mm_storel_epi64(reinterpret_cast<__m128i*>(px), _mm_packus_epi32(mm, mm));
    return;
  }
  alignas(16) int32_t fastest[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(fastest), mm);
  for (int l = 0; l < 4; ++l) {
    if (ok_lanes & (1 << l)) {
      px[l] = static_cast<uint16_t>(fastest[l]);
      continue;
    }
    px[l] = ExactNoisyDepthAt(o, px[l], state, static_cast<uint64_t>(l));
  }
}

MNEMO_AVX2 void Avx2Kernel(const NoiseOptions& o, Rng& rng, std::vector<uint16_t>* depth_mm) {
  // Four pixels at a time where all four are valid (most of a frame); elsewhere one at a time,
  // an invalid pixel drawing nothing. Either way the draws go to the valid pixels in order.
  Rng one_by_one = rng;
  uint64_t state = rng.state();
  uint16_t* d = depth_mm->data();
  const size_t size = depth_mm->size();
  size_t i = 0;
  for (; i + 4 <= size; i += 4) {
    const __m128i four = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(d + i));
    if ((_mm_movemask_epi8(_mm_cmpeq_epi16(four, _mm_setzero_si128())) & 0xff) == 0) {
      Avx2Four(o, state, four, d + i);
      state += 8 * kGamma;
      continue;
    }
    one_by_one.set_state(state);
    for (size_t k = i; k < i + 4; ++k) {
      if (d[k] != 0) d[k] = PortableNoisyDepth(d[k], SigmaMm(o, d[k]), one_by_one);
    }
    state = one_by_one.state();
  }
  one_by_one.set_state(state);
  for (; i < size; ++i) {
    if (d[i] != 0) d[i] = PortableNoisyDepth(d[i], SigmaMm(o, d[i]), one_by_one);
  }
  rng.set_state(one_by_one.state());
}


// Sixteen lanes, in single precision (perf on `mnemo bench scale`: the AVX2 kernel was a fifth of
// the stack's CPU, its double log and cosine most of it). AVX-512DQ multiplies 64-bit lanes for
// splitmix64 and converts them to floats natively, and masks let a batch hold invalid pixels: a
// valid pixel's draws follow from its rank among the batch's valid pixels (an expand of the
// consecutive counters), so only the tail and the lanes near a boundary go one by one.
//
// The noise term sigma s cos(theta), s = sqrt(-2 ln u1), is approximated in floats and bounded
// per lane, each bound about three times what it stands for:
//   L = -ln u1:  u1 = (2^53 - X) 2^-53 is exact as an integer, its float within 6e-8 relative, so
//                ln within 6e-8 absolute, and fdlibm's logf within 2 ulp: |dL| <= 2e-7 + 1e-6 L;
//   s:           |s - s_f| = |s^2 - s_f^2| / (s + s_f) <= 2 |dL| / s_f, plus the sqrt's rounding;
//   cos:         theta = 2 pi u2 in floats within 1e-6 rad, reduction and Cephes' polynomials
//                within 2e-7: |dcos| <= 4e-6.
// The double sum d + sigma s_f cos_f then decides whenever it lies farther than that from a
// rounding boundary (about 1 pixel in 10^4 does not, at 1-3 m), else the exact formula does.
//
// GCC 12's intrinsics fill unused lanes from _mm512_undefined_*(), a self-initialised variable
// that -Wmaybe-uninitialized reports at every use (a known false positive of the headers).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

MNEMO_AVX512 inline __m512d c8(double v) { return _mm512_set1_pd(v); }
MNEMO_AVX512 inline __m512 f16(float v) { return _mm512_set1_ps(v); }

MNEMO_AVX512 inline __m512i Mix8(__m512i z) {
  z = _mm512_mullo_epi64(_mm512_xor_si512(z, _mm512_srli_epi64(z, 30)), _mm512_set1_epi64(static_cast<int64_t>(0xbf58476d1ce4e5b9ull)));
  z = _mm512_mullo_epi64(_mm512_xor_si512(z, _mm512_srli_epi64(z, 27)), _mm512_set1_epi64(static_cast<int64_t>(0x94d049bb133111ebull)));
  return _mm512_xor_si512(z, _mm512_srli_epi64(z, 31));
}

// ln(x) for normal x > 0: fdlibm's e_logf.c without its special cases (x = 2^k m, m in
// [sqrt(2)/2, sqrt(2)), f = m - 1, its degree-8 series in s = f / (2 + f)).
MNEMO_AVX512 inline __m512 LogF16(__m512 x) {
  const __m512i bits = _mm512_castps_si512(x);
  __m512i k = _mm512_sub_epi32(_mm512_srli_epi32(bits, 23), _mm512_set1_epi32(127));
  __m512 m = _mm512_castsi512_ps(_mm512_or_si512(_mm512_and_si512(bits, _mm512_set1_epi32(0x007fffff)), _mm512_set1_epi32(0x3f800000)));
  const __mmask16 big = _mm512_cmp_ps_mask(m, f16(1.41421356f), _CMP_GT_OQ);
  m = _mm512_mask_mul_ps(m, big, m, f16(0.5f));
  k = _mm512_mask_add_epi32(k, big, k, _mm512_set1_epi32(1));
  const __m512 fk = _mm512_cvtepi32_ps(k);
  const __m512 f = _mm512_sub_ps(m, f16(1.0f));
  const __m512 s = _mm512_div_ps(f, _mm512_add_ps(f16(2.0f), f));
  const __m512 z = _mm512_mul_ps(s, s);
  const __m512 w = _mm512_mul_ps(z, z);
  const __m512 t1 = _mm512_mul_ps(w, _mm512_add_ps(f16(4.0000972152e-01f), _mm512_mul_ps(w, f16(2.4279078841e-01f))));
  const __m512 t2 = _mm512_mul_ps(z, _mm512_add_ps(f16(6.6666662693e-01f), _mm512_mul_ps(w, f16(2.8498786688e-01f))));
  const __m512 r = _mm512_add_ps(t2, t1);
  const __m512 hfsq = _mm512_mul_ps(_mm512_mul_ps(f16(0.5f), f), f);
  const __m512 inner = _mm512_add_ps(_mm512_mul_ps(s, _mm512_add_ps(hfsq, r)), _mm512_mul_ps(fk, f16(9.0580006145e-06f)));
  return _mm512_sub_ps(_mm512_mul_ps(fk, f16(6.9313812256e-01f)), _mm512_sub_ps(_mm512_sub_ps(hfsq, inner), f));
}

// cos(a) for a in [0, 2 pi]: a = k pi/2 + x with |x| <= pi/4 (fdlibm's 17-bit pi/2, so k pi/2 is
// exact for k <= 4 and a - k pi/2 exact by Sterbenz), then Cephes' sinf / cosf polynomials.
MNEMO_AVX512 inline __m512 CosF16(__m512 a) {
  const __m512 k = _mm512_roundscale_ps(_mm512_mul_ps(a, f16(6.3661977237e-01f)), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  const __m512 x = _mm512_sub_ps(_mm512_sub_ps(a, _mm512_mul_ps(k, f16(1.5707855225e+00f))), _mm512_mul_ps(k, f16(1.0804334124e-05f)));
  const __m512 z = _mm512_mul_ps(x, x);
  const __m512 cosx = _mm512_add_ps(
      _mm512_sub_ps(f16(1.0f), _mm512_mul_ps(f16(0.5f), z)),
      _mm512_mul_ps(_mm512_mul_ps(z, z),
                    _mm512_add_ps(f16(4.166664568298827e-02f),
                                  _mm512_mul_ps(z, _mm512_add_ps(f16(-1.388731625493765e-03f), _mm512_mul_ps(z, f16(2.443315711809948e-05f)))))));
  const __m512 sinx = _mm512_add_ps(
      x, _mm512_mul_ps(_mm512_mul_ps(x, z),
                       _mm512_add_ps(f16(-1.6666654611e-01f),
                                     _mm512_mul_ps(z, _mm512_add_ps(f16(8.3321608736e-03f), _mm512_mul_ps(z, f16(-1.9515295891e-04f)))))));
  const __m512i q = _mm512_and_si512(_mm512_cvtps_epi32(k), _mm512_set1_epi32(3));  // k mod 4
  const __mmask16 q1 = _mm512_cmpeq_epi32_mask(q, _mm512_set1_epi32(1)), q2 = _mm512_cmpeq_epi32_mask(q, _mm512_set1_epi32(2)),
                  q3 = _mm512_cmpeq_epi32_mask(q, _mm512_set1_epi32(3));
  // Quadrant q: cos x, -sin x, -cos x, sin x.
  const __m512 v = _mm512_mask_blend_ps(static_cast<__mmask16>(q1 | q3), cosx, sinx);
  return _mm512_mask_xor_ps(v, static_cast<__mmask16>(q1 | q2), v, f16(-0.0f));
}

// Two 8-lane halves of a float vector, as doubles.
MNEMO_AVX512 inline __m512d LowPd(__m512 v) { return _mm512_cvtps_pd(_mm512_castps512_ps256(v)); }
MNEMO_AVX512 inline __m512d HighPd(__m512 v) {
  return _mm512_cvtps_pd(_mm256_castpd_ps(_mm512_extractf64x4_pd(_mm512_castps_pd(v), 1)));
}

// Pixels px[0..8) of a batch: the double tail of the bound and the store. Returns the lanes
// the exact formula must decide.
MNEMO_AVX512 inline unsigned DecideEight(const NoiseOptions& o, __mmask8 valid, __m128i in16, __m512d lf, __m512d sf, __m512d cf,
                                         uint16_t* px) {
  const __m512d d = _mm512_cvtepi32_pd(_mm256_cvtepu16_epi32(in16));
  const __m512d t = _mm512_sub_pd(_mm512_mul_pd(d, c8(0.001)), c8(0.4));
  const __m512d sigma = _mm512_add_pd(c8(o.depth_sigma_a_mm), _mm512_mul_pd(_mm512_mul_pd(c8(o.depth_sigma_b_mm), t), t));
  const __m512d fast = _mm512_add_pd(d, _mm512_mul_pd(_mm512_mul_pd(sigma, sf), cf));
  // The bounds above; s_f = 0 gives an infinite bound, so the exact formula decides.
  const __m512d dl = _mm512_add_pd(c8(2e-7), _mm512_mul_pd(c8(1e-6), lf));
  const __m512d ds = _mm512_add_pd(_mm512_div_pd(_mm512_add_pd(dl, dl), sf), _mm512_mul_pd(c8(2e-7), sf));
  const __m512d dcos = c8(4e-6);
  const __m512d margin =
      _mm512_add_pd(_mm512_mul_pd(_mm512_abs_pd(sigma),
                                  _mm512_add_pd(_mm512_mul_pd(ds, _mm512_add_pd(_mm512_abs_pd(cf), dcos)), _mm512_mul_pd(sf, dcos))),
                    c8(1e-9));
  const __m512d lo = _mm512_add_pd(_mm512_sub_pd(fast, margin), c8(0.5));
  const __m512d hi = _mm512_add_pd(_mm512_add_pd(fast, margin), c8(0.5));
  // NaN-safe: an ordered compare fails, so a lane that is not plainly inside goes the exact way.
  const __mmask8 ok = valid & _mm512_cmp_pd_mask(lo, c8(1.5), _CMP_GE_OQ) & _mm512_cmp_pd_mask(hi, c8(65535.0), _CMP_LE_OQ) &
                      _mm512_cmp_pd_mask(_mm512_roundscale_pd(lo, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC),
                                         _mm512_roundscale_pd(hi, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC), _CMP_EQ_OQ);
  const __m256i mm = _mm512_maskz_cvttpd_epi32(ok, lo);  // in [1, 65535] where ok
  _mm_mask_storeu_epi16(px, ok, _mm256_cvtusepi32_epi16(mm));
  return static_cast<unsigned>(valid & ~ok);
}

// u1 = 1 - (x1 >> 11) 2^-53 and u2 = (x2 >> 11) 2^-53, Rng::Normal's draws at counters ctr and
// ctr + gamma, as floats times 2^53 (the integers exact, their floats within 6e-8).
MNEMO_AVX512 inline __m256 U1Scaled(__m512i ctr) {
  return _mm512_cvtepu64_ps(_mm512_sub_epi64(_mm512_set1_epi64(1ll << 53), _mm512_srli_epi64(Mix8(ctr), 11)));
}
MNEMO_AVX512 inline __m256 U2Scaled(__m512i ctr) {
  return _mm512_cvtepu64_ps(_mm512_srli_epi64(Mix8(_mm512_add_epi64(ctr, _mm512_set1_epi64(static_cast<int64_t>(kGamma)))), 11));
}

// Sixteen neighbouring pixels px[0..16), `valid` marking the non-zero ones, whose draws start at
// counter `state`: the valid pixel of rank r draws state + (2r + 1) gamma, then state + (2r + 2)
// gamma. Invalid lanes compute on counter 0 (finite: u1 = 1) and are never stored. Sixteen at a
// time because the chain from draw to bound is long: two batches of eight in flight keep the
// vector units busy where one waited on its divides.
MNEMO_AVX512 void Avx512Sixteen(const NoiseOptions& o, uint64_t state, __mmask16 valid, uint16_t* px) {
  const __mmask8 valid_lo = static_cast<__mmask8>(valid), valid_hi = static_cast<__mmask8>(valid >> 8);
  const __m512i gammas = _mm512_mullo_epi64(_mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15), _mm512_set1_epi64(static_cast<int64_t>(kGamma)));
  const uint64_t state_hi = state + 2 * static_cast<uint64_t>(__builtin_popcount(valid_lo)) * kGamma;
  const __m512i ctr_lo = _mm512_maskz_expand_epi64(valid_lo, _mm512_add_epi64(_mm512_set1_epi64(static_cast<int64_t>(state)), gammas));
  const __m512i ctr_hi = _mm512_maskz_expand_epi64(valid_hi, _mm512_add_epi64(_mm512_set1_epi64(static_cast<int64_t>(state_hi)), gammas));
  const __m512 two_m53 = f16(1.1102230246251565e-16f);  // 2^-53, exact
  const __m512 u1 = _mm512_mul_ps(_mm512_insertf32x8(_mm512_castps256_ps512(U1Scaled(ctr_lo)), U1Scaled(ctr_hi), 1), two_m53);
  const __m512 u2 = _mm512_mul_ps(_mm512_insertf32x8(_mm512_castps256_ps512(U2Scaled(ctr_lo)), U2Scaled(ctr_hi), 1), two_m53);
  const __m512 l = _mm512_sub_ps(_mm512_setzero_ps(), LogF16(u1));  // -ln u1 >= 0
  const __m512 sf = _mm512_sqrt_ps(_mm512_add_ps(l, l));
  const __m512 cf = CosF16(_mm512_mul_ps(f16(6.28318531f), u2));
  const __m256i in = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(px));
  const unsigned rest_lo = DecideEight(o, valid_lo, _mm256_castsi256_si128(in), LowPd(l), LowPd(sf), LowPd(cf), px);
  const unsigned rest_hi = DecideEight(o, valid_hi, _mm256_extracti128_si256(in, 1), HighPd(l), HighPd(sf), HighPd(cf), px + 8);
  const unsigned rest = rest_lo | (rest_hi << 8);
  if (rest == 0) return;
  for (int lane = 0; lane < 16; ++lane) {
    if (!(rest & (1u << lane))) continue;
    const uint64_t rank = static_cast<uint64_t>(__builtin_popcount(static_cast<unsigned>(valid) & ((1u << lane) - 1)));
    px[lane] = ExactNoisyDepthAt(o, px[lane], state, rank);
  }
}

MNEMO_AVX512 void Avx512Kernel(const NoiseOptions& o, Rng& rng, std::vector<uint16_t>* depth_mm) {
  uint64_t state = rng.state();
  uint16_t* d = depth_mm->data();
  const size_t size = depth_mm->size();
  size_t i = 0;
  for (; i + 16 <= size; i += 16) {
    const __m256i sixteen = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(d + i));
    const __mmask16 valid = _mm256_test_epi16_mask(sixteen, sixteen);
    if (valid == 0) continue;
    Avx512Sixteen(o, state, valid, d + i);
    state += 2 * static_cast<uint64_t>(__builtin_popcount(static_cast<unsigned>(valid))) * kGamma;
  }
  Rng one_by_one = rng;
  one_by_one.set_state(state);
  for (; i < size; ++i) {
    if (d[i] != 0) d[i] = PortableNoisyDepth(d[i], SigmaMm(o, d[i]), one_by_one);
  }
  rng.set_state(one_by_one.state());
}
#pragma GCC diagnostic pop

#endif

}  // namespace

namespace detail {

bool ApplyDepthNoiseWith(NoiseKernel kernel, const NoiseOptions& o, Rng& rng, std::vector<uint16_t>* depth_mm) {
#ifdef MNEMO_WORLD_SIMD
  const bool avx2 = simd::HasAvx2(), avx512 = simd::HasAvx512();
#else
  const bool avx2 = false, avx512 = false;
#endif
  if ((kernel == NoiseKernel::kAvx2 && !avx2) || (kernel == NoiseKernel::kAvx512 && !avx512)) return false;
  if (o.depth_sigma_a_mm <= 0 && o.depth_sigma_b_mm <= 0) return true;
#ifdef MNEMO_WORLD_SIMD
  if ((kernel == NoiseKernel::kAvx512 || kernel == NoiseKernel::kAuto) && avx512) {
    Avx512Kernel(o, rng, depth_mm);
    return true;
  }
  if (kernel != NoiseKernel::kPortable && avx2) {
    Avx2Kernel(o, rng, depth_mm);
    return true;
  }
#endif
  PortableKernel(o, rng, depth_mm);
  return true;
}

}  // namespace detail

void ApplyDepthNoise(const NoiseOptions& o, Rng& rng, std::vector<uint16_t>* depth_mm) {
  detail::ApplyDepthNoiseWith(detail::NoiseKernel::kAuto, o, rng, depth_mm);
}

}  // namespace mnemo::world
