// Row kernels of phase_kernels.h. Inner loops are simple element-wise loops over raw pointers
// so that -O3 vectorises them; every kernel is also compiled for AVX2 + FMA and picked at load
// time (util/simd_dispatch.h), which keeps the baseline build portable.
#include "core/codec/phase_kernels.h"
#include "core/codec/avx2_math.h"
#include "core/codec/avx512_math.h"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/core/utility.hpp>

#include "core/error.h"
#include "core/util/shared_cache.h"
#include "core/util/simd_dispatch.h"


namespace sl::kernels {

StepWeights StepWeights::uniform(int n, double phi0, int sign) {
    std::vector<double> d(n);
    for (int k = 0; k < n; ++k) d[k] = phi0 + sign * 2.0 * CV_PI * k / n;
    return fromShifts(d);
}

StepWeights StepWeights::fromShifts(const std::vector<double>& deltas) {
    const int n = static_cast<int>(deltas.size());
    if (n < 3) throw CodecError("phase-shift group needs at least 3 steps, got " + std::to_string(n));
    cv::Mat M(n, 3, CV_64F);
    for (int k = 0; k < n; ++k) {
        M.at<double>(k, 0) = 1.0;
        M.at<double>(k, 1) = std::cos(deltas[k]);
        M.at<double>(k, 2) = std::sin(deltas[k]);
    }
    cv::Mat P;
    if (cv::invert(M, P, cv::DECOMP_SVD) == 0 || cv::norm(M * P * M - M) > 1e-9)
        throw CodecError("phase-shift group: the shifts do not determine the phase");
    StepWeights w;
    w.a.resize(n);
    w.c.resize(n);
    w.s.resize(n);
    for (int k = 0; k < n; ++k) {
        w.a[k] = static_cast<float>(P.at<double>(0, k));
        w.c[k] = static_cast<float>(P.at<double>(1, k));
        w.s[k] = static_cast<float>(P.at<double>(2, k));
    }
    w.ampScale = 1.0f;
    return w;
}

namespace {
// One fused pass per frame: S, C (always), mean and max (when asked for).
template <bool kMean, bool kMax>
SL_SIMD_INLINE void accumulateFused(const uchar* const* rows, const StepWeights& w, int n, float* __restrict S,
                            float* __restrict C, float* __restrict mean, uchar* __restrict maxOut) {
    const int N = w.size();
    {
        const uchar* __restrict r = rows[0];
        const float ck = w.c[0], sk = w.s[0], ak = w.a[0];
        for (int i = 0; i < n; ++i) {
            const float v = r[i];
            S[i] = sk * v;
            C[i] = ck * v;
        }
        if (kMean)
            for (int i = 0; i < n; ++i) mean[i] = ak * r[i];
        if (kMax) std::copy(r, r + n, maxOut);
    }
    for (int k = 1; k < N; ++k) {
        const uchar* __restrict r = rows[k];
        const float ck = w.c[k], sk = w.s[k], ak = w.a[k];
        for (int i = 0; i < n; ++i) {
            const float v = r[i];
            S[i] += sk * v;
            C[i] += ck * v;
        }
        if (kMean)
            for (int i = 0; i < n; ++i) mean[i] += ak * r[i];
        if (kMax)
            for (int i = 0; i < n; ++i) maxOut[i] = std::max(maxOut[i], r[i]);
    }
}
}  // namespace

SL_SIMD_INLINE void accumulateRowBody(const uchar* const* rows, const StepWeights& w, int n, float* S, float* C,
                   float* mean, uchar* maxOut) {
    // S and C are always wanted by callers; scratch keeps the kernel branch-free otherwise.
    thread_local std::vector<float> scratch;
    if (!S || !C) {
        scratch.resize(2 * static_cast<size_t>(n));
        if (!S) S = scratch.data();
        if (!C) C = scratch.data() + n;
    }
    if (mean && maxOut) accumulateFused<true, true>(rows, w, n, S, C, mean, maxOut);
    else if (mean) accumulateFused<true, false>(rows, w, n, S, C, mean, maxOut);
    else if (maxOut) accumulateFused<false, true>(rows, w, n, S, C, mean, maxOut);
    else accumulateFused<false, false>(rows, w, n, S, C, mean, maxOut);
}
SL_SIMD_DISPATCH(void, accumulateRow, (const uchar* const* rows, const StepWeights& w, int n, float* S, float* C, float* mean, uchar* maxOut), (rows, w, n, S, C, mean, maxOut))

SL_SIMD_INLINE void phaseRowBody(const float* S, const float* C, float ampScale, int n, float* phase, float* amp) {
    for (int i = 0; i < n; ++i) phase[i] = atan2p(S[i], C[i]);
    if (amp)
        for (int i = 0; i < n; ++i) amp[i] = ampScale * std::sqrt(S[i] * S[i] + C[i] * C[i]);
}
SL_SIMD_DISPATCH(void, phaseRow, (const float* S, const float* C, float ampScale, int n, float* phase, float* amp), (S, C, ampScale, n, phase, amp))

// The group sizes with an unrolled kernel (others take accumulateRow + phaseRow).
#define SL_PHASE_GROUP_SIZES(X) X(3) X(4) X(5) X(6) X(8) X(9) X(12)

namespace {
// maxIO = max(maxIO, every sample of N rows), byte-wide (32 pixels per AVX2 instruction).
template <int N>
SL_SIMD_INLINE void maxRowsFixed(const uchar* const* rows, int n, uchar* __restrict maxIO) {
    const uchar* __restrict r[N];
    for (int k = 0; k < N; ++k) r[k] = rows[k];
#pragma GCC ivdep
    for (int i = 0; i < n; ++i) {
        uchar m = maxIO[i];
#pragma GCC unroll 16
        for (int k = 0; k < N; ++k) m = r[k][i] > m ? r[k][i] : m;
        maxIO[i] = m;
    }
}

// A group of N frames with the frame loop unrolled: one pass over the pixels, the sums stay in
// registers. The maximum runs as its own byte-wide loop (32 pixels per instruction): mixing it
// into the float loop would make the vectoriser work on 32 pixels at once and spill.
template <int N, bool kAmp, bool kMean, bool kMax>
SL_SIMD_INLINE void phaseGroupFixed(const uchar* const* rowsIn, const StepWeights& w, int n,
                                    float* __restrict phase, float* __restrict amp,
                                    float* __restrict mean, uchar* __restrict maxIO) {
    const uchar* __restrict r[N];
    float cw[N], sw[N], aw[N];
    for (int k = 0; k < N; ++k) r[k] = rowsIn[k], cw[k] = w.c[k], sw[k] = w.s[k], aw[k] = w.a[k];
    const float ampScale = w.ampScale;
#pragma GCC ivdep
    for (int i = 0; i < n; ++i) {
        float S = 0.f, C = 0.f, A = 0.f;
#pragma GCC unroll 16
        for (int k = 0; k < N; ++k) {
            const float v = static_cast<float>(r[k][i]);
            S += sw[k] * v;
            C += cw[k] * v;
            if (kMean) A += aw[k] * v;
        }
        phase[i] = atan2p(S, C);
        if (kAmp) amp[i] = ampScale * std::sqrt(S * S + C * C);
        if (kMean) mean[i] = A;
    }
    if (kMax) maxRowsFixed<N>(rowsIn, n, maxIO);
}

template <int N>
SL_SIMD_INLINE void phaseGroupN(const uchar* const* rows, const StepWeights& w, int n, float* phase,
                                float* amp, float* mean, uchar* maxIO) {
    const int sel = (amp ? 1 : 0) | (mean ? 2 : 0) | (maxIO ? 4 : 0);
    switch (sel) {
        case 0: return phaseGroupFixed<N, false, false, false>(rows, w, n, phase, amp, mean, maxIO);
        case 1: return phaseGroupFixed<N, true, false, false>(rows, w, n, phase, amp, mean, maxIO);
        case 2: return phaseGroupFixed<N, false, true, false>(rows, w, n, phase, amp, mean, maxIO);
        case 3: return phaseGroupFixed<N, true, true, false>(rows, w, n, phase, amp, mean, maxIO);
        case 4: return phaseGroupFixed<N, false, false, true>(rows, w, n, phase, amp, mean, maxIO);
        case 5: return phaseGroupFixed<N, true, false, true>(rows, w, n, phase, amp, mean, maxIO);
        case 6: return phaseGroupFixed<N, false, true, true>(rows, w, n, phase, amp, mean, maxIO);
        default: return phaseGroupFixed<N, true, true, true>(rows, w, n, phase, amp, mean, maxIO);
    }
}
}  // namespace

SL_SIMD_INLINE void phaseGroupRowBody(const uchar* const* rows, const StepWeights& w, int n, float* phase,
                                      float* amp, float* mean, uchar* maxIO) {
    switch (w.size()) {
#define SL_CASE(N) \
    case N: return phaseGroupN<N>(rows, w, n, phase, amp, mean, maxIO);
        SL_PHASE_GROUP_SIZES(SL_CASE)
#undef SL_CASE
        default: break;
    }
    // Any other size: sums through a small block buffer.
    constexpr int kBlock = 512;
    float S[kBlock], C[kBlock];
    uchar mx[kBlock];
    std::vector<const uchar*> rb(w.size());
    for (int i0 = 0; i0 < n; i0 += kBlock) {
        const int m = std::min(kBlock, n - i0);
        for (int k = 0; k < w.size(); ++k) rb[k] = rows[k] + i0;
        accumulateRowBody(rb.data(), w, m, S, C, mean ? mean + i0 : nullptr, maxIO ? mx : nullptr);
        phaseRowBody(S, C, w.ampScale, m, phase + i0, amp ? amp + i0 : nullptr);
        if (maxIO)
            for (int i = 0; i < m; ++i) maxIO[i0 + i] = std::max(maxIO[i0 + i], mx[i]);
    }
}

SL_SIMD_INLINE void cuePhaseGroupRowBody(const uchar* const* rows, const StepWeights& w, int n, float* phase,
                                         uchar* maxIO, float* ampSq) {
    phaseGroupRowBody(rows, w, n, phase, ampSq, nullptr, maxIO);
    if (ampSq)
        for (int i = 0; i < n; ++i) ampSq[i] *= ampSq[i];
}

#if defined(SL_HAVE_AVX2_KERNELS)
// The vector builds of phaseGroupRow and cuePhaseGroupRow are hand-written, from one source for
// both widths (phase_group_simd.inc: GCC vector arithmetic on 8 or 16 lanes, four interleaved
// vectors per step). The compilers' own builds of the body work on 16 pixels at once and spill
// (AVX2), and both take the compare-and-blend atan2, which is about 30 % dearer than the
// sign-bit form; on a Zen 5 core even the 512-bit build was slower than the 8-lane kernel.
// The maximum keeps its byte-wide loop.
namespace {
// True when frames k and k + N/2 carry opposite sin and cos weights and equal mean weights
// (to float rounding of the weights), for every k: the group can be summed in pairs.
bool opposedPairs(const StepWeights& w) {
    const int N = w.size();
    if (N % 2) return false;
    float scale = 0;
    for (int k = 0; k < N; ++k) scale = std::max({scale, std::abs(w.c[k]), std::abs(w.s[k])});
    const float tol = 1e-6f * scale;
    for (int k = 0; k < N / 2; ++k)
        if (std::abs(w.c[k] + w.c[k + N / 2]) > tol || std::abs(w.s[k] + w.s[k + N / 2]) > tol ||
            std::abs(w.a[k] - w.a[k + N / 2]) > 1e-6f * std::abs(w.a[k]))
            return false;
    return true;
}

// True for a 4-step group whose frames 0 and 2 carry no sin weight and 1 and 3 no cos weight
// (to float rounding of the weights): shifts 0, π/2, π, 3π/2 in either sense.
bool quadrature(const StepWeights& w) {
    if (w.size() != 4) return false;
    float scale = 0;
    for (int k = 0; k < 4; ++k) scale = std::max({scale, std::abs(w.c[k]), std::abs(w.s[k])});
    const float tol = 1e-6f * scale;
    return std::abs(w.s[0]) <= tol && std::abs(w.s[2]) <= tol && std::abs(w.c[1]) <= tol && std::abs(w.c[3]) <= tol;
}

}  // namespace

// The kernel's two instantiations. Each region compiles it for one instruction set; the rows'
// entry points below choose the group size.
#pragma GCC push_options
#pragma GCC target("avx2,fma")
#pragma GCC optimize("fp-contract=fast")
namespace {
namespace avx2g {
#include "core/codec/simd_lanes_avx2.inc"
#include "core/codec/phase_group_simd.inc"
}  // namespace avx2g
}  // namespace
#pragma GCC pop_options

SL_AVX512_BEGIN
namespace {
namespace avx512g {
#include "core/codec/simd_lanes_avx512.inc"
#include "core/codec/phase_group_simd.inc"
}  // namespace avx512g
}  // namespace
SL_AVX512_END

__attribute__((target("avx2,fma"))) static void phaseGroupRowAvx2(const uchar* const* rows, const StepWeights& w,
                                                                  int n, float* phase, float* amp, float* mean,
                                                                  uchar* maxIO) {
    avx2g::phaseGroupRowV(rows, w, n, phase, amp, mean, maxIO);
}
__attribute__((target("avx2,fma"))) static void cuePhaseGroupRowAvx2(const uchar* const* rows, const StepWeights& w,
                                                                     int n, float* phase, uchar* maxIO, float* ampSq) {
    avx2g::cuePhaseGroupRowV(rows, w, n, phase, maxIO, ampSq);
}
__attribute__((target(SL_AVX512_TARGET))) static void phaseGroupRowAvx512(const uchar* const* rows,
                                                                          const StepWeights& w, int n, float* phase,
                                                                          float* amp, float* mean, uchar* maxIO) {
    avx512g::phaseGroupRowV(rows, w, n, phase, amp, mean, maxIO);
}
__attribute__((target(SL_AVX512_TARGET))) static void cuePhaseGroupRowAvx512(const uchar* const* rows,
                                                                             const StepWeights& w, int n,
                                                                             float* phase, uchar* maxIO,
                                                                             float* ampSq) {
    avx512g::cuePhaseGroupRowV(rows, w, n, phase, maxIO, ampSq);
}
#endif
SL_SIMD_DISPATCH_HAND(void, phaseGroupRow,
                           (const uchar* const* rows, const StepWeights& w, int n, float* phase, float* amp,
                            float* mean, uchar* maxInOut),
                           (rows, w, n, phase, amp, mean, maxInOut))

SL_SIMD_DISPATCH_HAND(void, cuePhaseGroupRow,
                           (const uchar* const* rows, const StepWeights& w, int n, float* phase, uchar* maxInOut,
                            float* ampSq),
                           (rows, w, n, phase, maxInOut, ampSq))

template <bool kUnwrap>
SL_SIMD_INLINE void unwrapFinishRowT(const float* __restrict phase, const float* __restrict coarse,
                                     float period, int maxK, const float* __restrict amp, float minAmp,
                                     float shadingScale, const uchar* __restrict maxSample, float length,
                                     int n, float* __restrict coord, uchar* __restrict mask,
                                     uchar* __restrict shading) {
    const float inv2pi = 1.0f / kTwoPi, invP = 1.0f / period, fk = static_cast<float>(maxK);
    const float edge = length - 0.5f;
    for (int i = 0; i < n; ++i) {
        const float f = phase[i] * inv2pi;
        bool ok = true;
        float c = f * period;
        if (kUnwrap) {
            const float kr = coarse[i] * invP - f;
            const float k = roundNearest(kr);
            const float d = kr - k;
            c = (f + k) * period;
            ok = (d < 0.25f) & (d > -0.25f) & (k >= 0.0f) & (k <= fk);
        }
        const float b = amp[i];
        ok = ok & (b > minAmp) & (maxSample[i] < 255) & (c < edge);
        coord[i] = c;
        mask[i] = ok ? mask[i] : 0;
        float sv = b * shadingScale + 0.5f;
        sv = sv < 0 ? 0 : (sv > 255 ? 255 : sv);
        shading[i] = static_cast<uchar>(sv);
    }
}

SL_SIMD_INLINE void unwrapFinishRowBody(const float* phase, const float* coarse, float period, int maxK,
                                        const float* amp, float minAmp, float shadingScale,
                                        const uchar* maxSample, float length, int n, float* coord,
                                        uchar* mask, uchar* shading) {
    if (coarse)
        unwrapFinishRowT<true>(phase, coarse, period, maxK, amp, minAmp, shadingScale, maxSample, length, n,
                               coord, mask, shading);
    else
        unwrapFinishRowT<false>(phase, coarse, period, maxK, amp, minAmp, shadingScale, maxSample, length, n,
                                coord, mask, shading);
}
#if defined(SL_HAVE_AVX2_KERNELS)
// AVX2 builds of the unwrapping rows (avx2::unwrap8): the compiler's versions spend most of
// their time rounding with two conversions and narrowing 32-bit masks to the byte mask and
// shading 8 pixels at a time.
#pragma GCC push_options
#pragma GCC optimize("fp-contract=fast")
__attribute__((target("avx2,fma"))) static void unwrapFinishRowAvx2(const float* phase, const float* coarse,
                                                                    float period, int maxK, const float* amp,
                                                                    float minAmp, float shadingScale,
                                                                    const uchar* maxSample, float length, int n,
                                                                    float* coord, uchar* mask, uchar* shading) {
    const __m256 inv2pi = _mm256_set1_ps(1.0f / kTwoPi), P = _mm256_set1_ps(period);
    const __m256 invP = _mm256_set1_ps(1.0f / period), fk = _mm256_set1_ps(static_cast<float>(maxK));
    const __m256 edge = _mm256_set1_ps(length - 0.5f), minA = _mm256_set1_ps(minAmp);
    const __m256 sc = _mm256_set1_ps(shadingScale);
    const __m256i full = _mm256_set1_epi8(static_cast<char>(0xff));
    int i = 0;
    constexpr int U = 4;  // 8-pixel blocks per step, statements interleaved
    for (; i + 8 * U <= n; i += 8 * U) {
        __m256 f[U], ok[U], c[U], b[U];
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) f[j] = _mm256_mul_ps(_mm256_loadu_ps(phase + i + 8 * j), inv2pi);
        if (coarse) {
#pragma GCC unroll 4
            for (int j = 0; j < U; ++j) c[j] = avx2::unwrap8(f[j], _mm256_loadu_ps(coarse + i + 8 * j), invP, P, fk, ok[j]);
        } else {
#pragma GCC unroll 4
            for (int j = 0; j < U; ++j) {
                c[j] = _mm256_mul_ps(f[j], P);
                ok[j] = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
            }
        }
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            b[j] = _mm256_loadu_ps(amp + i + 8 * j);
            ok[j] = _mm256_and_ps(ok[j], _mm256_and_ps(_mm256_cmp_ps(b[j], minA, _CMP_GT_OQ),
                                                       _mm256_cmp_ps(c[j], edge, _CMP_LT_OQ)));
            _mm256_storeu_ps(coord + i + 8 * j, c[j]);
        }
        // mask &= ok and maxSample < 255; shading = sat8(max(B·scale, 0)); 32 bytes at once.
        __m256 sh[U];
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) sh[j] = _mm256_max_ps(_mm256_mul_ps(b[j], sc), _mm256_setzero_ps());
        const __m256i clipped = _mm256_cmpeq_epi8(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(maxSample + i)), full);
        __m256i* mp = reinterpret_cast<__m256i*>(mask + i);
        _mm256_storeu_si256(mp, _mm256_andnot_si256(clipped, _mm256_and_si256(avx2::packMask32(ok), _mm256_loadu_si256(mp))));
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(shading + i), avx2::packSat32(sh));
    }
    if (i < n)
        unwrapFinishRowBody(phase + i, coarse ? coarse + i : nullptr, period, maxK, amp + i, minAmp, shadingScale,
                            maxSample + i, length, n - i, coord + i, mask + i, shading + i);
}
#pragma GCC pop_options

