#include "core/codec/phase_shift_heterodyne.h"

#include <algorithm>

#include "core/codec/avx2_math.h"
#include "core/codec/avx512_math.h"
#include "core/codec/islands.h"
#include "core/codec/phase_chain.h"
#include "core/error.h"
#include "core/util/simd_dispatch.h"

namespace sl {

namespace {
void check(const PhaseShiftHeterodyneOptions& o) {
    const int* p = o.periods;
    if (o.steps < 3 || !(p[0] > p[1] && p[1] > p[2] && p[2] > 0) || (p[0] - p[1]) - (p[1] - p[2]) != 1)
        throw CodecError("PhaseShiftHeterodyne: need steps >= 3 and periods p1 > p2 > p3 with "
                         "(p1 - p2) - (p2 - p3) = 1");
}
// The coarse chain of one row: the beats φ12 = φ1 − φ2 and φ23 = φ2 − φ3 (mod 2π) have
// p1 − p2 and p2 − p3 periods, their beat φ12 − φ23 exactly one (absolute); φ12 is unwrapped
// against it (kernels::unwrapRow's rule). Writes the coordinate that the finest phase is then
// unwrapped against, and clears the mask where the test fails.
SL_SIMD_INLINE void coarseRowBody(const float* __restrict p1, const float* __restrict p2,
                                  const float* __restrict p3, float length, int beat12, int n,
                                  float* __restrict coarse, uchar* __restrict mask) {
    constexpr float tp = kernels::kTwoPi;
    const float period = length / static_cast<float>(beat12), maxK = static_cast<float>(beat12 - 1);
    for (int i = 0; i < n; ++i) {
        float b12 = p1[i] - p2[i];
        b12 = b12 < 0 ? b12 + tp : b12;
        float b23 = p2[i] - p3[i];
        b23 = b23 < 0 ? b23 + tp : b23;
        float b = b12 - b23;
        b = b < 0 ? b + tp : b;
        // Absolute coordinate in beat-12 periods, then the unwrapped beat-12 phase.
        const float f = b12 * (1.0f / tp);
        const float kr = b * (static_cast<float>(beat12) / tp) - f;
        const float k = kernels::roundNearest(kr);
        const float d = kr - k;
        const bool ok = (d < 0.25f) & (d > -0.25f) & (k >= 0.0f) & (k <= maxK);
        coarse[i] = (f + k) * period;
        mask[i] = ok ? mask[i] : 0;
    }
}
#if defined(SL_HAVE_AVX2_KERNELS)
#pragma GCC push_options
#pragma GCC optimize("fp-contract=fast")
// x + 2π where x < 0.
__attribute__((target("avx2,fma"), always_inline)) inline __m256 wrap8(__m256 x) {
    return _mm256_add_ps(x, _mm256_and_ps(_mm256_cmp_ps(x, _mm256_setzero_ps(), _CMP_LT_OQ),
                                          _mm256_set1_ps(kernels::kTwoPi)));
}
// coarseRowBody in AVX2: four interleaved blocks, the beat-12 unwrapping by avx2::unwrap8 (the
// beat of beats b in beat-12 periods plays the coarse coordinate).
__attribute__((target("avx2,fma"))) void coarseRowAvx2(const float* p1, const float* p2, const float* p3,
                                                       float length, int beat12, int n, float* coarse, uchar* mask) {
    const __m256 inv2pi = _mm256_set1_ps(1.0f / kernels::kTwoPi);
    const __m256 beats = _mm256_set1_ps(static_cast<float>(beat12) / kernels::kTwoPi);
    const __m256 period = _mm256_set1_ps(length / static_cast<float>(beat12));
    const __m256 maxK = _mm256_set1_ps(static_cast<float>(beat12 - 1));
    constexpr int U = 4;
    int i = 0;
    for (; i + 8 * U <= n; i += 8 * U) {
        __m256 ok[U];
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            const int o = i + 8 * j;
            const __m256 a = _mm256_loadu_ps(p1 + o), b = _mm256_loadu_ps(p2 + o), c = _mm256_loadu_ps(p3 + o);
            const __m256 b12 = wrap8(_mm256_sub_ps(a, b));
            const __m256 bb = wrap8(_mm256_sub_ps(b12, wrap8(_mm256_sub_ps(b, c))));
            _mm256_storeu_ps(coarse + o,
                             avx2::unwrap8(_mm256_mul_ps(b12, inv2pi), bb, beats, period, maxK, ok[j]));
        }
        avx2::andMask32(mask + i, ok);
    }
    if (i < n) coarseRowBody(p1 + i, p2 + i, p3 + i, length, beat12, n - i, coarse + i, mask + i);
}
#pragma GCC pop_options
// The same in AVX-512, 16 lanes.
SL_AVX512_BEGIN
SL_AVX512_INLINE __m512 wrap16(__m512 x) {
    return _mm512_mask_add_ps(x, _mm512_cmp_ps_mask(x, _mm512_setzero_ps(), _CMP_LT_OQ), x,
                              _mm512_set1_ps(kernels::kTwoPi));
}
void coarseRowAvx512(const float* p1, const float* p2, const float* p3, float length, int beat12, int n,
                     float* coarse, uchar* mask) {
    const __m512 inv2pi = _mm512_set1_ps(1.0f / kernels::kTwoPi);
    const __m512 beats = _mm512_set1_ps(static_cast<float>(beat12) / kernels::kTwoPi);
    const __m512 period = _mm512_set1_ps(length / static_cast<float>(beat12));
    const __m512 maxK = _mm512_set1_ps(static_cast<float>(beat12 - 1));
    int i = 0;
    for (; i + 64 <= n; i += 64) {
#pragma GCC unroll 4
        for (int j = 0; j < 4; ++j) {
            const int o = i + 16 * j;
            const __m512 a = _mm512_loadu_ps(p1 + o), b = _mm512_loadu_ps(p2 + o), c = _mm512_loadu_ps(p3 + o);
            const __m512 b12 = wrap16(_mm512_sub_ps(a, b));
            const __m512 bb = wrap16(_mm512_sub_ps(b12, wrap16(_mm512_sub_ps(b, c))));
            __mmask16 ok;
            _mm512_storeu_ps(coarse + o, avx512::unwrap16(_mm512_mul_ps(b12, inv2pi), bb, beats, period, maxK, ok));
            avx512::andMask16(mask + o, ok);
        }
    }
    if (i < n) coarseRowBody(p1 + i, p2 + i, p3 + i, length, beat12, n - i, coarse + i, mask + i);
}
SL_AVX512_END
#endif
SL_SIMD_DISPATCH_HAND(void, coarseRow,
                           (const float* p1, const float* p2, const float* p3, float length, int beat12, int n,
                            float* coarse, uchar* mask),
                           (p1, p2, p3, length, beat12, n, coarse, mask))

// The statistic of the residual test (see decodeAxis): q = B²·(r2² + r3²), r_g the wrapped
// difference between φ_g and the phase the unwrapped coordinate predicts for group g.
SL_SIMD_INLINE float residualStat(float u, float p2, float p3, float B, float w2, float w3) {
    constexpr float tp = kernels::kTwoPi, inv = 1.0f / kernels::kTwoPi;
    float r2 = p2 - u * w2, r3 = p3 - u * w3;
    r2 -= tp * kernels::roundNearest(r2 * inv);
    r3 -= tp * kernels::roundNearest(r3 * inv);
    return B * B * (r2 * r2 + r3 * r3);
}
// The amplitude test (see decodeAxis): with b1 = B², b2, b3 the groups' squared amplitudes and
// lim0 = offset + slope·A, min(b) + noiseW·lim0 ≥ ratio2·max(b).
SL_SIMD_INLINE bool amplitudesAgree(float b1, float b2, float b3, float lim0, float ratio2, float noiseW) {
    const float lo = std::min(b1, std::min(b2, b3)), hi = std::max(b1, std::max(b2, b3));
    return lo + noiseW * lim0 >= ratio2 * hi;
}
// mask &= q < offset + slope·A + fixedErr·B² and the amplitude test, on one row.
SL_SIMD_INLINE void residualMaskRowBody(const float* __restrict coord, const float* __restrict p2,
                                        const float* __restrict p3, const float* __restrict B,
                                        const float* __restrict A, const float* __restrict b2,
                                        const float* __restrict b3, float offset, float slope, float w2, float w3,
                                        float fixedErr, float ratio2, float noiseW, int n, uchar* __restrict mask) {
    for (int i = 0; i < n; ++i) {
        const float lim0 = offset + slope * A[i], bb = B[i] * B[i];
        const bool ok = residualStat(coord[i], p2[i], p3[i], B[i], w2, w3) < lim0 + fixedErr * bb &&
                        amplitudesAgree(bb, b2[i], b3[i], lim0, ratio2, noiseW);
        mask[i] = ok ? mask[i] : 0;
    }
}
#if defined(SL_HAVE_AVX2_KERNELS)
// residualMaskRowBody in AVX2, 32 pixels per step.
__attribute__((target("avx2,fma"))) void residualMaskRowAvx2(const float* coord, const float* p2, const float* p3,
                                                            const float* B, const float* A, const float* b2in,
                                                            const float* b3in, float offset, float slope, float w2,
                                                            float w3, float fixedErr, float ratio2, float noiseW,
                                                            int n, uchar* mask) {
    const __m256 vw2 = _mm256_set1_ps(w2), vw3 = _mm256_set1_ps(w3), vfl = _mm256_set1_ps(fixedErr);
    const __m256 vr2 = _mm256_set1_ps(ratio2), vnw = _mm256_set1_ps(noiseW);
    const __m256 off = _mm256_set1_ps(offset), sl = _mm256_set1_ps(slope);
    const __m256 tp = _mm256_set1_ps(kernels::kTwoPi), inv = _mm256_set1_ps(1.0f / kernels::kTwoPi);
    constexpr int R = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
    int i = 0;
    for (; i + 32 <= n; i += 32) {
        __m256 ok[4];
#pragma GCC unroll 4
        for (int j = 0; j < 4; ++j) {
            const int o = i + 8 * j;
            const __m256 u = _mm256_loadu_ps(coord + o), b = _mm256_loadu_ps(B + o);
            __m256 r2 = _mm256_fnmadd_ps(u, vw2, _mm256_loadu_ps(p2 + o));
            __m256 r3 = _mm256_fnmadd_ps(u, vw3, _mm256_loadu_ps(p3 + o));
            r2 = _mm256_fnmadd_ps(tp, _mm256_round_ps(_mm256_mul_ps(r2, inv), R), r2);
            r3 = _mm256_fnmadd_ps(tp, _mm256_round_ps(_mm256_mul_ps(r3, inv), R), r3);
            const __m256 b2 = _mm256_mul_ps(b, b);
            const __m256 q = _mm256_mul_ps(b2, _mm256_fmadd_ps(r2, r2, _mm256_mul_ps(r3, r3)));
            const __m256 lim0 = _mm256_fmadd_ps(sl, _mm256_loadu_ps(A + o), off);
            const __m256 lim = _mm256_fmadd_ps(vfl, b2, lim0);
            const __m256 c2 = _mm256_loadu_ps(b2in + o), c3 = _mm256_loadu_ps(b3in + o);
            const __m256 lo = _mm256_min_ps(b2, _mm256_min_ps(c2, c3)), hi = _mm256_max_ps(b2, _mm256_max_ps(c2, c3));
            const __m256 agree = _mm256_cmp_ps(_mm256_fmadd_ps(vnw, lim0, lo), _mm256_mul_ps(vr2, hi), _CMP_GE_OQ);
            ok[j] = _mm256_and_ps(_mm256_cmp_ps(q, lim, _CMP_LT_OQ), agree);
        }
        avx2::andMask32(mask + i, ok);
    }
    if (i < n)
        residualMaskRowBody(coord + i, p2 + i, p3 + i, B + i, A + i, b2in + i, b3in + i, offset, slope, w2, w3,
                            fixedErr, ratio2, noiseW, n - i, mask + i);
}
SL_AVX512_BEGIN
// residualMaskRowBody in AVX-512, 64 pixels per step.
void residualMaskRowAvx512(const float* coord, const float* p2, const float* p3, const float* B, const float* A,
                           const float* b2in, const float* b3in, float offset, float slope, float w2, float w3,
                           float fixedErr, float ratio2, float noiseW, int n, uchar* mask) {
    const __m512 vw2 = _mm512_set1_ps(w2), vw3 = _mm512_set1_ps(w3), vfl = _mm512_set1_ps(fixedErr);
    const __m512 vr2 = _mm512_set1_ps(ratio2), vnw = _mm512_set1_ps(noiseW);
    const __m512 off = _mm512_set1_ps(offset), sl = _mm512_set1_ps(slope);
    const __m512 tp = _mm512_set1_ps(kernels::kTwoPi), inv = _mm512_set1_ps(1.0f / kernels::kTwoPi);
    constexpr int R = _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC;
    int i = 0;
    for (; i + 64 <= n; i += 64) {
#pragma GCC unroll 4
        for (int j = 0; j < 4; ++j) {
            const int o = i + 16 * j;
            const __m512 u = _mm512_loadu_ps(coord + o), b = _mm512_loadu_ps(B + o);
            __m512 r2 = _mm512_fnmadd_ps(u, vw2, _mm512_loadu_ps(p2 + o));
            __m512 r3 = _mm512_fnmadd_ps(u, vw3, _mm512_loadu_ps(p3 + o));
            r2 = _mm512_fnmadd_ps(tp, _mm512_roundscale_ps(_mm512_mul_ps(r2, inv), R), r2);
            r3 = _mm512_fnmadd_ps(tp, _mm512_roundscale_ps(_mm512_mul_ps(r3, inv), R), r3);
            const __m512 b2 = _mm512_mul_ps(b, b);
            const __m512 q = _mm512_mul_ps(b2, _mm512_fmadd_ps(r2, r2, _mm512_mul_ps(r3, r3)));
            const __m512 lim0 = _mm512_fmadd_ps(sl, _mm512_loadu_ps(A + o), off);
            const __m512 lim = _mm512_fmadd_ps(vfl, b2, lim0);
            const __m512 c2 = _mm512_loadu_ps(b2in + o), c3 = _mm512_loadu_ps(b3in + o);
            const __m512 lo = _mm512_min_ps(b2, _mm512_min_ps(c2, c3)), hi = _mm512_max_ps(b2, _mm512_max_ps(c2, c3));
            const __mmask16 ok = _mm512_cmp_ps_mask(q, lim, _CMP_LT_OQ) &
                                 _mm512_cmp_ps_mask(_mm512_fmadd_ps(vnw, lim0, lo), _mm512_mul_ps(vr2, hi), _CMP_GE_OQ);
            avx512::andMask16(mask + o, ok);
        }
    }
    if (i < n)
        residualMaskRowBody(coord + i, p2 + i, p3 + i, B + i, A + i, b2in + i, b3in + i, offset, slope, w2, w3,
                            fixedErr, ratio2, noiseW, n - i, mask + i);
}
SL_AVX512_END
#endif
SL_SIMD_DISPATCH_HAND(void, residualMaskRow,
                 (const float* coord, const float* p2, const float* p3, const float* B, const float* A,
                  const float* b2, const float* b3, float offset, float slope, float w2, float w3, float fixedErr,
                  float ratio2, float noiseW, int n, uchar* mask),
                 (coord, p2, p3, B, A, b2, b3, offset, slope, w2, w3, fixedErr, ratio2, noiseW, n, mask))
}  // namespace

