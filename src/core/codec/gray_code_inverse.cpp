#include "core/codec/gray_code_inverse.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "core/codec/avx2_math.h"
#include "core/codec/phase_kernels.h"
#include "core/error.h"
#include "core/util/simd_dispatch.h"

namespace sl {

int GrayCodeInverseEncoder::bitsFor(int length) {
    int b = 1;
    while ((1 << b) < length) ++b;
    return b;
}

cv::Mat GrayCodeInverseEncoder::axisPattern(int k, const CodecAxis& a) const {
    const int bits = bitsFor(a.length);
    const int plane = k / 2, bit = bits - 1 - plane;
    const bool inverse = k % 2 == 1;
    cv::Mat row(1, a.length, CV_8U);
    for (int c = 0; c < a.length; ++c) {
        const bool on = ((kernels::grayEncode(c) >> bit) & 1u) != 0;
        row.at<uchar>(0, c) = (on != inverse) ? 255 : 0;
    }
    return row;
}

namespace {

// Sub-pixel edges. Between neighbours a and b (along the axis' camera direction) whose codes
// differ by exactly one column, the plane that flips there is the one of the lowest set bit of
// gray(lo) ^ gray(lo + 1); the zero crossing of its (pattern − inverse) between a and b places
// the column boundary lo + ½ at a + t. Every pixel is then interpolated between the nearest
// change before it and the nearest change at or after it when both are such edges one column
// apart; otherwise it keeps its integer code. A "change" is any neighbour pair whose codes
// differ or that leaves the mask, so interpolation never crosses a break or a masked pixel.
//
// The work is split into element-wise passes over whole rows (vectorised, also for the
// vertical axis, where a "row" of edges lies between camera rows y and y + 1) and two short
// scans that carry the last/next change along the axis.

const float kNoEdge = std::numeric_limits<float>::quiet_NaN();

// Plane counts the decoder is built for: codes are 16-bit, so an axis has at most 2^16 columns.
#define SL_GRAY_PLANE_COUNTS(X) \
    X(1) X(2) X(3) X(4) X(5) X(6) X(7) X(8) X(9) X(10) X(11) X(12) X(13) X(14) X(15) X(16)
constexpr int kMaxPlanes = 16;

// Edge records of n neighbour pairs A[i] | B[i]: DA / DB are the planes' contrasts
// |pattern − inverse| of A and B; A's position along the axis is base + step·i. Codes lo and
// lo + 1 differ in exactly one Gray bit, the lowest set bit of lo + 1, so that plane is the one
// that flips between A and B: its (pattern − inverse) changes sign there, and with contrasts a, b
// on either side the zero crossing lies at A + a / (a + b) (½ when both are 0).
// pos = A + t, val = lo + ½ for a unit step inside the mask and NaN otherwise (NaN fails every
// comparison of interpolate()), change = the codes differ or the pair leaves the mask.
//
// Two element-wise passes per block of pairs: the first picks a and b of the flipping plane by
// or-ing every plane's contrast under a mask made from its bit (16-bit lanes, all planes in
// registers, which vectorises where indexing the plane per pixel would not); the second
// computes the records in float.
template <int B>
SL_SIMD_INLINE void flipContrast(const uint16_t* __restrict ca, const uint16_t* __restrict cb,
                                 const uchar* const* DA, const uchar* const* DB, int n, uchar* __restrict aOut,
                                 uchar* __restrict bOut) {
    const uchar *__restrict da[B], *__restrict db[B];
    for (int p = 0; p < B; ++p) da[p] = DA[p], db[p] = DB[p];
#pragma GCC ivdep
    for (int i = 0; i < n; ++i) {
        const uint16_t l = ca[i] < cb[i] ? ca[i] : cb[i], h = static_cast<uint16_t>(l + 1);
        const uint16_t bit = static_cast<uint16_t>(h & static_cast<uint16_t>(-h));
        uint16_t a = 0, b = 0;
#pragma GCC unroll 16
        for (int p = 0; p < B; ++p) {
            const uint16_t sel = static_cast<uint16_t>(-((bit >> (B - 1 - p)) & 1));  // bit is one-hot
            a = static_cast<uint16_t>(a | (da[p][i] & sel));
            b = static_cast<uint16_t>(b | (db[p][i] & sel));
        }
        aOut[i] = static_cast<uchar>(a), bOut[i] = static_cast<uchar>(b);
    }
}

SL_SIMD_INLINE void edgeRecords(const uint16_t* __restrict ca, const uint16_t* __restrict cb,
                                const uchar* __restrict ma, const uchar* __restrict mb,
                                const uchar* __restrict as, const uchar* __restrict bs, int n, float base,
                                float step, float* __restrict pos, float* __restrict val,
                                uchar* __restrict change) {
    for (int i = 0; i < n; ++i) {
        const uint16_t c0 = ca[i], c1 = cb[i];
        const uint16_t l = c0 < c1 ? c0 : c1;
        const int d = static_cast<int>(c1) - static_cast<int>(c0);
        const bool both = (ma[i] != 0) & (mb[i] != 0);
        const float f0 = static_cast<float>(as[i]), sum = f0 + static_cast<float>(bs[i]);
        pos[i] = base + step * static_cast<float>(i) + (sum > 0.f ? f0 / (sum > 0.f ? sum : 1.f) : 0.5f);
        const bool isEdge = ((d == 1) | (d == -1)) & both;
        val[i] = isEdge ? static_cast<float>(l) + 0.5f : kNoEdge;
        change[i] = (d != 0) | !both;
    }
}

template <int B>
SL_SIMD_INLINE void edgePairsFixed(const uint16_t* ca, const uint16_t* cb, const uchar* ma, const uchar* mb,
                                   const uchar* const* DA, const uchar* const* DB, int n, float base, float step,
                                   float* pos, float* val, uchar* change) {
    constexpr int kBlock = 512;
    uchar as[kBlock], bs[kBlock];
    for (int i0 = 0; i0 < n; i0 += kBlock) {
        const int m = std::min(kBlock, n - i0);
        const uchar* da[B];
        const uchar* db[B];
        for (int p = 0; p < B; ++p) da[p] = DA[p] + i0, db[p] = DB[p] + i0;
        flipContrast<B>(ca + i0, cb + i0, da, db, m, as, bs);
        edgeRecords(ca + i0, cb + i0, ma + i0, mb + i0, as, bs, m, base + step * static_cast<float>(i0), step,
                    pos + i0, val + i0, change + i0);
    }
}

SL_SIMD_INLINE void edgePairsBody(const uint16_t* ca, const uint16_t* cb, const uchar* ma, const uchar* mb,
                                  const uchar* const* DA, const uchar* const* DB, int bits, int n, float base,
                                  float step, float* pos, float* val, uchar* change) {
    switch (bits) {
#define SL_CASE(B) \
    case B: return edgePairsFixed<B>(ca, cb, ma, mb, DA, DB, n, base, step, pos, val, change);
        SL_GRAY_PLANE_COUNTS(SL_CASE)
#undef SL_CASE
        default: return;  // rejected by decodeAxis
    }
}
#if defined(SL_HAVE_AVX2_KERNELS)
// edgePairs in AVX2, 32 pairs per step: the flipping plane's contrasts a, b are picked on byte
// lanes (the one-hot bit of lo + 1 split into its low and high bytes once; then each plane costs
// one byte compare, an and and an or), and the records are made from them in registers.
//
// Records, 16 pairs at a time in 16-bit lanes: the code difference, the edge test and the change
// flag are integer operations; the floats (lo + ½, a, a + b) are made by placing the 16-bit value
// in the low mantissa bits of 2^23 (one in-lane unpack and one exact subtraction per 8 values), so
// the 8-value vectors hold pairs 0-3 | 8-11 and 4-7 | 12-15 of the 16, and one 128-bit permute
// per vector restores the order at the store. pos and val are the same floats as edgeRecords'.
__attribute__((target("avx2,fma"), always_inline)) inline __m256 u16LowToFloat(__m256i v, __m256i top, __m256 bias,
                                                                               bool high) {
    const __m256i w = high ? _mm256_unpackhi_epi16(v, top) : _mm256_unpacklo_epi16(v, top);
    return _mm256_sub_ps(_mm256_castsi256_ps(w), bias);
}
// 128-bit half h (0 or 1) of v; the extract needs an immediate, which a loop index is only once
// the loop is unrolled.
__attribute__((target("avx2,fma"), always_inline)) inline __m128i half128(__m256i v, int h) {
    return h == 0 ? _mm256_castsi256_si128(v) : _mm256_extracti128_si256(v, 1);
}
__attribute__((target("avx2,fma"), always_inline)) inline void storeUnpacked16(float* p, __m256 lo, __m256 hi) {
    _mm256_storeu_ps(p, _mm256_permute2f128_ps(lo, hi, 0x20));
    _mm256_storeu_ps(p + 8, _mm256_permute2f128_ps(lo, hi, 0x31));
}

template <int B>
__attribute__((target("avx2,fma"))) void edgePairsAvx2Fixed(const uint16_t* ca, const uint16_t* cb, const uchar* ma,
                                                             const uchar* mb, const uchar* const* da,
                                                             const uchar* const* db, int n, float base, float step,
                                                             float* pos, float* val, uchar* change) {
    static_assert(B <= 16, "16-bit codes");
    const __m256i one = _mm256_set1_epi16(1), lowByte = _mm256_set1_epi16(0xff), zero = _mm256_setzero_si256();
    const __m256i top = _mm256_set1_epi16(0x4B00), ones8 = _mm256_set1_epi8(1);
    const __m256 two23 = _mm256_set1_ps(8388608.0f), two23half = _mm256_set1_ps(8388608.0f - 0.5f);
    const __m256 half = _mm256_set1_ps(0.5f), unit = _mm256_set1_ps(1.0f), nan = _mm256_set1_ps(kNoEdge);
    const __m256 stepv = _mm256_set1_ps(step);
    // Pair offsets within 16 in the unpacked order.
    const __m256 offLo = _mm256_setr_ps(0, 1, 2, 3, 8, 9, 10, 11), offHi = _mm256_setr_ps(4, 5, 6, 7, 12, 13, 14, 15);
    int i = 0;
    for (; i + 32 <= n; i += 32) {
        __m256i a[2], b[2], bit[2];
        for (int h = 0; h < 2; ++h) {
            a[h] = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ca + i + 16 * h));
            b[h] = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(cb + i + 16 * h));
            const __m256i up = _mm256_add_epi16(_mm256_min_epu16(a[h], b[h]), one);
            bit[h] = _mm256_and_si256(up, _mm256_sub_epi16(zero, up));
        }
        // Bytes in pixel order (the in-lane pack interleaves the halves; the 64-bit permute
        // restores the order).
        const __m256i lo = _mm256_permute4x64_epi64(
            _mm256_packus_epi16(_mm256_and_si256(bit[0], lowByte), _mm256_and_si256(bit[1], lowByte)), 0xD8);
        const __m256i hi = _mm256_permute4x64_epi64(
            _mm256_packus_epi16(_mm256_srli_epi16(bit[0], 8), _mm256_srli_epi16(bit[1], 8)), 0xD8);
        __m256i ra = zero, rb = zero;
#pragma GCC unroll 16
        for (int p = 0; p < B; ++p) {
            const int q = B - 1 - p;  // plane p flips with bit q of the code
            const __m256i sel = _mm256_cmpeq_epi8(q < 8 ? lo : hi, _mm256_set1_epi8(static_cast<char>(1 << (q & 7))));
            ra = _mm256_or_si256(ra, _mm256_and_si256(sel, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(da[p] + i))));
            rb = _mm256_or_si256(rb, _mm256_and_si256(sel, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(db[p] + i))));
        }
        // Either side outside the mask, as bytes (32 pairs) and as 16-bit lanes.
        const __m256i out8 = _mm256_or_si256(
            _mm256_cmpeq_epi8(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(ma + i)), zero),
            _mm256_cmpeq_epi8(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(mb + i)), zero));
        __m256i differ[2];
        for (int h = 0; h < 2; ++h) {
            const __m256i d = _mm256_sub_epi16(b[h], a[h]);
            differ[h] = _mm256_cmpeq_epi16(d, zero);  // inverted below
            const __m256i out16 = _mm256_cvtepi8_epi16(half128(out8, h));
            const __m256i edge = _mm256_andnot_si256(out16, _mm256_cmpeq_epi16(_mm256_abs_epi16(d), one));
            const __m256i l = _mm256_min_epu16(a[h], b[h]);
            // val = lo + ½ on edges, NaN elsewhere.
            const __m256 vl = _mm256_blendv_ps(nan, u16LowToFloat(l, top, two23half, false),
                                               _mm256_castsi256_ps(_mm256_unpacklo_epi16(edge, edge)));
            const __m256 vh = _mm256_blendv_ps(nan, u16LowToFloat(l, top, two23half, true),
                                               _mm256_castsi256_ps(_mm256_unpackhi_epi16(edge, edge)));
            storeUnpacked16(val + i + 16 * h, vl, vh);
            // pos = base + step·index + (a + b > 0 ? a / (a + b) : ½).
            const __m256i a16 = _mm256_cvtepu8_epi16(half128(ra, h));
            const __m256i s16 = _mm256_add_epi16(a16, _mm256_cvtepu8_epi16(half128(rb, h)));
            const float at = base + step * static_cast<float>(i + 16 * h);
            __m256 pv[2];
            for (int k = 0; k < 2; ++k) {
                const __m256 f0 = u16LowToFloat(a16, top, two23, k == 1);
                const __m256 sum = u16LowToFloat(s16, top, two23, k == 1);
                const __m256 t = _mm256_blendv_ps(half, _mm256_div_ps(f0, _mm256_max_ps(sum, unit)),
                                                  _mm256_cmp_ps(sum, _mm256_setzero_ps(), _CMP_GT_OQ));
                const __m256 x = _mm256_fmadd_ps(stepv, k == 0 ? offLo : offHi, _mm256_set1_ps(at));
                pv[k] = _mm256_add_ps(x, t);
            }
            storeUnpacked16(pos + i + 16 * h, pv[0], pv[1]);
        }
        // change = codes differ or either side outside the mask: 1 / 0 bytes in pair order.
        const __m256i same8 = _mm256_permute4x64_epi64(_mm256_packs_epi16(differ[0], differ[1]), 0xD8);
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(change + i),
                            _mm256_and_si256(_mm256_or_si256(_mm256_andnot_si256(same8, ones8), out8), ones8));
    }
    if (i < n) {
        const uchar *ta[B], *tb[B];
        for (int p = 0; p < B; ++p) ta[p] = da[p] + i, tb[p] = db[p] + i;
        edgePairsFixed<B>(ca + i, cb + i, ma + i, mb + i, ta, tb, n - i, base + step * static_cast<float>(i), step,
                          pos + i, val + i, change + i);
    }
}
__attribute__((target("avx2,fma"))) void edgePairsAvx2(const uint16_t* ca, const uint16_t* cb, const uchar* ma,
                                                       const uchar* mb, const uchar* const* DA, const uchar* const* DB,
                                                       int bits, int n, float base, float step, float* pos, float* val,
                                                       uchar* change) {
    switch (bits) {
#define SL_CASE(B) \
    case B: return edgePairsAvx2Fixed<B>(ca, cb, ma, mb, DA, DB, n, base, step, pos, val, change);
        SL_GRAY_PLANE_COUNTS(SL_CASE)
#undef SL_CASE
        default: return;  // rejected by decodeAxis
    }
}
#endif
SL_SIMD_DISPATCH_HAND_AVX2(void, edgePairs,
                           (const uint16_t* ca, const uint16_t* cb, const uchar* ma, const uchar* mb,
                            const uchar* const* DA, const uchar* const* DB, int bits, int n, float base, float step,
                            float* pos, float* val, uchar* change),
                           (ca, cb, ma, mb, DA, DB, bits, n, base, step, pos, val, change))

