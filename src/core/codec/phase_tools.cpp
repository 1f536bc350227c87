#include "core/codec/phase_tools.h"

#include "core/codec/avx2_math.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/core/utility.hpp>

namespace sl::pstools {

cv::Mat phaseVector(int length, float phi0, float period) {
    cv::Mat v(length, 1, CV_8U);
    for (int i = 0; i < length; ++i) {
        const float c = std::cos(kTwoPi * static_cast<float>(i) / period - phi0);
        v.at<uchar>(i) = static_cast<uchar>(255.f * 0.5f * (1.f + c));
    }
    return v;
}

namespace {

constexpr float kSqrt3 = 1.7320508075688772f;

// Temporal unwrapping of one pixel from its fine phase, cue phase and 3B: writes the coordinate,
// the mask and the shading (the scalar rule that the vector kernels reproduce).
SL_SIMD_INLINE void cue3Finish(float phiF, float phiC, float mag, float periods, float scale,
                               float minShading, float maxResidual, float& coord, uchar& mask,
                               uchar& shading) {
    const float invTwoPi = 1.f / kTwoPi;
    const float extent = scale * kTwoPi * periods;
    // Period index estimate, rounded; +periods keeps the truncation argument positive.
    const float est = (periods * phiC - phiF) * invTwoPi;
    const int pRound = static_cast<int>(est + 0.5f + periods) - static_cast<int>(periods);
    const float residual = std::fabs((est - static_cast<float>(pRound)) * kTwoPi);
    // The cue wraps at the screen edge: P = periods there means period 0.
    const int pIdx = pRound >= static_cast<int>(periods) ? pRound - static_cast<int>(periods)
                                                         : pRound;
    // Pixels cover [-0.5, extent - 0.5): values at or above extent - 0.5 are the left half
    // of pixel 0 or noise at the right edge, i.e. ambiguous, and are masked.
    const float c = (phiF + kTwoPi * static_cast<float>(pIdx)) * scale;
    coord = c;
    const bool ok = (mag > minShading) & (residual < maxResidual) & (pIdx >= 0) &
                    (c < extent - 0.5f);
    mask = ok ? 255 : 0;
    shading = static_cast<uchar>(mag > 255.f ? 255.f : mag + 0.5f);
}

// Instantiated per instruction set by SL_SIMD_DISPATCH (util/simd_dispatch.h).
SL_SIMD_INLINE void phaseCue3RowBody(const uchar* __restrict f0, const uchar* __restrict f1,
                  const uchar* __restrict f2, const uchar* __restrict c0,
                  const uchar* __restrict c1, const uchar* __restrict c2, int n, float periods,
                  float scale, float minShading, float maxResidual, float* __restrict coord,
                  uchar* __restrict mask, uchar* __restrict shading) {
    for (int x = 0; x < n; ++x) {
        const float i0 = f0[x], i1 = f1[x], i2 = f2[x];
        const float a = 2.f * i0 - i1 - i2, b = kSqrt3 * (i1 - i2);
        const float phiF = atan2p(b, a);
        const float mag = std::sqrt(a * a + b * b);  // = 3B
        const float j0 = c0[x], j1 = c1[x], j2 = c2[x];
        const float phiC = atan2pCoarse(kSqrt3 * (j1 - j2), 2.f * j0 - j1 - j2);
        cue3Finish(phiF, phiC, mag, periods, scale, minShading, maxResidual, coord[x], mask[x],
                   shading[x]);
    }
}

#if defined(SL_HAVE_AVX2_KERNELS)
// The 3-step sums a = 2·I0 − I1 − I2 and b = √3·(I1 − I2) of 8 pixels from offset o.
__attribute__((target("avx2,fma"), always_inline)) inline void threeStep8(const uchar* f0, const uchar* f1,
                                                                          const uchar* f2, int o, __m256& a,
                                                                          __m256& b) {
    const __m256 i0 = avx2::load8(f0 + o), i1 = avx2::load8(f1 + o), i2 = avx2::load8(f2 + o);
    a = _mm256_sub_ps(_mm256_fmsub_ps(_mm256_set1_ps(2.f), i0, i1), i2);
    b = _mm256_mul_ps(_mm256_set1_ps(kSqrt3), _mm256_sub_ps(i1, i2));
}
// Hand-written AVX2 builds of the two row kernels (see avx2_math.h), same arithmetic; the
// tail takes the scalar body.
#pragma GCC push_options
#pragma GCC optimize("fp-contract=fast")
__attribute__((target("avx2,fma"))) void phaseCue3RowAvx2(const uchar* f0, const uchar* f1, const uchar* f2,
                                                          const uchar* c0, const uchar* c1, const uchar* c2, int n,
                                                          float periods, float scale, float minShading,
                                                          float maxResidual, float* coord, uchar* mask,
                                                          uchar* shading) {
    const __m256 twoPi = _mm256_set1_ps(kTwoPi);
    const __m256 P = _mm256_set1_ps(periods), invTwoPi = _mm256_set1_ps(1.f / kTwoPi);
    const __m256 sc = _mm256_set1_ps(scale), minS = _mm256_set1_ps(minShading);
    const __m256 maxR = _mm256_set1_ps(maxResidual), edge = _mm256_set1_ps(scale * kTwoPi * periods - 0.5f);
    const __m256 half = _mm256_set1_ps(0.5f), absMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    int x = 0;
    constexpr int U = 4;  // 8-pixel blocks per step, statements interleaved (avx2::atan2p8n)
    const uchar* frames[6] = {f0, f1, f2, c0, c1, c2};
    for (; x + 8 * U <= n; x += 8 * U) {
        if ((x & 63) == 0) avx2::prefetchAhead(frames, 6, x);
        __m256 a[U], b[U], ac[U], bc[U], phiF[U], phiC[U];
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            threeStep8(f0, f1, f2, x + 8 * j, a[j], b[j]);
            threeStep8(c0, c1, c2, x + 8 * j, ac[j], bc[j]);
        }
        avx2::atan2p8n<U>(b, a, phiF);
        avx2::atan2p8n<U, true>(bc, ac, phiC);
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            const int o = x + 8 * j;
            const __m256 mag = _mm256_sqrt_ps(_mm256_fmadd_ps(a[j], a[j], _mm256_mul_ps(b[j], b[j])));
            const __m256 est = _mm256_mul_ps(_mm256_fmsub_ps(P, phiC[j], phiF[j]), invTwoPi);
            // round(est) by truncation of a positive argument, as the scalar body
            const __m256 pRound = _mm256_sub_ps(
                _mm256_cvtepi32_ps(_mm256_cvttps_epi32(_mm256_add_ps(_mm256_add_ps(est, half), P))), P);
            const __m256 residual = _mm256_and_ps(absMask, _mm256_mul_ps(_mm256_sub_ps(est, pRound), twoPi));
            const __m256 wrap = _mm256_cmp_ps(pRound, P, _CMP_GE_OQ);
            const __m256 pIdx = _mm256_sub_ps(pRound, _mm256_and_ps(wrap, P));
            const __m256 c = _mm256_mul_ps(_mm256_fmadd_ps(twoPi, pIdx, phiF[j]), sc);
            _mm256_storeu_ps(coord + o, c);
            __m256 ok = _mm256_and_ps(_mm256_cmp_ps(mag, minS, _CMP_GT_OQ), _mm256_cmp_ps(residual, maxR, _CMP_LT_OQ));
            ok = _mm256_and_ps(ok, _mm256_cmp_ps(pIdx, _mm256_setzero_ps(), _CMP_GE_OQ));
            ok = _mm256_and_ps(ok, _mm256_cmp_ps(c, edge, _CMP_LT_OQ));
            avx2::storeMask8(mask + o, ok);
            avx2::storeSat8(shading + o, mag);
        }
    }
    if (x < n)
        phaseCue3RowBody(f0 + x, f1 + x, f2 + x, c0 + x, c1 + x, c2 + x, n - x, periods, scale, minShading,
                         maxResidual, coord + x, mask + x, shading + x);
}

