#include "core/codec/phase_shift_heterodyne.h"

#include "core/codec/avx2_math.h"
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
#endif
SL_SIMD_DISPATCH_HAND_AVX2(void, coarseRow,
                           (const float* p1, const float* p2, const float* p3, float length, int beat12, int n,
                            float* coarse, uchar* mask),
                           (p1, p2, p3, length, beat12, n, coarse, mask))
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
    kernels::forRows(size.height, [&](int r0, int r1) {
        kernels::RowScratch s(5, n);
        float *B = s.row(0), *tmp = s.row(1);
        float* ph[3] = {s.row(2), s.row(3), s.row(4)};
        std::vector<uchar> mxAll(n);
        std::vector<const uchar*> rows(N);
        for (int y = r0; y < r1; ++y) {
            uchar* m = out.mask.ptr<uchar>(y);
            std::fill(m, m + n, uchar(255));
            std::fill(mxAll.begin(), mxAll.end(), uchar(0));
            // The three periods are within 20 % of each other, so the optics pass them with the
            // same modulation: the finest group's amplitude alone decides the mask (in the final
            // pass).
            for (int g = 2; g >= 0; --g) {
                for (int k = 0; k < N; ++k) rows[k] = frames[g * N + k].ptr<uchar>(y);
                // φ2 and φ3 only pick the beat periods (kernels::cuePhaseGroupRow).
                if (g == 0)
                    kernels::phaseGroupRow(rows.data(), w, n, ph[g], B, nullptr, mxAll.data());
                else
                    kernels::cuePhaseGroupRow(rows.data(), w, n, ph[g], mxAll.data());
            }
            coarseRow(ph[0], ph[1], ph[2], L, beat12, n, tmp, m);
            // Finest group, with its amplitude B for mask and shading.
            kernels::unwrapFinishRow(ph[0], tmp, L / per[0], per[0] - 1, B, 10.0f, 1.0f, mxAll.data(), L, n,
                                     out.coord.ptr<float>(y), m, out.shading.ptr<uchar>(y));
        }
    });
    return out;
}

SL_REGISTER_CODEC("PhaseShiftHeterodyne", "3-frequency heterodyne phase shift (70/64/59 periods, 4 steps)",
                  3, false, PhaseShiftHeterodyneEncoder, PhaseShiftHeterodyneDecoder);

}  // namespace sl