// Value of a pixel at axis position x between edge records (lp, lv) before and (rp, rv) at or
// after it: interpolated when both are edges one column apart, else the integer code.
SL_SIMD_INLINE float interpolate(float x, float code, bool ok, float lp, float lv, float rp, float rv) {
    const float dv = rv - lv;
    const bool use = ok & ((dv == 1.f) | (dv == -1.f)) & (rp > lp);
    return use ? lv + (x - lp) * dv / (rp - lp) : code;
}

// One pixel by searching for its nearest changes (the ends of a row in the fast path below).
inline void interpolateEnd(const uint16_t* code, const uchar* mask, const float* pos, const float* val,
                           const uchar* change, int n, int x, float* out) {
    int li = n - 1, ri = n - 1;
    for (int j = x - 1; j >= 0; --j)
        if (change[j]) { li = j; break; }
    for (int j = x; j < n; ++j)
        if (change[j]) { ri = j; break; }
    out[x] = interpolate(static_cast<float>(x), static_cast<float>(code[x]), mask[x] != 0, pos[li], val[li], pos[ri],
                         val[ri]);
}

// Fast path of interpolateLine: runs of one code are short wherever a projector column covers
// only a few camera pixels, so the nearest change on each side lies within R pairs; the records
// are then picked from shifted contiguous loads (no gathers, no scan). Valid when every window
// of R pairs holds a change (shortRuns<R>). cm: scratch of n ints.
template <int R>
SL_SIMD_INLINE bool shortRuns(const uchar* __restrict change, int n) {
    int gaps = 0;
    for (int j = 0; j + R <= n - 1; ++j) {
        uchar any = 0;
#pragma GCC unroll 8
        for (int k = 0; k < R; ++k) any = static_cast<uchar>(any | change[j + k]);
        gaps += any == 0 ? 1 : 0;
    }
    return gaps == 0;
}
template <int R>
SL_SIMD_INLINE void interpolateShort(const uint16_t* __restrict code, const uchar* __restrict mask,
                                     const float* __restrict pos, const float* __restrict val,
                                     const uchar* __restrict change, int n, int* __restrict cm,
                                     float* __restrict out) {
    // Change flags as 32-bit masks, the lane width of the selects.
    for (int j = 0; j < n; ++j) cm[j] = -static_cast<int>(change[j] != 0);
    for (int x = R; x < n - R; ++x) {
        float lp = 0.f, lv = 0.f, rp = 0.f, rv = 0.f;
#pragma GCC unroll 8
        for (int k = R; k >= 1; --k) {
            const bool c = cm[x - k] != 0;
            lp = c ? pos[x - k] : lp;
            lv = c ? val[x - k] : lv;
        }
#pragma GCC unroll 8
        for (int k = R - 1; k >= 0; --k) {
            const bool c = cm[x + k] != 0;
            rp = c ? pos[x + k] : rp;
            rv = c ? val[x + k] : rv;
        }
        out[x] = interpolate(static_cast<float>(x), static_cast<float>(code[x]), mask[x] != 0, lp, lv, rp, rv);
    }
    // The row's ends through the scans' rule, pixel by pixel.
    for (int x = 0; x < R; ++x) {
        interpolateEnd(code, mask, pos, val, change, n, x, out);
        interpolateEnd(code, mask, pos, val, change, n, n - 1 - x, out);
    }
}