#pragma GCC pop_options
#endif

SL_SIMD_DISPATCH_HAND_AVX2(void, phaseCue3Row,
                 (const uchar* f0, const uchar* f1, const uchar* f2, const uchar* c0, const uchar* c1,
                  const uchar* c2, int n, float periods, float scale, float minShading, float maxResidual,
                  float* coord, uchar* mask, uchar* shading),
                 (f0, f1, f2, c0, c1, c2, n, periods, scale, minShading, maxResidual, coord, mask, shading))

SL_SIMD_INLINE void phase3RowBody(const uchar* __restrict f0, const uchar* __restrict f1, const uchar* __restrict f2,
               int n, float scale, float minShading, float* __restrict coord,
               uchar* __restrict mask, uchar* __restrict shading) {
    const float extent = scale * kTwoPi;
    for (int x = 0; x < n; ++x) {
        const float i0 = f0[x], i1 = f1[x], i2 = f2[x];
        const float a = 2.f * i0 - i1 - i2, b = kSqrt3 * (i1 - i2);
        const float mag = std::sqrt(a * a + b * b);
        const float c = atan2p(b, a) * scale;
        coord[x] = c;
        mask[x] = (mag > minShading) & (c < extent - 0.5f) ? 255 : 0;
        shading[x] = static_cast<uchar>(mag > 255.f ? 255.f : mag + 0.5f);
    }
}
#if defined(SL_HAVE_AVX2_KERNELS)
#pragma GCC push_options
#pragma GCC optimize("fp-contract=fast")
__attribute__((target("avx2,fma"))) void phase3RowAvx2(const uchar* f0, const uchar* f1, const uchar* f2, int n,
                                                       float scale, float minShading, float* coord, uchar* mask,
                                                       uchar* shading) {
    const __m256 sc = _mm256_set1_ps(scale), minS = _mm256_set1_ps(minShading);
    const __m256 edge = _mm256_set1_ps(scale * kTwoPi - 0.5f);
    int x = 0;
    constexpr int U = 4;  // 8-pixel blocks per step, statements interleaved (avx2::atan2p8n)
    const uchar* frames[3] = {f0, f1, f2};
    for (; x + 8 * U <= n; x += 8 * U) {
        if ((x & 63) == 0) avx2::prefetchAhead(frames, 3, x);
        __m256 a[U], b[U], ph[U];
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            threeStep8(f0, f1, f2, x + 8 * j, a[j], b[j]);
        }
        avx2::atan2p8n<U>(b, a, ph);
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            const int o = x + 8 * j;
            const __m256 mag = _mm256_sqrt_ps(_mm256_fmadd_ps(a[j], a[j], _mm256_mul_ps(b[j], b[j])));
            const __m256 c = _mm256_mul_ps(ph[j], sc);
            _mm256_storeu_ps(coord + o, c);
            avx2::storeMask8(mask + o, _mm256_and_ps(_mm256_cmp_ps(mag, minS, _CMP_GT_OQ), _mm256_cmp_ps(c, edge, _CMP_LT_OQ)));
            avx2::storeSat8(shading + o, mag);
        }
    }
    if (x < n) phase3RowBody(f0 + x, f1 + x, f2 + x, n - x, scale, minShading, coord + x, mask + x, shading + x);
}
#pragma GCC pop_options
#endif
SL_SIMD_DISPATCH_HAND_AVX2(void, phase3Row, (const uchar* f0, const uchar* f1, const uchar* f2, int n, float scale, float minShading, float* coord, uchar* mask, uchar* shading), (f0, f1, f2, n, scale, minShading, coord, mask, shading))

