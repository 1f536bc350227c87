// AVX2 + FMA helpers for the hand-written row kernels (8 pixels per step). Each is compiled
// for that target only and always inlined, so it may only be called from a function that is
// itself target("avx2,fma") and is reached through a run-time check (simd::activeLevel() >= 1).
#pragma once

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SL_HAVE_AVX2_KERNELS 1

#include <immintrin.h>

#include <cstdint>

#include "core/codec/phase_kernels.h"

#define SL_AVX2_INLINE __attribute__((target("avx2,fma"), always_inline)) inline

namespace sl::avx2 {

// Software prefetch of `count` frame rows kPrefetchAhead bytes past pixel i (call once per 64
// pixels). A frame's rows are contiguous, so this reaches two rows below; with a dozen frames
// read side by side the hardware prefetcher alone leaves part of every DRAM read exposed
// (about 4 % of a 12-frame decode). Prefetches never fault past the end of a frame.
constexpr int kPrefetchAhead = 4096;
SL_AVX2_INLINE void prefetchAhead(const uint8_t* const* rows, int count, int i) {
    for (int k = 0; k < count; ++k)
        _mm_prefetch(reinterpret_cast<const char*>(reinterpret_cast<uintptr_t>(rows[k]) + i + kPrefetchAhead),
                     _MM_HINT_T0);
}

// Eight unsigned bytes as floats.
SL_AVX2_INLINE __m256 load8(const uint8_t* p) {
    return _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))));
}

// √x for x ≥ 0 (0 for x = 0): the hardware estimate refined by one Newton step (relative error
// ~1e-7).
SL_AVX2_INLINE __m256 sqrt8(__m256 x) {
    const __m256 nz = _mm256_cmp_ps(x, _mm256_setzero_ps(), _CMP_GT_OQ);
    __m256 r = _mm256_and_ps(_mm256_rsqrt_ps(x), nz);
    const __m256 xr = _mm256_mul_ps(x, r);
    // r' = r·(1.5 − 0.5·x·r²); √x = x·r'
    return _mm256_mul_ps(xr, _mm256_fnmadd_ps(_mm256_mul_ps(_mm256_set1_ps(0.5f), xr), r, _mm256_set1_ps(1.5f)));
}

// atan2(y, x) in [0, 2π) (atan2p8, or atan2p8n for several blocks at once): the polynomial of
// kernels::atan2p (same accuracy), with the octant
// arithmetic done on sign bits instead of compare-and-blend chains. It evaluates
// π + atan2(−y, −x): with r0 = atan(min/max) ∈ [0, π/4], atan2(−y, −x) = ±(off ± r0), where the
// inner sign and offset depend only on the octant, and a sign flip distributes over the sum, so
// the result is (r0 ^ sign) + offset with both computed beside the polynomial. The blend
// version costs about 21 cycles per 8 pixels on Zen 2, this one 15. The value 2π (y = −0 with
// x > 0, or round-off next to it) is returned as the largest float below 2π.
// kCoarse: the polynomial of pstools::atan2pCoarse instead (error < 5e-3 rad).
// U independent 8-pixel blocks with every statement issued for all of them in turn: one block's
// chain is ~60 cycles deep, and interleaving lets the out-of-order core fill the gaps.
template <int U, bool kCoarse = false>
SL_AVX2_INLINE void atan2p8n(const __m256* y, const __m256* x, __m256* out) {
    const __m256 sgn = _mm256_set1_ps(-0.0f);
    __m256 ax[U], ay[U], t[U], r0[U];
#pragma GCC unroll 4
    for (int j = 0; j < U; ++j) ax[j] = _mm256_andnot_ps(sgn, x[j]), ay[j] = _mm256_andnot_ps(sgn, y[j]);
#pragma GCC unroll 4
    for (int j = 0; j < U; ++j)
        t[j] = _mm256_div_ps(_mm256_min_ps(ax[j], ay[j]),
                             _mm256_max_ps(_mm256_max_ps(ax[j], ay[j]), _mm256_set1_ps(1e-30f)));
    if (kCoarse) {
        // t·(π/4 + 0.2733·(1 − t))
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j)
            r0[j] = _mm256_mul_ps(t[j], _mm256_fnmadd_ps(_mm256_set1_ps(0.2733f), t[j],
                                                         _mm256_set1_ps(0.78539816f + 0.2733f)));
    } else {
        __m256 s[U], p[U];
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) s[j] = _mm256_mul_ps(t[j], t[j]);
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) p[j] = _mm256_fmadd_ps(_mm256_set1_ps(-0.0117212f), s[j], _mm256_set1_ps(0.05265332f));
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) p[j] = _mm256_fmadd_ps(p[j], s[j], _mm256_set1_ps(-0.11643287f));
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) p[j] = _mm256_fmadd_ps(p[j], s[j], _mm256_set1_ps(0.19354346f));
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) p[j] = _mm256_fmadd_ps(p[j], s[j], _mm256_set1_ps(-0.33262347f));
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) p[j] = _mm256_fmadd_ps(p[j], s[j], _mm256_set1_ps(0.99997726f));
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) r0[j] = _mm256_mul_ps(p[j], t[j]);
    }
    // Octant of (−y, −x): |y| > |x| gives π/2 − r0; −x < 0 (x > 0) gives π − (that); the sign
    // of −y is applied last; then + π.