// The AVX-512 builds: the same steps on 16 lanes, with mask registers for the tests (the
// compiler's build of the body rounds by two conversions and narrows its masks lane by lane).
SL_AVX512_BEGIN
static void unwrapFinishRowAvx512(const float* phase, const float* coarse, float period, int maxK, const float* amp,
                                  float minAmp, float shadingScale, const uchar* maxSample, float length, int n,
                                  float* coord, uchar* mask, uchar* shading) {
    const __m512 inv2pi = _mm512_set1_ps(1.0f / kTwoPi), P = _mm512_set1_ps(period);
    const __m512 invP = _mm512_set1_ps(1.0f / period), fk = _mm512_set1_ps(static_cast<float>(maxK));
    const __m512 edge = _mm512_set1_ps(length - 0.5f), minA = _mm512_set1_ps(minAmp);
    const __m512 sc = _mm512_set1_ps(shadingScale);
    const __m128i full = _mm_set1_epi8(static_cast<char>(0xff));
    int i = 0;
    constexpr int U = 4;  // 16-pixel vectors per step, statements interleaved
    for (; i + 16 * U <= n; i += 16 * U) {
        __m512 f[U], c[U], b[U];
        __mmask16 ok[U];
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) f[j] = _mm512_mul_ps(_mm512_loadu_ps(phase + i + 16 * j), inv2pi);
        if (coarse) {
#pragma GCC unroll 4
            for (int j = 0; j < U; ++j)
                c[j] = avx512::unwrap16(f[j], _mm512_loadu_ps(coarse + i + 16 * j), invP, P, fk, ok[j]);
        } else {
#pragma GCC unroll 4
            for (int j = 0; j < U; ++j) c[j] = _mm512_mul_ps(f[j], P), ok[j] = 0xffff;
        }
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            const int o = i + 16 * j;
            b[j] = _mm512_loadu_ps(amp + o);
            ok[j] &= _mm512_cmp_ps_mask(b[j], minA, _CMP_GT_OQ) & _mm512_cmp_ps_mask(c[j], edge, _CMP_LT_OQ);
            _mm512_storeu_ps(coord + o, c[j]);
            // mask &= ok and maxSample < 255; shading = sat8(max(B·scale, 0)).
            const __m128i ms = _mm_loadu_si128(reinterpret_cast<const __m128i*>(maxSample + o));
            ok[j] &= ~_mm_cmpeq_epi8_mask(ms, full);
            avx512::andMask16(mask + o, ok[j]);
            _mm_storeu_si128(reinterpret_cast<__m128i*>(shading + o),
                             avx512::sat16(_mm512_max_ps(_mm512_mul_ps(b[j], sc), _mm512_setzero_ps())));
        }
    }
    if (i < n)
        unwrapFinishRowBody(phase + i, coarse ? coarse + i : nullptr, period, maxK, amp + i, minAmp, shadingScale,
                            maxSample + i, length, n - i, coord + i, mask + i, shading + i);
}
SL_AVX512_END
#endif
SL_SIMD_DISPATCH_HAND(void, unwrapFinishRow,
                           (const float* phase, const float* coarse, float period, int maxK, const float* amp,
                            float minAmp, float shadingScale, const uchar* maxSample, float length, int n,
                            float* coord, uchar* mask, uchar* shading),
                           (phase, coarse, period, maxK, amp, minAmp, shadingScale, maxSample, length, n, coord,
                            mask, shading))