// One line of pixels with its edge records (pair i between pixels i and i + 1; pair n − 1 is a
// sentinel: no edge, no change). last/next: scratch. Rows whose runs all fit 2 or 4 pairs take
// the fast path; the others the two scans below.
SL_SIMD_INLINE void interpolateLineBody(const uint16_t* __restrict code, const uchar* __restrict mask,
                                        const float* __restrict pos, const float* __restrict val,
                                        const uchar* __restrict change, int n, int* __restrict last,
                                        int* __restrict next, float* __restrict out) {
    if (n > 9) {
        if (shortRuns<2>(change, n)) return interpolateShort<2>(code, mask, pos, val, change, n, last, out);
        if (shortRuns<4>(change, n)) return interpolateShort<4>(code, mask, pos, val, change, n, last, out);
    }
    // Selects by mask arithmetic: a data-dependent branch here would mispredict at every edge.
    int l = n - 1;
    for (int x = 0; x < n; ++x) {
        last[x] = l;
        const int c = -static_cast<int>(change[x] != 0);
        l = (x & c) | (l & ~c);
    }
    int r = n - 1;
    for (int x = n - 1; x >= 0; --x) {
        const int c = -static_cast<int>(change[x] != 0);
        r = (x & c) | (r & ~c);
        next[x] = r;
    }
    for (int x = 0; x < n; ++x) {
        const int li = last[x], ri = next[x];
        out[x] = interpolate(static_cast<float>(x), static_cast<float>(code[x]), mask[x] != 0, pos[li], val[li],
                             pos[ri], val[ri]);
    }
}
SL_SIMD_DISPATCH(void, interpolateLine,
                 (const uint16_t* code, const uchar* mask, const float* pos, const float* val, const uchar* change,
                  int n, int* last, int* next, float* out),
                 (code, mask, pos, val, change, n, last, next, out))