// mask = 0 where any of the K rows reads 255: a clipped sample bends the phase by an amount the
// pixel cannot tell (with a third of a 3-step sinusoid clipped, tens of degrees), so the pixel
// is masked rather than triangulated off its surface (an over-exposed scene, a specular
// highlight).
template <int K>
SL_SIMD_INLINE void maskClippedRowT(const uchar* const* rows, int n, uchar* __restrict mask) {
    const uchar* r[K];
    for (int k = 0; k < K; ++k) r[k] = rows[k];
    for (int x = 0; x < n; ++x) {
        uchar m = r[0][x];
        for (int k = 1; k < K; ++k) m = r[k][x] > m ? r[k][x] : m;
        mask[x] = m == 255 ? 0 : mask[x];
    }
}
SL_SIMD_INLINE void maskClippedRowBody(const uchar* const* rows, int count, int n, uchar* mask) {
    if (count == 6) return maskClippedRowT<6>(rows, n, mask);
    maskClippedRowT<3>(rows, n, mask);
}
SL_SIMD_DISPATCH(void, maskClippedRow, (const uchar* const* rows, int count, int n, uchar* mask),
                 (rows, count, n, mask))

// Shading is always computed (it keeps the kernels branch-free); a scratch image receives it
// when the caller does not want it.
cv::Mat* allocate(const cv::Size& s, cv::Mat& coord, cv::Mat& mask, cv::Mat* shading,
                  cv::Mat& scratch) {
    coord.create(s, CV_32F);
    mask.create(s, CV_8U);
    cv::Mat* out = shading ? shading : &scratch;
    out->create(s, CV_8U);
    return out;
}