SL_SIMD_INLINE void unwrapRowBody(const float* phase, const float* coarse, float period, int maxK, int n, float* out,
               uchar* mask) {
    const float inv2pi = 1.0f / kTwoPi, invP = 1.0f / period, fk = static_cast<float>(maxK);
    for (int i = 0; i < n; ++i) {
        const float f = phase[i] * inv2pi;
        const float kr = coarse[i] * invP - f;
        const float k = roundNearest(kr);
        const float d = kr - k;
        const bool ok = (d < 0.25f) & (d > -0.25f) & (k >= 0.0f) & (k <= fk);
        out[i] = (f + k) * period;
        mask[i] = ok ? mask[i] : 0;
    }
}
#if defined(SL_HAVE_AVX2_KERNELS)
// Four interleaved blocks with the hardware rounding of unwrap8 (the compiler's loop of the
// body converts twice to round and narrows the mask 8 bytes at a time).
__attribute__((target("avx2,fma"))) static void unwrapRowAvx2(const float* phase, const float* coarse, float period,
                                                              int maxK, int n, float* out, uchar* mask) {
    const __m256 inv2pi = _mm256_set1_ps(1.0f / kTwoPi), P = _mm256_set1_ps(period);
    const __m256 invP = _mm256_set1_ps(1.0f / period), fk = _mm256_set1_ps(static_cast<float>(maxK));
    constexpr int U = 4;
    int i = 0;
    for (; i + 8 * U <= n; i += 8 * U) {
        __m256 ok[U];
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            const __m256 f = _mm256_mul_ps(_mm256_loadu_ps(phase + i + 8 * j), inv2pi);
            _mm256_storeu_ps(out + i + 8 * j, avx2::unwrap8(f, _mm256_loadu_ps(coarse + i + 8 * j), invP, P, fk, ok[j]));
        }
        avx2::andMask32(mask + i, ok);
    }
    if (i < n) unwrapRowBody(phase + i, coarse + i, period, maxK, n - i, out + i, mask + i);
}
SL_AVX512_BEGIN
static void unwrapRowAvx512(const float* phase, const float* coarse, float period, int maxK, int n, float* out,
                            uchar* mask) {
    const __m512 inv2pi = _mm512_set1_ps(1.0f / kTwoPi), P = _mm512_set1_ps(period);
    const __m512 invP = _mm512_set1_ps(1.0f / period), fk = _mm512_set1_ps(static_cast<float>(maxK));
    int i = 0;
    for (; i + 64 <= n; i += 64) {
#pragma GCC unroll 4
        for (int j = 0; j < 4; ++j) {
            const int o = i + 16 * j;
            const __m512 f = _mm512_mul_ps(_mm512_loadu_ps(phase + o), inv2pi);
            __mmask16 ok;
            _mm512_storeu_ps(out + o, avx512::unwrap16(f, _mm512_loadu_ps(coarse + o), invP, P, fk, ok));
            avx512::andMask16(mask + o, ok);
        }
    }
    if (i < n) unwrapRowBody(phase + i, coarse + i, period, maxK, n - i, out + i, mask + i);
}
SL_AVX512_END
#endif
SL_SIMD_DISPATCH_HAND(void, unwrapRow,
                           (const float* phase, const float* coarse, float period, int maxK, int n, float* out,
                            uchar* mask),
                           (phase, coarse, period, maxK, n, out, mask))