#pragma GCC unroll 4
    for (int j = 0; j < U; ++j) {
        const __m256 swap = _mm256_cmp_ps(ay[j], ax[j], _CMP_GT_OQ);
        const __m256 xpos = _mm256_cmp_ps(x[j], _mm256_setzero_ps(), _CMP_GT_OQ);
        const __m256 sx = _mm256_and_ps(xpos, sgn), sy = _mm256_andnot_ps(y[j], sgn);
        const __m256 flip = _mm256_xor_ps(_mm256_xor_ps(_mm256_and_ps(swap, sgn), sx), sy);
        __m256 off = _mm256_xor_ps(_mm256_and_ps(swap, _mm256_set1_ps(1.57079632679f)), sx);
        off = _mm256_add_ps(off, _mm256_and_ps(xpos, _mm256_set1_ps(kernels::kPi)));
        off = _mm256_add_ps(_mm256_xor_ps(off, sy), _mm256_set1_ps(kernels::kPi));
        const __m256 r = _mm256_add_ps(_mm256_xor_ps(r0[j], flip), off);
        out[j] = _mm256_min_ps(r, _mm256_set1_ps(6.28318501f));  // largest float below 2π
    }
}

template <bool kCoarse = false>
SL_AVX2_INLINE __m256 atan2p8(__m256 y, __m256 x) {
    __m256 r;
    atan2p8n<1, kCoarse>(&y, &x, &r);
    return r;
}

// Eight bytes: 255 where the float compare mask is set, else 0.
SL_AVX2_INLINE void storeMask8(uint8_t* p, __m256 m) {
    const __m256i i = _mm256_castps_si256(m);
    const __m128i w = _mm_packs_epi32(_mm256_castsi256_si128(i), _mm256_extracti128_si256(i, 1));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(p), _mm_packs_epi16(w, w));
}

// Eight bytes sat8(v) = trunc(min(v + ½, 255)) for v ≥ 0.
SL_AVX2_INLINE void storeSat8(uint8_t* p, __m256 v) {
    const __m256i i = _mm256_cvttps_epi32(_mm256_min_ps(_mm256_add_ps(v, _mm256_set1_ps(0.5f)), _mm256_set1_ps(255.0f)));
    const __m128i w = _mm_packus_epi32(_mm256_castsi256_si128(i), _mm256_extracti128_si256(i, 1));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(p), _mm_packus_epi16(w, w));
}

// kernels::unwrapRow on 8 pixels of f = φ/2π: k = round(coarse·invP − f) and the consistency
// test; returns the unwrapped coordinate (f + k)·period and sets `ok` to the lanes that pass.
// The hardware rounding (halves to even) differs from roundNearest only at |d| = ½, which the
// test rejects either way.
SL_AVX2_INLINE __m256 unwrap8(__m256 f, __m256 coarse, __m256 invP, __m256 period, __m256 fk, __m256& ok) {
    const __m256 kr = _mm256_fmsub_ps(coarse, invP, f);
    const __m256 k = _mm256_round_ps(kr, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    const __m256 ad = _mm256_andnot_ps(_mm256_set1_ps(-0.0f), _mm256_sub_ps(kr, k));
    ok = _mm256_and_ps(_mm256_cmp_ps(ad, _mm256_set1_ps(0.25f), _CMP_LT_OQ),
                       _mm256_and_ps(_mm256_cmp_ps(k, _mm256_setzero_ps(), _CMP_GE_OQ),
                                     _mm256_cmp_ps(k, fk, _CMP_LE_OQ)));
    return _mm256_mul_ps(_mm256_add_ps(f, k), period);
}

// Four blocks of 8 lanes (32 pixels, block j = pixels 8j..8j+7) narrowed to 32 bytes in pixel
// order: two in-lane packs interleave the blocks' 4-lane halves, one dword permute restores
// the order (3 shuffles and a permute for 32 pixels instead of 3 shuffles per 8).
SL_AVX2_INLINE __m256i packOrder32(__m256i b) {
    return _mm256_permutevar8x32_epi32(b, _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7));
}
// 32 bytes: 255 where the float compare masks m[0..4) are set, else 0.
SL_AVX2_INLINE __m256i packMask32(const __m256* m) {
    const __m256i a = _mm256_packs_epi32(_mm256_castps_si256(m[0]), _mm256_castps_si256(m[1]));
    const __m256i b = _mm256_packs_epi32(_mm256_castps_si256(m[2]), _mm256_castps_si256(m[3]));
    return packOrder32(_mm256_packs_epi16(a, b));
}
// mask[0..32) &= the lanes of the four float compare masks ok[0..4), in place.
SL_AVX2_INLINE void andMask32(uint8_t* mask, const __m256* ok) {
    __m256i* p = reinterpret_cast<__m256i*>(mask);
    _mm256_storeu_si256(p, _mm256_and_si256(packMask32(ok), _mm256_loadu_si256(p)));
}
// 32 bytes sat8(v) = trunc(min(v + ½, 255)) of v[0..4), v ≥ 0.
SL_AVX2_INLINE __m256i packSat32(const __m256* v) {
    const __m256 half = _mm256_set1_ps(0.5f), top = _mm256_set1_ps(255.0f);
    __m256i i[4];
#pragma GCC unroll 4
    for (int j = 0; j < 4; ++j) i[j] = _mm256_cvttps_epi32(_mm256_min_ps(_mm256_add_ps(v[j], half), top));
    return packOrder32(_mm256_packus_epi16(_mm256_packus_epi32(i[0], i[1]), _mm256_packus_epi32(i[2], i[3])));
}

}  // namespace sl::avx2

#endif