// Vertical axis, element-wise across a row: (p, v) take the record where the pair changes.
SL_SIMD_INLINE void carryRowBody(const uchar* __restrict change, const float* __restrict pos,
                                 const float* __restrict val, int n, float* __restrict p, float* __restrict v) {
    for (int i = 0; i < n; ++i) {
        const bool c = change[i] != 0;
        p[i] = c ? pos[i] : p[i];
        v[i] = c ? val[i] : v[i];
    }
}
SL_SIMD_DISPATCH(void, carryRow, (const uchar* change, const float* pos, const float* val, int n, float* p, float* v),
                 (change, pos, val, n, p, v))

SL_SIMD_INLINE void interpolateRowBody(const uint16_t* __restrict code, const uchar* __restrict mask, float y,
                                       const float* __restrict lp, const float* __restrict lv,
                                       const float* __restrict rp, const float* __restrict rv, int n,
                                       float* __restrict out) {
    for (int i = 0; i < n; ++i)
        out[i] = interpolate(y, static_cast<float>(code[i]), mask[i] != 0, lp[i], lv[i], rp[i], rv[i]);
}
SL_SIMD_DISPATCH(void, interpolateRow,
                 (const uint16_t* code, const uchar* mask, float y, const float* lp, const float* lv, const float* rp,
                  const float* rv, int n, float* out),
                 (code, mask, y, lp, lv, rp, rv, n, out))