SL_SIMD_INLINE void maskEdgeRowBody(const float* coord, float length, int n, uchar* mask) {
    const float edge = length - 0.5f;
    for (int i = 0; i < n; ++i) mask[i] = coord[i] < edge ? mask[i] : 0;
}
SL_SIMD_DISPATCH(void, maskEdgeRow, (const float* coord, float length, int n, uchar* mask), (coord, length, n, mask))

template <bool kUnsure>
SL_SIMD_INLINE void grayCodeRowT(const uchar* const* planes, int count, const float* __restrict reference,
                                 const float* __restrict amp, float halfScale, int n, uint16_t* __restrict code,
                                 int16_t* __restrict unsure) {
    // By reference (see load16).
    auto narrow = [](const F32x8& r0, const F32x8& r1, I16x16& out) {
        const I16x8 m0 = __builtin_convertvector(__builtin_convertvector(r0, I32x8), I16x8);
        const I16x8 m1 = __builtin_convertvector(__builtin_convertvector(r1, I32x8), I16x8);
        out = __builtin_shufflevector(m0, m1, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    };
    int x = 0;
    for (; x + 16 <= n; x += 16) {
        // frame > reference ⇔ frame > ⌊reference⌋ for integer frames (−1 below zero).
        F32x8 r0, r1;
        std::memcpy(&r0, reference + x, sizeof r0);
        std::memcpy(&r1, reference + x + 8, sizeof r1);
        I16x16 lo = {}, hi = {}, acc = {};
        if constexpr (kUnsure) {
            // Truncation is the floor from −1 up (reference, halfRange ≥ 0).
            F32x8 h0, h1;
            std::memcpy(&h0, amp + x, sizeof h0);
            std::memcpy(&h1, amp + x + 8, sizeof h1);
            h0 *= halfScale;
            h1 *= halfScale;
            F32x8 l0 = r0 - h0, l1 = r1 - h1;
            l0 = l0 < -1.f ? -1.f : l0;
            l1 = l1 < -1.f ? -1.f : l1;
            narrow(l0, l1, lo);
            narrow(r0 + h0, r1 + h1, hi);
        }
        r0 = r0 < 0.f ? -1.f : r0;
        r1 = r1 < 0.f ? -1.f : r1;
        I16x16 mid;
        narrow(r0, r1, mid);
        I16x16 a, g = {};
        for (int p = 0; p < count; ++p) {
            load16(planes[p] + x, a);
            appendBit(g, a, mid);
            if constexpr (kUnsure) acc += (a > lo) & (a <= hi);
        }
        grayDecode16(g);
        std::memcpy(code + x, &g, sizeof g);
        if constexpr (kUnsure) std::memcpy(unsure + x, &acc, sizeof acc);
    }
    for (; x < n; ++x) {
        uint32_t g = 0;
        int c = 0;
        for (int p = 0; p < count; ++p) {
            g = (g << 1) | (planes[p][x] > reference[x] ? 1u : 0u);
            if constexpr (kUnsure) {
                const float h = halfScale * amp[x];
                const int lo = static_cast<int>(std::max(reference[x] - h, -1.0f));
                const int hi = static_cast<int>(reference[x] + h);
                c -= (planes[p][x] > lo) & (planes[p][x] <= hi);
            }
        }
        code[x] = static_cast<uint16_t>(grayDecode(g));
        if constexpr (kUnsure) unsure[x] = static_cast<int16_t>(c);
    }
}
SL_SIMD_INLINE void grayCodeRowBody(const uchar* const* planes, int count, const float* reference, const float* amp,
                                    float halfScale, int n, uint16_t* code, int16_t* unsure) {
    if (unsure)
        grayCodeRowT<true>(planes, count, reference, amp, halfScale, n, code, unsure);
    else
        grayCodeRowT<false>(planes, count, reference, nullptr, 0.f, n, code, nullptr);
}
SL_SIMD_DISPATCH(void, grayCodeRow,
                 (const uchar* const* planes, int count, const float* reference, const float* amp, float halfScale,
                  int n, uint16_t* code, int16_t* unsure),
                 (planes, count, reference, amp, halfScale, n, code, unsure))

cv::Mat phaseRowPattern(int length, double phi0, double period) {
    cv::Mat row(1, length, CV_8U);
    const float pi = static_cast<float>(CV_PI);
    const float p = static_cast<float>(period), f0 = static_cast<float>(phi0);
    for (int i = 0; i < length; ++i) {
        const float v = 255.0f * 0.5f * (1.0f + std::cos(2.0f * pi * static_cast<float>(i) / p - f0));
        row.at<uchar>(0, i) = static_cast<uchar>(std::min(255.0f, std::max(0.0f, v)));
    }
    return row;
}

NoiseLimitByMean NoiseLimitByMean::fromSample(const std::vector<std::pair<float, float>>& sample, double factor) {
    NoiseLimitByMean t;
    if (sample.size() < 400) return t;
    // The bins' edges from a histogram of the mean levels, then each bin's median of q by
    // selection: linear in the sample size.
    auto level = [](float a) { return std::clamp(static_cast<int>(a), 0, 255); };
    std::array<size_t, 256> hist{};
    for (const auto& s : sample) ++hist[level(s.first)];
    constexpr int kBins = 8;
    std::array<int, 256> binOf{};
    std::array<std::vector<float>, kBins> q;
    size_t below = 0;
    for (int v = 0, b = 0; v < 256; ++v) {
        // A level goes to the bin its cumulative count's midpoint falls in.
        const size_t mid = below + hist[v] / 2;
        b = std::max(b, static_cast<int>(std::min<size_t>(kBins - 1, mid * kBins / sample.size())));
        binOf[v] = b;
        below += hist[v];
    }
    for (const auto& s : sample) q[binOf[level(s.first)]].push_back(s.second);
    // Each non-empty bin: the median of q at the median level of its samples.
    std::array<double, kBins> binAt{}, binLim{};
    int used = 0;
    for (int b = 0; b < kBins; ++b) {
        if (q[b].empty()) continue;
        std::nth_element(q[b].begin(), q[b].begin() + q[b].size() / 2, q[b].end());
        const size_t half = q[b].size() / 2;
        size_t c = 0;
        int v = 0;
        for (; v < 255; ++v)
            if (binOf[v] == b && (c += hist[v]) > half) break;
        binAt[used] = v;
        binLim[used] = factor * q[b][q[b].size() / 2];
        ++used;
    }
    // Least squares of the bins' medians on the level, with offset and slope ≥ 0 (read noise
    // and shot noise): a narrow spread of levels gives no slope to fit, only a constant.
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (int j = 0; j < used; ++j) sx += binAt[j], sy += binLim[j], sxx += binAt[j] * binAt[j], sxy += binAt[j] * binLim[j];
    const double det = used * sxx - sx * sx;
    double slope = det > 1e-6 * used * sxx ? (used * sxy - sx * sy) / det : 0, offset = (sy - slope * sx) / used;
    if (slope < 0) slope = 0, offset = sy / used;
    if (offset < 0) offset = 0, slope = sxx > 0 ? sxy / sxx : 0;
    t.offset = static_cast<float>(offset);
    t.slope = static_cast<float>(slope);
    return t;
}

namespace {
// maskWrapRow: mask &= !(min(c, L − c) < reach and < zK / amp), float-only selects
// so that every build vectorises it.
SL_SIMD_INLINE void wrapMaskRowBody(const float* __restrict c, const uchar* __restrict amp, float L, float reach,
                                    float zK, int n, uchar* __restrict m) {
    for (int x = 0; x < n; ++x) {
        const float u = c[x], d = u < L - u ? u : L - u, a = amp[x], fm = m[x];
        const bool ambiguous = (d < reach) & (d * a < zK);
        m[x] = static_cast<uchar>(ambiguous ? 0.f : fm);
    }
}
#if defined(SL_HAVE_AVX2_KERNELS)
// wrapMaskRowBody in AVX2: most pixels lie farther than `reach` from the wrap, so each block of
// 16 is first tested on its coordinates alone and skipped when none is near.
__attribute__((target("avx2,fma"))) static void wrapMaskRowAvx2(const float* c, const uchar* amp, float L,
                                                                float reach, float zK, int n, uchar* m) {
    const __m256 vL = _mm256_set1_ps(L), vr = _mm256_set1_ps(reach), vz = _mm256_set1_ps(zK);
    int x = 0;
    for (; x + 16 <= n; x += 16) {
        __m256 d[2], nearMask[2];
        for (int j = 0; j < 2; ++j) {
            const __m256 u = _mm256_loadu_ps(c + x + 8 * j);
            d[j] = _mm256_min_ps(u, _mm256_sub_ps(vL, u));
            nearMask[j] = _mm256_cmp_ps(d[j], vr, _CMP_LT_OQ);
        }
        if (_mm256_movemask_ps(_mm256_or_ps(nearMask[0], nearMask[1])) == 0) continue;
        for (int j = 0; j < 2; ++j) {
            const __m256 a = avx2::load8(amp + x + 8 * j);
            const __m256 amb = _mm256_and_ps(nearMask[j], _mm256_cmp_ps(_mm256_mul_ps(d[j], a), vz, _CMP_LT_OQ));
            const __m256i ai = _mm256_castps_si256(amb);
            const __m128i w = _mm_packs_epi32(_mm256_castsi256_si128(ai), _mm256_extracti128_si256(ai, 1));
            __m128i* mp = reinterpret_cast<__m128i*>(m + x + 8 * j);
            _mm_storel_epi64(mp, _mm_andnot_si128(_mm_packs_epi16(w, w), _mm_loadl_epi64(mp)));
        }
    }
    if (x < n) wrapMaskRowBody(c + x, amp + x, L, reach, zK, n - x, m + x);
}
#endif
SL_SIMD_DISPATCH_HAND_AVX2(void, wrapMaskRow,
                           (const float* c, const uchar* amp, float L, float reach, float zK, int n, uchar* m),
                           (c, amp, L, reach, zK, n, m))
}  // namespace

double measureWrapNoise(int rows, int cols, float length,
                        const std::function<void(int, float*, uchar*, uchar*)>& decodeRow) {
    const int w = cols;
    const float L = length, halfL = 0.5f * length;
    // The wrapped difference, in [−L/2, L/2].
    auto wrapped = [&](float d) { return d > halfL ? d - L : (d < -halfL ? d + L : d); };
    std::vector<float> c(w), v, vSat;
    std::vector<uchar> m(w), a(w);
    for (int y = 8; y < rows; y += 16) {
        decodeRow(y, c.data(), m.data(), a.data());
        for (int x = 1; x + 1 < w; x += 8) {
            if (!(m[x - 1] && m[x] && m[x + 1]) || a[x] == 0) continue;
            const float d2 = std::fabs(wrapped(c[x + 1] - c[x]) - wrapped(c[x] - c[x - 1])) * a[x];
            (a[x] < 255 ? v : vSat).push_back(d2);
        }
    }
    if (v.size() < 100) v.insert(v.end(), vSat.begin(), vSat.end());
    if (v.size() < 100) return 0.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2] / (0.6745 * std::sqrt(6.0));
}

