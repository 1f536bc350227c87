#include "core/codec/phase_shift_3_fast_wrap.h"

#include <cmath>

#include "core/codec/phase_chain.h"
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
                                    uchar* __restrict sh) {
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
        m[x] = ((mx > 15) & (mx < 255) & (range > 10) & (c < length - 0.5f)) ? 255 : 0;
    }
}
SL_SIMD_DISPATCH(void, fastWrapRow,
                 (const uchar* p0, const uchar* p1, const uchar* p2, int n, float length, float* u, uchar* m,
                  uchar* sh),
                 (p0, p1, p2, n, length, u, m, sh))
}  // namespace

AxisMaps PhaseShift3FastWrapDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const cv::Size size = frames[0].size();
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    kernels::forRows(size.height, [&](int r0, int r1) {
        for (int y = r0; y < r1; ++y)
            fastWrapRow(frames[0].ptr<uchar>(y), frames[1].ptr<uchar>(y), frames[2].ptr<uchar>(y), size.width,
                        static_cast<float>(a.length), out.coord.ptr<float>(y), out.mask.ptr<uchar>(y),
                        out.shading.ptr<uchar>(y));
    });
    return out;
}

SL_REGISTER_CODEC("PhaseShift3FastWrap", "3-step phase shift by sector intensity ratio, one period",
                  3, false, PhaseShift3FastWrapEncoder, PhaseShift3FastWrapDecoder);

}  // namespace sl