// All bit planes of one row in one pass (code, contrast counters in registers): bit = pattern
// > inverse, Gray → binary, shading = the largest |pattern − inverse|, mask: at most one plane
// below `threshold` (the one whose edge crosses the pixel) and code < length. kContrast: also
// writes every plane's |pattern − inverse| (the edge pass reads them).
template <int B, bool kContrast>
SL_SIMD_INLINE void bitPlanesFixed(const uchar* const* f, int n, int threshold, int length, uint16_t* __restrict code,
                                   uchar* __restrict mask, uchar* __restrict shading, uchar* const* contrastOut) {
    const uchar* __restrict r[2 * B];
    uchar* __restrict con[B];
    for (int k = 0; k < 2 * B; ++k) r[k] = f[k];
    for (int p = 0; p < B; ++p) con[p] = kContrast ? contrastOut[p] : nullptr;
    // 8-bit lanes for the contrast tests and 16-bit lanes for the code: 32 to 64 pixels per
    // vector instruction.
    const uchar thr = static_cast<uchar>(threshold);
    // No output overlaps an input (too many pointers for the vectoriser's run-time checks).
#pragma GCC ivdep
    for (int i = 0; i < n; ++i) {
        uint16_t c = 0;
        uchar weak = 0, strong = 0;
#pragma GCC unroll 16
        for (int p = 0; p < B; ++p) {
            const uchar a = r[2 * p][i], b = r[2 * p + 1][i];
            const uchar hi = a > b ? a : b, lo = a > b ? b : a;
            const uchar d = static_cast<uchar>(hi - lo);
            if (kContrast) con[p][i] = d;
            c = static_cast<uint16_t>((c << 1) | (a > b ? 1 : 0));
            weak = static_cast<uchar>(weak + (d < thr ? 1 : 0));
            strong = d > strong ? d : strong;
        }
        c = static_cast<uint16_t>(c ^ (c >> 1));
        c = static_cast<uint16_t>(c ^ (c >> 2));
        c = static_cast<uint16_t>(c ^ (c >> 4));
        c = static_cast<uint16_t>(c ^ (c >> 8));
        code[i] = c;
        shading[i] = strong;
        mask[i] = ((weak <= 1) & (strong >= thr) & (static_cast<int>(c) < length)) ? 255 : 0;
    }
}