void maskWrapRow(const float* coord, const uchar* amp, float length, double K, int n, uchar* mask) {
    if (K > 0) wrapMaskRow(coord, amp, length, 0.25f * length, static_cast<float>(4.0 * K), n, mask);
}

void forRows(int rows, const std::function<void(int, int)>& fn) {
    const int stripes = std::max(1, std::min(cv::getNumThreads() * 4, rows / 16));
    cv::parallel_for_(cv::Range(0, stripes), [&](const cv::Range& r) {
        const int b = static_cast<int>(static_cast<long>(rows) * r.start / stripes);
        const int e = static_cast<int>(static_cast<long>(rows) * r.end / stripes);
        fn(b, e);
    });
}

void threeStepThroughGamma(double theta, double gamma, double& phase, double& depth) {
    double S = 0, C = 0, M = 0;
    for (int k = 0; k < 3; ++k) {
        const double ph = 2 * CV_PI * k / 3;
        const double v = std::pow(0.5 + 0.5 * std::cos(theta - ph), gamma);
        S += v * std::sin(ph);
        C += v * std::cos(ph);
        M += v;
    }
    phase = std::atan2(S, C);
    depth = M > 0 ? 2.0 * std::hypot(S, C) / M : 0.0;
}
double phaseThroughGamma(PhaseFormula formula, double theta, double gamma) {
    const auto response = [gamma](double v) { return std::pow(std::max(0.0, v), gamma); };
    const auto sinusoid = [&](double shift) { return response(0.5 + 0.5 * std::cos(theta - shift)); };
    double phase = theta;
    switch (formula) {
    case PhaseFormula::ThreeStep: {
        double depth;
        threeStepThroughGamma(theta, gamma, phase, depth);
        break;
    }
    case PhaseFormula::FourStep: {
        double S = 0, C = 0;
        for (int k = 0; k < 4; ++k) {
            const double v = sinusoid(k * CV_PI / 2);
            S += v * std::sin(k * CV_PI / 2);
            C += v * std::cos(k * CV_PI / 2);
        }
        phase = std::atan2(S, C);
        break;
    }
    case PhaseFormula::SectorRatio: {
        // The sector of the largest sample and the ratio (mid − min)/(max − min), linearised as
        // for sinusoids: θ = centre ± atan(√3·r/(2 − r)) from the sector's start.
        const double f[3] = {sinusoid(0), sinusoid(2 * CV_PI / 3), sinusoid(4 * CV_PI / 3)};
        const double mx = std::max({f[0], f[1], f[2]}), mn = std::min({f[0], f[1], f[2]});
        const double md = f[0] + f[1] + f[2] - mx - mn;
        const double r = mx > mn ? (md - mn) / (mx - mn) : 0.0;
        const double g = std::atan2(std::sqrt(3.0) * r, 2.0 - r);
        const double third = 2 * CV_PI / 3;
        if (f[0] > f[1] && f[1] >= f[2]) phase = g;
        else if (f[1] >= f[0] && f[0] > f[2]) phase = third - g;
        else if (f[1] > f[2] && f[2] >= f[0]) phase = third + g;
        else if (f[2] >= f[1] && f[1] > f[0]) phase = 2 * third - g;
        else if (f[2] > f[0] && f[0] >= f[1]) phase = 2 * third + g;
        else phase = 3 * third - g;
        break;
    }
    case PhaseFormula::TwoPlusOne: {
        // Grey levels / 255: the truncated 8-bit sinusoids average 127, a grey level below the
        // flat frame, and the decoder removes that offset in proportion to the amplitude.
        const double mean = 127.0 / 255, amp = 127.5 / 255, flat = response(128.0 / 255);
        const double delta = (127.0 - 128.0) / 127.5;
        double c = response(mean + amp * std::cos(theta)) - flat;
        double s = response(mean + amp * std::sin(theta)) - flat;
        const double off = delta * std::hypot(c, s);
        phase = std::atan2(s - off, c - off);
        break;
    }
    }
    return phase < 0 ? phase + 2 * CV_PI : phase;
}