// ---- Projector gamma (fine phase + cue) ------------------------------------------------------
// See kernels::gammaFromChainConsistency: the pair is a two-group chain, cue then fine, both
// 3-step and both bent.

// Fine and cue phases of about 3000 pixels on a regular grid: lit (3B above the mask
// threshold) and unclipped (a clipped sample bends the phase in another way).
kernels::ChainSample sampleCuePhases(const cv::Mat* f, float minShading) {
    const cv::Size s = f[0].size();
    const int step = std::max(2, static_cast<int>(std::sqrt(s.area() / 3000.0)));
    kernels::ChainSample out(2);
    for (int y = step / 2; y < s.height; y += step) {
        const uchar* r[6];
        for (int k = 0; k < 6; ++k) r[k] = f[k].ptr<uchar>(y);
        for (int x = step / 2; x < s.width; x += step) {
            int hi = 0;
            for (int k = 0; k < 6; ++k) hi = std::max(hi, static_cast<int>(r[k][x]));
            if (hi >= 250) continue;
            const float i0 = r[0][x], i1 = r[1][x], i2 = r[2][x];
            const float a = 2.f * i0 - i1 - i2, b = kSqrt3 * (i1 - i2);
            if (!(std::sqrt(a * a + b * b) > minShading)) continue;
            const float j0 = r[3][x], j1 = r[4][x], j2 = r[5][x];
            out[0].push_back(atan2p(kSqrt3 * (j1 - j2), 2.f * j0 - j1 - j2));
            out[1].push_back(atan2p(b, a));
        }
    }
    return out;
}

}  // namespace

double estimateCueGamma(const cv::Mat* frames, int periods, float minShading) {
    return kernels::gammaFromChainConsistency(sampleCuePhases(frames, minShading), {1.0, 1.0 / periods},
                                              {true, true});
}

namespace {

// The unwrapping of decodePhaseCue3 after both phases were corrected for the projector
// response (γ ≠ 1 only): phiF, phiC in [0, 2π), mag = 3B.
SL_SIMD_INLINE void cue3FinishRowBody(const float* __restrict phiF, const float* __restrict phiC,
                                      const float* __restrict mag, int n, float periods, float scale,
                                      float minShading, float maxResidual, float* __restrict coord,
                                      uchar* __restrict mask, uchar* __restrict shading) {
    for (int x = 0; x < n; ++x)
        cue3Finish(phiF[x], phiC[x], mag[x], periods, scale, minShading, maxResidual, coord[x], mask[x],
                   shading[x]);
}
SL_SIMD_DISPATCH(void, cue3FinishRow,
                 (const float* phiF, const float* phiC, const float* mag, int n, float periods, float scale,
                  float minShading, float maxResidual, float* coord, uchar* mask, uchar* shading),
                 (phiF, phiC, mag, n, periods, scale, minShading, maxResidual, coord, mask, shading))

// Phase and 3B of a 3-step group.
SL_SIMD_INLINE void phaseMag3RowBody(const uchar* __restrict f0, const uchar* __restrict f1,
                                     const uchar* __restrict f2, int n, float* __restrict phase,
                                     float* __restrict mag) {
    for (int x = 0; x < n; ++x) {
        const float i0 = f0[x], i1 = f1[x], i2 = f2[x];
        const float a = 2.f * i0 - i1 - i2, b = kSqrt3 * (i1 - i2);
        phase[x] = atan2p(b, a);
        mag[x] = std::sqrt(a * a + b * b);
    }
}
SL_SIMD_DISPATCH(void, phaseMag3Row,
                 (const uchar* f0, const uchar* f1, const uchar* f2, int n, float* phase, float* mag),
                 (f0, f1, f2, n, phase, mag))

// decodePhaseCue3's row with both phases corrected for the projector response (γ ≠ 1 only;
// scratch rows phiF, phiC, mag, cueMag).
void phaseCue3RowGamma(const uchar* const* f, int n, const kernels::GammaPhaseCorrection& corr,
                       float periods, float scale, float minShading, float maxResidual,
                       float* phiF, float* phiC, float* mag, float* cueMag, float* coord, uchar* mask,
                       uchar* shading) {
    phaseMag3Row(f[0], f[1], f[2], n, phiF, mag);
    phaseMag3Row(f[3], f[4], f[5], n, phiC, cueMag);
    corr.apply(phiF, n);
    corr.apply(phiC, n);
    cue3FinishRow(phiF, phiC, mag, n, periods, scale, minShading, maxResidual, coord, mask, shading);
}
}  // namespace

