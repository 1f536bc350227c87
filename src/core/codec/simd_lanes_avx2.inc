// The 8-lane (AVX2 + FMA) lane types and primitives of the width-generic kernels
// (simd_vec_math.inc and the kernels on top of it). Included inside a namespace within a
// target("avx2,fma") region, after avx2_math.h.
constexpr int kW = 8;
typedef float VF __attribute__((vector_size(32)));
typedef int32_t VI __attribute__((vector_size(32)));
// kW bytes widened to int32.
inline __attribute__((always_inline)) VI loadU8(const uchar* p) {
    return (VI)_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p)));
}
inline __attribute__((always_inline)) VF vsqrt(VF v) { return (VF)_mm256_sqrt_ps((__m256)v); }
// kW bytes: 255 where the lane is set, else 0.
inline __attribute__((always_inline)) void storeMaskBytes(uchar* p, VI m) { avx2::storeMask8(p, (__m256)m); }
// kW bytes sat8(v) = trunc(min(v + ½, 255)), v ≥ 0.
inline __attribute__((always_inline)) void storeSatBytes(uchar* p, VF v) { avx2::storeSat8(p, (__m256)v); }
// base[i] per lane.
inline __attribute__((always_inline)) VF gatherF(const float* base, VI i) {
    return (VF)_mm256_i32gather_ps(base, (__m256i)i, 4);
}