GammaPhaseCorrection::GammaPhaseCorrection(double gamma, PhaseFormula formula) {
    if (std::abs(gamma - 1.0) < 0.03) return;  // below the noise of the estimate
    // Forward map θ -> measured phase on a fine grid (monotone, error 2π-periodic and well
    // below π), extended by a quarter turn on each side, then inverted by one merge walk.
    const int M = 4 * kBins, pad = M / 4;
    std::vector<double> th(M + 2 * pad + 1), est(M + 2 * pad + 1);
    for (int j = -pad; j <= M + pad; ++j) {
        const double t = 2 * CV_PI * j / M;
        th[j + pad] = t;
        est[j + pad] = t + std::remainder(phaseThroughGamma(formula, t, gamma) - t, 2 * CV_PI);
    }
    lut_.resize(kBins + 1);
    size_t j = 0;
    for (int b = 0; b <= kBins; ++b) {
        const double e = 2 * CV_PI * b / kBins;
        while (j + 2 < est.size() && est[j + 1] <= e) ++j;
        const double de = est[j + 1] - est[j];
        const double w = de > 0 ? std::min(1.0, std::max(0.0, (e - est[j]) / de)) : 0.0;
        double t = std::fmod(th[j] + w * (th[j + 1] - th[j]), 2 * CV_PI);
        lut_[b] = static_cast<float>(t < 0 ? t + 2 * CV_PI : t);
    }
}

