// AVX-512 helpers for the hand-written row kernels (16 pixels per vector), the counterparts of
// avx2_math.h. Each is compiled for that target only and always inlined, so it may only be
// called from a function that is itself compiled for it (SL_AVX512_TARGET, or inside an
// SL_AVX512_BEGIN … SL_AVX512_END region) and is reached through a run-time check
// (simd::activeLevel() >= 2).
#pragma once

#include "core/codec/avx2_math.h"
#include "core/util/simd_dispatch.h"

#if defined(SL_HAVE_AVX2_KERNELS)

#define SL_AVX512_INLINE __attribute__((target(SL_AVX512_TARGET), always_inline)) inline
#define SL_AVX512_PRAGMA_(x) _Pragma(#x)
#define SL_AVX512_PRAGMA(x) SL_AVX512_PRAGMA_(x)
// A region of AVX-512 code: every function defined between SL_AVX512_BEGIN and SL_AVX512_END is
// compiled for that target, with floating-point contraction. GCC 12's <avx512fintrin.h> seeds
// its unmasked forms with a self-initialised "undefined" vector, which -Wmaybe-uninitialized
// reports wherever they are inlined; the region silences that one warning.
#define SL_AVX512_BEGIN                                                                             \
    _Pragma("GCC push_options") SL_AVX512_PRAGMA(GCC target(SL_AVX512_TARGET))                      \
    _Pragma("GCC optimize(\"fp-contract=fast\")") _Pragma("GCC diagnostic push")                  \
    _Pragma("GCC diagnostic ignored \"-Wmaybe-uninitialized\"")
#define SL_AVX512_END _Pragma("GCC diagnostic pop") _Pragma("GCC pop_options")

namespace sl::avx512 {

// kernels::unwrapRow on 16 pixels of f = φ/2π: k = round(coarse·invP − f) and the consistency
// test; returns the unwrapped coordinate (f + k)·period and sets `ok` to the lanes that pass
// (the rounding as in avx2::unwrap8).
SL_AVX512_INLINE __m512 unwrap16(__m512 f, __m512 coarse, __m512 invP, __m512 period, __m512 fk, __mmask16& ok) {
    const __m512 kr = _mm512_fmsub_ps(coarse, invP, f);
    const __m512 k = _mm512_roundscale_ps(kr, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    const __m512 ad = _mm512_abs_ps(_mm512_sub_ps(kr, k));
    ok = _mm512_cmp_ps_mask(ad, _mm512_set1_ps(0.25f), _CMP_LT_OQ) &
         _mm512_cmp_ps_mask(k, _mm512_setzero_ps(), _CMP_GE_OQ) & _mm512_cmp_ps_mask(k, fk, _CMP_LE_OQ);
    return _mm512_mul_ps(_mm512_add_ps(f, k), period);
}

// mask[0..16) &= the lanes of ok, in place.
SL_AVX512_INLINE void andMask16(uint8_t* mask, __mmask16 ok) {
    __m128i* p = reinterpret_cast<__m128i*>(mask);
    _mm_storeu_si128(p, _mm_maskz_mov_epi8(ok, _mm_loadu_si128(p)));
}

// 16 bytes sat8(v) = trunc(min(v + ½, 255)) for v ≥ 0.
SL_AVX512_INLINE __m128i sat16(__m512 v) {
    const __m512 c = _mm512_min_ps(_mm512_add_ps(v, _mm512_set1_ps(0.5f)), _mm512_set1_ps(255.0f));
    return _mm512_cvtepi32_epi8(_mm512_cvttps_epi32(c));
}

}  // namespace sl::avx512

#endif
