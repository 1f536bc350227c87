#include "core/codec/phase_shift_3_fast_wrap.h"

#include "core/codec/avx2_math.h"

#include <cmath>

#include "core/codec/phase_chain.h"
#include "core/codec/phase_ripple.h"
#include "core/util/simd_dispatch.h"

namespace sl {

cv::Mat PhaseShift3FastWrapEncoder::axisPattern(int k, const CodecAxis& a) const {
    return phaseGroupPattern(k, 3, a.length, a.length);
}

float PhaseShift3FastWrapDecoder::sectorPhase(float r) {
    return std::atan(1.7320508f * r / (2.0f - r));
}

namespace {
// One row, branch-free so that it vectorises: the 60° sector from the order of the three
// samples (ties go to the later branch, which is continuous there: r = 0 or 1 at sector
// borders), then θ = base + sign·g(r) with the ratio r = (mid − min)/(max − min) and its exact
// linearisation g(r) = atan(√3·r/(2 − r)) = atan2(√3·(mid − min), 2·(max − min) − (mid − min)),
// evaluated with the polynomial atan2 (no table, no division by a zero range).
SL_SIMD_INLINE void fastWrapRowBody(const uchar* __restrict p0, const uchar* __restrict p1, const uchar* __restrict p2,
                                    int n, float length, float* __restrict u, uchar* __restrict m,
                                    uchar* __restrict sh, uchar* __restrict rg) {
    constexpr float third = 2.0943951f;  // 2π/3
    const float scale = length / kernels::kTwoPi;
    for (int x = 0; x < n; ++x) {
        const int f0 = p0[x], f1 = p1[x], f2 = p2[x];
        const bool s0 = (f0 > f1) & (f1 >= f2), s1 = (f1 >= f0) & (f0 > f2), s2 = (f1 > f2) & (f2 >= f0),
                   s3 = (f2 >= f1) & (f1 > f0), s4 = (f2 > f0) & (f0 >= f1);
        const int mx = f0 > f1 ? (f0 > f2 ? f0 : f2) : (f1 > f2 ? f1 : f2);
        const int mn = f0 < f1 ? (f0 < f2 ? f0 : f2) : (f1 < f2 ? f1 : f2);
        const int md = f0 + f1 + f2 - mx - mn;
        const float base = s0 ? 0.f : (s1 | s2) ? third : (s3 | s4) ? 2 * third : 3 * third;
        const float sign = (s0 | s2 | s4) ? 1.f : -1.f;
        const int range = mx - mn, rise = md - mn;
        const float g = kernels::atan2p(1.7320508f * static_cast<float>(rise), static_cast<float>(2 * range - rise));
        float theta = base + sign * g;
        theta = theta >= kernels::kTwoPi ? theta - kernels::kTwoPi : theta;
        const float c = theta * scale;
        u[x] = c;
        sh[x] = static_cast<uchar>(mx);
        rg[x] = static_cast<uchar>(range);
        m[x] = ((mx > 15) & (mx < 255) & (range > 10) & (c < length - 0.5f)) ? 255 : 0;
    }
}
#if defined(SL_HAVE_AVX2_KERNELS)
#pragma GCC push_options
#pragma GCC optimize("fp-contract=fast")
// fastWrapRowBody in AVX2: four interleaved 8-pixel blocks per step (avx2::atan2p8n), the
// sectors as float compare masks, the shading as the byte maximum.
__attribute__((target("avx2,fma"))) void fastWrapRowAvx2(const uchar* p0, const uchar* p1, const uchar* p2, int n,
                                                         float length, float* u, uchar* m, uchar* sh,
                                                         uchar* rg) {
    constexpr float third = 2.0943951f;  // 2π/3
    const __m256 scale = _mm256_set1_ps(length / kernels::kTwoPi), edge = _mm256_set1_ps(length - 0.5f);
    const __m256 twoPi = _mm256_set1_ps(kernels::kTwoPi), sq3 = _mm256_set1_ps(1.7320508f);
    int x = 0;
    constexpr int U = 4;
    for (; x + 8 * U <= n; x += 8 * U) {
        __m256 yv[U], xv[U], g[U], base[U], sign[U], mx[U], range[U];
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            const int o = x + 8 * j;
            const __m256 f0 = avx2::load8(p0 + o), f1 = avx2::load8(p1 + o), f2 = avx2::load8(p2 + o);
            const __m256 s0 = _mm256_and_ps(_mm256_cmp_ps(f0, f1, _CMP_GT_OQ), _mm256_cmp_ps(f1, f2, _CMP_GE_OQ));
            const __m256 s1 = _mm256_and_ps(_mm256_cmp_ps(f1, f0, _CMP_GE_OQ), _mm256_cmp_ps(f0, f2, _CMP_GT_OQ));
            const __m256 s2 = _mm256_and_ps(_mm256_cmp_ps(f1, f2, _CMP_GT_OQ), _mm256_cmp_ps(f2, f0, _CMP_GE_OQ));
            const __m256 s3 = _mm256_and_ps(_mm256_cmp_ps(f2, f1, _CMP_GE_OQ), _mm256_cmp_ps(f1, f0, _CMP_GT_OQ));
            const __m256 s4 = _mm256_and_ps(_mm256_cmp_ps(f2, f0, _CMP_GT_OQ), _mm256_cmp_ps(f0, f1, _CMP_GE_OQ));
            mx[j] = _mm256_max_ps(f0, _mm256_max_ps(f1, f2));
            const __m256 mn = _mm256_min_ps(f0, _mm256_min_ps(f1, f2));
            const __m256 md = _mm256_sub_ps(_mm256_sub_ps(_mm256_add_ps(_mm256_add_ps(f0, f1), f2), mx[j]), mn);
            __m256 b = _mm256_set1_ps(3 * third);
            b = _mm256_blendv_ps(b, _mm256_set1_ps(2 * third), _mm256_or_ps(s3, s4));
            b = _mm256_blendv_ps(b, _mm256_set1_ps(third), _mm256_or_ps(s1, s2));
            base[j] = _mm256_andnot_ps(s0, b);
            sign[j] = _mm256_blendv_ps(_mm256_set1_ps(-1.f), _mm256_set1_ps(1.f), _mm256_or_ps(_mm256_or_ps(s0, s2), s4));
            range[j] = _mm256_sub_ps(mx[j], mn);
            const __m256 rise = _mm256_sub_ps(md, mn);
            yv[j] = _mm256_mul_ps(sq3, rise);
            xv[j] = _mm256_fmsub_ps(_mm256_set1_ps(2.f), range[j], rise);
        }
        avx2::atan2p8n<U>(yv, xv, g);
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            const int o = x + 8 * j;
            __m256 theta = _mm256_fmadd_ps(sign[j], g[j], base[j]);
            theta = _mm256_sub_ps(theta, _mm256_and_ps(_mm256_cmp_ps(theta, twoPi, _CMP_GE_OQ), twoPi));
            const __m256 c = _mm256_mul_ps(theta, scale);
            _mm256_storeu_ps(u + o, c);
            const __m128i b0 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p0 + o));
            const __m128i b1 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p1 + o));
            const __m128i b2 = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p2 + o));
            const __m128i hi = _mm_max_epu8(b0, _mm_max_epu8(b1, b2)), lo = _mm_min_epu8(b0, _mm_min_epu8(b1, b2));
            _mm_storel_epi64(reinterpret_cast<__m128i*>(sh + o), hi);
            _mm_storel_epi64(reinterpret_cast<__m128i*>(rg + o), _mm_sub_epi8(hi, lo));
            __m256 ok = _mm256_and_ps(_mm256_cmp_ps(mx[j], _mm256_set1_ps(15.f), _CMP_GT_OQ),
                                      _mm256_cmp_ps(mx[j], _mm256_set1_ps(255.f), _CMP_LT_OQ));
            ok = _mm256_and_ps(ok, _mm256_and_ps(_mm256_cmp_ps(range[j], _mm256_set1_ps(10.f), _CMP_GT_OQ),
                                                 _mm256_cmp_ps(c, edge, _CMP_LT_OQ)));
            avx2::storeMask8(m + o, ok);
        }
    }
    if (x < n) fastWrapRowBody(p0 + x, p1 + x, p2 + x, n - x, length, u + x, m + x, sh + x, rg + x);
}
#pragma GCC pop_options
#endif
SL_SIMD_DISPATCH_HAND_AVX2(void, fastWrapRow,
                           (const uchar* p0, const uchar* p1, const uchar* p2, int n, float length, float* u,
                            uchar* m, uchar* sh, uchar* rg),
                           (p0, p1, p2, n, length, u, m, sh, rg))
}  // namespace