SL_SIMD_INLINE void bitPlanesRowBody(const uchar* const* f, int bits, int n, int threshold, int length, uint16_t* code,
                                     uchar* mask, uchar* shading, uchar* const* contrast) {
    switch (bits) {
#define SL_CASE(B)                                                                              \
    case B:                                                                                     \
        return contrast ? bitPlanesFixed<B, true>(f, n, threshold, length, code, mask, shading, contrast) \
                        : bitPlanesFixed<B, false>(f, n, threshold, length, code, mask, shading, contrast);
        SL_GRAY_PLANE_COUNTS(SL_CASE)
#undef SL_CASE
        default: return;  // rejected by decodeAxis
    }
}
SL_SIMD_DISPATCH(void, bitPlanesRow,
                 (const uchar* const* f, int bits, int n, int threshold, int length, uint16_t* code, uchar* mask,
                  uchar* shading, uchar* const* contrast),
                 (f, bits, n, threshold, length, code, mask, shading, contrast))

// Every plane's |pattern − inverse| of one row (the vertical edge pass).
SL_SIMD_INLINE void contrastRowBody(const uchar* const* f, int bits, int n, uchar* const* contrast) {
    for (int p = 0; p < bits; ++p) {
        const uchar *__restrict a = f[2 * p], *__restrict b = f[2 * p + 1];
        uchar* __restrict d = contrast[p];
        for (int i = 0; i < n; ++i) d[i] = static_cast<uchar>(a[i] > b[i] ? a[i] - b[i] : b[i] - a[i]);
    }
}
SL_SIMD_DISPATCH(void, contrastRow, (const uchar* const* f, int bits, int n, uchar* const* contrast),
                 (f, bits, n, contrast))