PhaseShiftHeterodyneEncoder::PhaseShiftHeterodyneEncoder(const CodecParams& p, PhaseShiftHeterodyneOptions o)
    : AxisEncoder(p), o_(o) {
    check(o_);
}
PhaseShiftHeterodyneDecoder::PhaseShiftHeterodyneDecoder(const CodecParams& p, PhaseShiftHeterodyneOptions o)
    : AxisDecoder(p), o_(o) {
    check(o_);
}

cv::Mat PhaseShiftHeterodyneEncoder::axisPattern(int k, const CodecAxis& a) const {
    const int g = k / o_.steps;
    return phaseGroupPattern(k % o_.steps, o_.steps, double(a.length) / o_.periods[g], a.length);
}

AxisMaps PhaseShiftHeterodyneDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const cv::Size size = frames[0].size();
    const int n = size.width, N = o_.steps;
    const kernels::StepWeights w = kernels::StepWeights::uniform(N);
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const int* per = o_.periods;
    const int beat12 = per[0] - per[1];
    const float L = static_cast<float>(a.length);
    const float w2 = kernels::kTwoPi * per[1] / L, w3 = kernels::kTwoPi * per[2] / L;
    // Per-stripe scratch: the three phases, the finest group's amplitude B and mean A, and the
    // other groups' squared amplitudes.
    struct Scratch {
        kernels::RowScratch s;
        float *B, *A, *coarse, *ph[3], *b2[3];
        std::vector<uchar> mx;
        std::vector<const uchar*> rows;
        Scratch(int n, int N) : s(8, n), mx(n), rows(N) {
            B = s.row(0), A = s.row(1), coarse = s.row(2);
            for (int g = 0; g < 3; ++g) ph[g] = s.row(3 + g);
            b2[0] = nullptr, b2[1] = s.row(6), b2[2] = s.row(7);
        }
    };
    // One row up to the residual test.
    auto decodeRow = [&](Scratch& r, int y, float* coord, uchar* m, uchar* shading) {
        std::fill(m, m + n, uchar(255));
        std::fill(r.mx.begin(), r.mx.end(), uchar(0));
        // The three periods are within 20 % of each other, so the optics pass them with the
        // same modulation: the finest group's amplitude alone decides the mask.
        for (int g = 2; g >= 0; --g) {
            for (int k = 0; k < N; ++k) r.rows[k] = frames[g * N + k].ptr<uchar>(y);
            // φ2 and φ3 only pick the beat periods (kernels::cuePhaseGroupRow).
            if (g == 0)
                kernels::phaseGroupRow(r.rows.data(), w, n, r.ph[g], r.B, r.A, r.mx.data());
            else
                kernels::cuePhaseGroupRow(r.rows.data(), w, n, r.ph[g], r.mx.data(), r.b2[g]);
        }
        coarseRow(r.ph[0], r.ph[1], r.ph[2], L, beat12, n, r.coarse, m);
        kernels::unwrapFinishRow(r.ph[0], r.coarse, L / per[0], per[0] - 1, r.B, 10.0f, 1.0f, r.mx.data(), L, n,
                                 coord, m, shading);
    };
    // Residual test. The beat tests bound the phases' disagreement only in beat periods, which
    // magnify their noise 6 to 12 times, so a pixel that sees two surfaces (a depth edge) can
    // pass them with phases that fit neither surface and decode far from both. Once u is
    // known, φ2 and φ3 must match the phases it predicts to within their noise:
    // q = B²·(r2² + r3²) is then about σ²·χ²₂ (σ the grey-level noise), whatever B. Its limit,
    // measured on every 4th pixel of 16 rows spread over the frame, is 13.3 times the median q
    // at the pixel's mean level, which a clean pixel exceeds with probability 1e-4 (χ²₂), plus
    // B²·(0.015 rad)² per phase for the noise-free errors (the cue atan2's 5e-3 rad, pattern
    // quantisation).
    std::vector<std::pair<float, float>> sample;
    sample.reserve(16 * (n / 4 + 1));
    {
        Scratch r(n, N);
        std::vector<float> coord(n);
        std::vector<uchar> m(n), sh(n);
        const int every = std::max(1, size.height / 16);
        for (int y = every / 2; y < size.height; y += every) {
            decodeRow(r, y, coord.data(), m.data(), sh.data());
            for (int i = 0; i < n; i += 4)
                if (m[i]) sample.emplace_back(r.A[i], residualStat(coord[i], r.ph[1][i], r.ph[2][i], r.B[i], w2, w3));
        }
    }
    const kernels::NoiseLimitByMean limit = kernels::NoiseLimitByMean::fromSample(sample, 13.3);
    const float fixedErr = 2 * 0.015f * 0.015f;
    // Amplitude test. One surface shows the three periods (within 20 % of each other) with
    // nearly the same modulation: a lens blur of σ px passes period p with exp(−2π²σ²/p²), so
    // even σ = 4 px (the finest fringe's contrast down to 40 %) keeps the ratio of the weakest
    // group's amplitude to the strongest one above 0.75. A pixel that mixes two surfaces (a
    // blurred depth edge, a fold whose side is seen at grazing angle) sums phasors whose phase
    // differences grow with the frequency, so its groups' amplitudes disagree, and its phases
    // can fall on one of the heterodyne code's near-aliases (1042 px on a 1280 px screen moves
    // the three phases by only 0.02, 0.10 and 0.03 cycles), which the residual test cannot
    // reject where B is small. The test: B_min² + noiseW·lim0 ≥ 0.7²·B_max², lim0 being the
    // residual limit without its fixed part, 13.3 × 0.69σ² = 9.2σ² for grey-level noise σ (the
    // median of σ²/2·χ²₂): noiseW·lim0 = 20σ² keeps a clean pixel at the amplitude threshold
    // (B = 10, σ = 1.5) beyond three standard deviations of both amplitudes.
    const float ratio2 = 0.7f * 0.7f, noiseW = 20.0f / 9.2f;
    // What the per-pixel tests let through at blurred depth edges decodes whole periods off its
    // neighbours, in specks (kernels::IslandFilter): half the finest period separates them.
    kernels::IslandFilter islands(out.coord, out.mask, 0.5f * L / per[0], kernels::kMinIslandArea);
    kernels::forRows(size.height, [&](int r0, int r1) {
        Scratch r(n, N);
        for (int y = r0; y < r1; ++y) {
            uchar* m = out.mask.ptr<uchar>(y);
            float* coord = out.coord.ptr<float>(y);
            decodeRow(r, y, coord, m, out.shading.ptr<uchar>(y));
            residualMaskRow(coord, r.ph[1], r.ph[2], r.B, r.A, r.b2[1], r.b2[2], limit.offset, limit.slope, w2, w3,
                            fixedErr, ratio2, noiseW, n, m);
            islands.addRow(r0, y);
        }
    });
    islands.finish();
    return out;
}

SL_REGISTER_CODEC("PhaseShiftHeterodyne", "3-frequency heterodyne phase shift (70/64/59 periods, 4 steps)",
                  3, false, PhaseShiftHeterodyneEncoder, PhaseShiftHeterodyneDecoder);

}  // namespace sl