AxisMaps PhaseShift3FastWrapDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const cv::Size size = frames[0].size();
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const int n = size.width;
    const float L = static_cast<float>(a.length);
    // One period: the wrap guard (kernels::measureWrapNoise) on the range of the three samples,
    // which is proportional to B.
    std::vector<uchar> shScratch(n);
    const double K = kernels::measureWrapNoise(size.height, n, L, [&](int y, float* c, uchar* m, uchar* rg) {
        fastWrapRow(frames[0].ptr<uchar>(y), frames[1].ptr<uchar>(y), frames[2].ptr<uchar>(y), n, L, c, m,
                    shScratch.data(), rg);
    });
    kernels::forRows(size.height, [&](int r0, int r1) {
        std::vector<uchar> range(n);
        for (int y = r0; y < r1; ++y) {
            float* c = out.coord.ptr<float>(y);
            uchar* m = out.mask.ptr<uchar>(y);
            fastWrapRow(frames[0].ptr<uchar>(y), frames[1].ptr<uchar>(y), frames[2].ptr<uchar>(y), n, L, c, m,
                        out.shading.ptr<uchar>(y), range.data());
            kernels::maskWrapRow(c, range.data(), L, K, n, m);
        }
    });
    // An uncompensated projector γ bends the ratio's phase (kernels::correctOnePeriodGamma).
    kernels::correctOnePeriodGamma(out.coord, out.mask, L, kernels::PhaseFormula::SectorRatio);
    return out;
}

SL_REGISTER_CODEC("PhaseShift3FastWrap", "3-step phase shift by sector intensity ratio, one period",
                  3, false, PhaseShift3FastWrapEncoder, PhaseShift3FastWrapDecoder);

}  // namespace sl