// The first `bits` planes decoded as the Gray code of an axis of `length` columns (a coarser
// code when the finest planes are dropped: the top planes of gray(c) are gray(c >> k)).
AxisMaps decodePlanes(const cv::Mat* frames, int bits, int length, bool vertical) {
    constexpr int kMinContrast = GrayCodeInverseDecoder::kMinContrast;
    const cv::Size size = frames[0].size();
    const int w = size.width, h = size.height;
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    cv::Mat codes(size, CV_16U);
    // Bits, Gray decoding, contrast and mask of one camera row (with every plane's contrast
    // when `contrast` is given).
    auto decodeRow = [&](int y, std::vector<const uchar*>& rows, uchar* const* contrast) {
        for (int k = 0; k < 2 * bits; ++k) rows[k] = frames[k].ptr<uchar>(y);
        bitPlanesRow(rows.data(), bits, w, kMinContrast, length, codes.ptr<uint16_t>(y), out.mask.ptr<uchar>(y),
                     out.shading.ptr<uchar>(y), contrast);
    };
    // Contrast rows of `bits` planes: n + 1 bytes each (the horizontal pass reads pixel i + 1).
    auto contrastRows = [&](std::vector<uchar>& buf, std::vector<uchar*>& rowPtr) {
        buf.assign(static_cast<size_t>(bits) * (w + 1), 0);
        rowPtr.resize(bits);
        for (int p = 0; p < bits; ++p) rowPtr[p] = buf.data() + static_cast<size_t>(p) * (w + 1);
    };
    if (!vertical) {
        // Everything per camera row while its frames are in cache.
        kernels::forRows(h, [&](int r0, int r1) {
            // Pair x is (x, x + 1), x < w − 1; entry w − 1 is a sentinel (no edge, no change)
            // that stands for "no change before this pixel".
            std::vector<uint8_t> change(w, 0);
            std::vector<const uchar*> rows(2 * bits);
            std::vector<float> pos(w, 0.f), val(w, kNoEdge);
            std::vector<int> last(w), next(w);
            std::vector<uchar> conBuf;
            std::vector<uchar*> con;
            contrastRows(conBuf, con);
            std::vector<const uchar*> DA(con.begin(), con.end()), DB(bits);
            for (int p = 0; p < bits; ++p) DB[p] = DA[p] + 1;
            for (int y = r0; y < r1; ++y) {
                decodeRow(y, rows, con.data());
                const uint16_t* code = codes.ptr<uint16_t>(y);
                const uchar* m = out.mask.ptr<uchar>(y);
                edgePairs(code, code + 1, m, m + 1, DA.data(), DB.data(), bits, w - 1, 0.f, 1.f, pos.data(),
                          val.data(), change.data());
                interpolateLine(code, m, pos.data(), val.data(), change.data(), w, last.data(), next.data(),
                                out.coord.ptr<float>(y));
            }
        });
        return out;
    }
    // Vertical axis: edges between camera rows y and y + 1, vectorised across the row.
    kernels::forRows(h, [&](int r0, int r1) {
        std::vector<const uchar*> rows(2 * bits);
        for (int y = r0; y < r1; ++y) decodeRow(y, rows, nullptr);
    });
    if (h < 2) {
        codes.convertTo(out.coord, CV_32F);
        return out;
    }
    // Edge records between rows y and y + 1 (row h − 1: sentinel, no edge, no change).
    cv::Mat pos(h, w, CV_32F, cv::Scalar(0)), val(h, w, CV_32F, cv::Scalar(kNoEdge)), change(h, w, CV_8U, cv::Scalar(0));
    kernels::forRows(h - 1, [&](int r0, int r1) {
        // Contrasts of rows y (A) and y + 1 (B), the latter kept for the next pair.
        std::vector<uchar> bufA, bufB;
        std::vector<uchar*> conA, conB;
        contrastRows(bufA, conA);
        contrastRows(bufB, conB);
        std::vector<const uchar*> rows(2 * bits);
        auto contrastOf = [&](int y, std::vector<uchar*>& con) {
            for (int k = 0; k < 2 * bits; ++k) rows[k] = frames[k].ptr<uchar>(y);
            contrastRow(rows.data(), bits, w, con.data());
        };
        std::vector<const uchar*> DA(bits), DB(bits);
        contrastOf(r0, conA);
        for (int y = r0; y < r1; ++y) {
            contrastOf(y + 1, conB);
            std::copy(conA.begin(), conA.end(), DA.begin());
            std::copy(conB.begin(), conB.end(), DB.begin());
            edgePairs(codes.ptr<uint16_t>(y), codes.ptr<uint16_t>(y + 1), out.mask.ptr<uchar>(y),
                      out.mask.ptr<uchar>(y + 1), DA.data(), DB.data(), bits, w, static_cast<float>(y), 0.f,
                      pos.ptr<float>(y), val.ptr<float>(y), change.ptr<uchar>(y));
            std::swap(conA, conB);
        }
    });
    // The scans run down and up the columns, element-wise across a stripe of columns: the
    // last change above each pixel is recorded going down, the next one is carried going up.
    cv::Mat lastPos(h, w, CV_32F), lastVal(h, w, CV_32F);
    cv::parallel_for_(cv::Range(0, (w + 255) / 256), [&](const cv::Range& r) {
        const int x0 = r.start * 256, x1 = std::min(w, r.end * 256), m = x1 - x0;
        std::vector<float> lp(m, 0.f), lv(m, kNoEdge), rp(m, 0.f), rv(m, kNoEdge);
        for (int y = 0; y < h; ++y) {
            if (y > 0) carryRow(change.ptr<uchar>(y - 1) + x0, pos.ptr<float>(y - 1) + x0,
                                val.ptr<float>(y - 1) + x0, m, lp.data(), lv.data());
            std::copy(lp.begin(), lp.end(), lastPos.ptr<float>(y) + x0);
            std::copy(lv.begin(), lv.end(), lastVal.ptr<float>(y) + x0);
        }
        for (int y = h - 1; y >= 0; --y) {
            carryRow(change.ptr<uchar>(y) + x0, pos.ptr<float>(y) + x0, val.ptr<float>(y) + x0, m, rp.data(),
                     rv.data());
            interpolateRow(codes.ptr<uint16_t>(y) + x0, out.mask.ptr<uchar>(y) + x0, static_cast<float>(y),
                           lastPos.ptr<float>(y) + x0, lastVal.ptr<float>(y) + x0, rp.data(), rv.data(), m,
                           out.coord.ptr<float>(y) + x0);
        }
    });
    return out;
}