const GammaPhaseCorrection& GammaPhaseCorrection::shared(double gamma, PhaseFormula formula) {
    const long hundredths = std::lround(gamma * 100);
    const long key = 1000 * static_cast<long>(formula) + hundredths;
    return sharedByKey<GammaPhaseCorrection>(
        key, [&] { return GammaPhaseCorrection(hundredths / 100.0, formula); });
}

namespace {

// Per sample pixel: the summed |consistency residual| (radians) of the chain's levels after
// correcting the bent groups for γ, and whether any level fails the test (≥ π/2). Single
// precision, rounding by the 1.5·2²³ trick (the library's baseline build has no rounding
// instruction): this runs twice on every decode.
void chainResiduals(const ChainSample& ph, const std::vector<double>& period, const std::vector<bool>& bent,
                    double gamma, std::vector<float>& r, long* failing) {
    const size_t n = ph[0].size(), G = ph.size();
    const GammaPhaseCorrection& corr = GammaPhaseCorrection::shared(gamma);
    std::vector<std::vector<float>> corrected(G);
    std::vector<const float*> c(G);
    std::vector<float> toCycles(G);
    for (size_t g = 0; g < G; ++g) {
        c[g] = ph[g].data();
        if (bent[g] && corr.active()) {
            corrected[g] = ph[g];
            corr.apply(corrected[g].data(), static_cast<int>(n));
            c[g] = corrected[g].data();
        }
        toCycles[g] = static_cast<float>(period[0] / period[g]);  // axis units of group 0 → cycles of g
    }
    constexpr float kMagic = 12582912.0f;
    const float inv2pi = 1.0f / kTwoPi;
    r.assign(n, 0.0f);
    long fails = 0;
    for (size_t i = 0; i < n; ++i) {
        float coord = c[0][i] * inv2pi;  // in periods of group 0 (which spans the axis)
        float sum = 0;
        bool fail = false;
        for (size_t g = 1; g < G; ++g) {
            const float t = coord * toCycles[g] - c[g][i] * inv2pi;
            const float k = (t + kMagic) - kMagic;
            const float res = std::fabs(t - k) * kTwoPi;
            sum += res;
            fail |= res >= kPi / 2;
            coord = (c[g][i] * inv2pi + k) / toCycles[g];
        }
        r[i] = sum;
        fails += fail ? 1 : 0;
    }
    if (failing) *failing = fails;
}

double meanOf(const std::vector<float>& v) {
    double sum = 0;
    for (float x : v) sum += x;
    return v.empty() ? 0 : sum / v.size();
}

// Whether residuals b are smaller than a by more than three standard errors of the paired
// differences (so that noise alone does not pick a γ).
bool clearlySmaller(const std::vector<float>& b, const std::vector<float>& a) {
    double sum = 0, sq = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        const double d = double(b[i]) - a[i];
        sum += d;
        sq += d * d;
    }
    const double n = static_cast<double>(a.size());
    const double m = sum / n, var = std::max(0.0, sq / n - m * m);
    return m < -3.0 * std::sqrt(var / n);
}

}  // namespace