void decodePhaseCue3(const FrameSequence& frames, int first, const PhaseCue3Params& p,
                     cv::Mat& coord, cv::Mat& mask, cv::Mat* shading) {
    CV_Assert(first >= 0 && first + 6 <= static_cast<int>(frames.size()));
    const cv::Size s = frames[first].size();
    cv::Mat scratch;
    shading = allocate(s, coord, mask, shading, scratch);
    const float periods = static_cast<float>(p.periods);
    const float scale = p.extent / (kTwoPi * periods);
    const cv::Mat* f = &frames[first];
    const double gamma = p.correctGamma ? estimateCueGamma(f, p.periods, p.minShading) : 1.0;
    const kernels::GammaPhaseCorrection& corr = kernels::GammaPhaseCorrection::shared(gamma);
    if (corr.active()) {
        kernels::forRows(s.height, [&](int y0, int y1) {
            kernels::RowScratch rows(4, s.width);
            for (int y = y0; y < y1; ++y) {
                const uchar* r[6];
                for (int k = 0; k < 6; ++k) r[k] = f[k].ptr<uchar>(y);
                phaseCue3RowGamma(r, s.width, corr, periods, scale, p.minShading, p.maxCueResidual,
                                  rows.row(0), rows.row(1), rows.row(2), rows.row(3), coord.ptr<float>(y),
                                  mask.ptr<uchar>(y), shading->ptr<uchar>(y));
                maskClippedRow(r, 6, s.width, mask.ptr<uchar>(y));
            }
        });
        return;
    }
    cv::parallel_for_(cv::Range(0, s.height), [&](const cv::Range& r) {
        for (int y = r.start; y < r.end; ++y) {
            const uchar* rows[6] = {f[0].ptr<uchar>(y), f[1].ptr<uchar>(y), f[2].ptr<uchar>(y),
                                    f[3].ptr<uchar>(y), f[4].ptr<uchar>(y), f[5].ptr<uchar>(y)};
            phaseCue3Row(rows[0], rows[1], rows[2], rows[3], rows[4], rows[5], s.width, periods, scale, p.minShading,
                         p.maxCueResidual, coord.ptr<float>(y), mask.ptr<uchar>(y), shading->ptr<uchar>(y));
            maskClippedRow(rows, 6, s.width, mask.ptr<uchar>(y));
        }
    });
}

void decodePhase3(const FrameSequence& frames, int first, float extent, float minShading,
                  cv::Mat& coord, cv::Mat& mask, cv::Mat* shading, bool wrapGuard) {
    CV_Assert(first >= 0 && first + 3 <= static_cast<int>(frames.size()));
    const cv::Size s = frames[first].size();
    cv::Mat scratch;
    shading = allocate(s, coord, mask, shading, scratch);
    const float scale = extent / kTwoPi;
    const cv::Mat* f = &frames[first];
    const double K = !wrapGuard ? 0.0
                                : kernels::measureWrapNoise(s.height, s.width, extent, [&](int y, float* c, uchar* m,
                                                                                           uchar* a) {
                                      phase3Row(f[0].ptr<uchar>(y), f[1].ptr<uchar>(y), f[2].ptr<uchar>(y), s.width,
                                                scale, minShading, c, m, a);
                                  });
    cv::parallel_for_(cv::Range(0, s.height), [&](const cv::Range& r) {
        for (int y = r.start; y < r.end; ++y) {
            float* c = coord.ptr<float>(y);
            uchar *m = mask.ptr<uchar>(y), *sh = shading->ptr<uchar>(y);
            const uchar* rows[3] = {f[0].ptr<uchar>(y), f[1].ptr<uchar>(y), f[2].ptr<uchar>(y)};
            phase3Row(rows[0], rows[1], rows[2], s.width, scale, minShading, c, m, sh);
            kernels::maskWrapRow(c, sh, extent, K, s.width, m);
            maskClippedRow(rows, 3, s.width, m);
        }
    });
}

}  // namespace sl::pstools