// The share of lit pixels (some plane at twice the contrast threshold) on which a plane's
// contrast is below the threshold, per plane, from every 4th pixel of 16 rows.
std::vector<double> lowContrastShare(const cv::Mat* frames, int bits) {
    constexpr int kMin = GrayCodeInverseDecoder::kMinContrast;
    const int w = frames[0].cols, h = frames[0].rows;
    std::vector<long> low(bits, 0);
    long lit = 0;
    std::vector<int> c(bits);
    std::vector<const uchar*> row(2 * bits);
    const int every = std::max(1, h / 16);
    for (int y = every / 2; y < h; y += every) {
        for (int k = 0; k < 2 * bits; ++k) row[k] = frames[k].ptr<uchar>(y);
        for (int x = 0; x < w; x += 4) {
            int mx = 0;
            for (int p = 0; p < bits; ++p) {
                c[p] = std::abs(int(row[2 * p][x]) - int(row[2 * p + 1][x]));
                mx = std::max(mx, c[p]);
            }
            if (mx < 2 * kMin) continue;
            ++lit;
            for (int p = 0; p < bits; ++p) low[p] += c[p] < kMin;
        }
    }
    std::vector<double> share(bits, 0.0);
    if (lit >= 200)
        for (int p = 0; p < bits; ++p) share[p] = double(low[p]) / lit;
    return share;
}

}  // namespace

AxisMaps GrayCodeInverseDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const int bits = GrayCodeInverseEncoder::bitsFor(a.length);
    if (bits > kMaxPlanes)
        throw CodecError("GrayCodeInverse: an axis of " + std::to_string(a.length) + " px needs " +
                         std::to_string(bits) + " planes, at most " + std::to_string(kMaxPlanes) + " are supported");
    // Planes finer than the optics resolve. A plane of period 2^(p+1) columns keeps its
    // contrast only where the camera and projector blur is well below that period; once the
    // finest planes are below the contrast threshold on most lit pixels, every pixel would have
    // two or more low-contrast planes and be masked. Those planes are dropped instead (while more
    // than half the lit pixels see them below threshold): the remaining top planes are the Gray
    // code of c >> k, decoded with the same sub-pixel edges, and u = (u' + ½)·2^k − ½.
    const std::vector<double> low = lowContrastShare(frames, bits);
    int k = 0;
    while (k < bits - 1 && low[bits - 1 - k] > 0.5) ++k;
    if (k == 0) return decodePlanes(frames, bits, a.length, a.vertical);
    const int length = (a.length + (1 << k) - 1) >> k;
    AxisMaps out = decodePlanes(frames, bits - k, length, a.vertical);
    const float scale = static_cast<float>(1 << k), edge = a.length - 0.5f;
    for (int y = 0; y < out.coord.rows; ++y) {
        float* u = out.coord.ptr<float>(y);
        uchar* m = out.mask.ptr<uchar>(y);
        for (int x = 0; x < out.coord.cols; ++x) {
            u[x] = (u[x] + 0.5f) * scale - 0.5f;
            m[x] = u[x] < edge ? m[x] : 0;
        }
    }
    return out;
}

SL_REGISTER_CODEC("GrayCodeInverse", "Gray code, all bit planes with inverses, sub-pixel edges", 3,
                  false, GrayCodeInverseEncoder, GrayCodeInverseDecoder);

}  // namespace sl
