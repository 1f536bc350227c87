// The 16-lane (AVX-512) lane types and primitives of the width-generic kernels
// (simd_vec_math.inc and the kernels on top of it). Included inside a namespace within an
// SL_AVX512_BEGIN … SL_AVX512_END region, after avx512_math.h.
constexpr int kW = 16;
typedef float VF __attribute__((vector_size(64)));
typedef int32_t VI __attribute__((vector_size(64)));
// kW bytes widened to int32.
inline __attribute__((always_inline)) VI loadU8(const uchar* p) {
    return (VI)_mm512_cvtepu8_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
}
inline __attribute__((always_inline)) VF vsqrt(VF v) { return (VF)_mm512_sqrt_ps((__m512)v); }
// kW bytes: 255 where the lane is set, else 0.
inline __attribute__((always_inline)) void storeMaskBytes(uchar* p, VI m) {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(p), _mm512_cvtepi32_epi8((__m512i)m));
}
// kW bytes sat8(v) = trunc(min(v + ½, 255)), v ≥ 0.
inline __attribute__((always_inline)) void storeSatBytes(uchar* p, VF v) {
    _mm_storeu_si128(reinterpret_cast<__m128i*>(p), avx512::sat16((__m512)v));
}
// base[i] per lane.
inline __attribute__((always_inline)) VF gatherF(const float* base, VI i) {
    return (VF)_mm512_i32gather_ps((__m512i)i, base, 4);
}