double gammaFromChainConsistency(const ChainSample& ph, const std::vector<double>& period,
                                 const std::vector<bool>& bent) {
    CV_Assert(ph.size() >= 2 && period.size() == ph.size() && bent.size() == ph.size());
    const size_t n = ph[0].size();
    if (n < 200) return 1.0;
    int bins[8] = {0};
    for (float f : ph.back()) ++bins[std::min(7, std::max(0, static_cast<int>(f * (8 / kTwoPi))))];
    for (int b : bins)
        if (b < 0.015 * n) return 1.0;  // uniform: 12.5 %; the bend alone leaves ≥ 4.6 % up to γ = 3
    std::vector<float> linear, r;
    long failing = 0;
    chainResiduals(ph, period, bent, 1.0, linear, &failing);
    if (failing <= 0.05 * n) {
        chainResiduals(ph, period, bent, 1.1, r, nullptr);
        if (!clearlySmaller(r, linear)) return 1.0;
    }
    int best = 110;
    double bestMean = 1e9;
    auto tryGamma = [&](int hundredths) {
        if (hundredths < 100 || hundredths > 300) return;
        chainResiduals(ph, period, bent, hundredths / 100.0, r, nullptr);
        const double m = meanOf(r);
        if (m < bestMean) bestMean = m, best = hundredths;
    };
    for (int g = 110; g <= 300; g += 10) tryGamma(g);
    for (int step : {5, 2, 1}) {
        const int centre = best;
        tryGamma(centre - step);
        tryGamma(centre + step);
    }
    chainResiduals(ph, period, bent, best / 100.0, r, nullptr);
    return clearlySmaller(r, linear) ? best / 100.0 : 1.0;
}

// The table lookup, branch-free so that it vectorises (gathers from the 8 kB table, which stays
// in L1).
SL_SIMD_INLINE void gammaLutRowBody(const float* __restrict lut, int bins, float* __restrict phase, int n) {
    const float sc = static_cast<float>(bins) / kTwoPi;
    for (int i = 0; i < n; ++i) {
        const float f = phase[i] * sc;
        int b = static_cast<int>(f);
        b = b < 0 ? 0 : (b >= bins ? bins - 1 : b);
        const float w = f - static_cast<float>(b);
        const float a = lut[b];
        float c = lut[b + 1];
        c = c < a - kPi ? c + kTwoPi : c;  // wrap between the two entries
        const float t = a + w * (c - a);
        phase[i] = t >= kTwoPi ? t - kTwoPi : t;
    }
}
SL_SIMD_DISPATCH(void, gammaLutRow, (const float* lut, int bins, float* phase, int n), (lut, bins, phase, n))

void GammaPhaseCorrection::apply(float* phase, int n) const {
    if (!lut_.empty()) gammaLutRow(lut_.data(), kBins, phase, n);
}


}  // namespace sl::kernels
