#include "core/codec/phase_shift_2p1.h"
#include "core/util/simd_dispatch.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/codec/phase_chain.h"
#include "core/codec/phase_ripple.h"

namespace sl {

namespace {
// Mean of the truncated sinusoid phaseVector(L, φ0, L) minus the flat level 128, in pattern
// grey levels (about −1.0).
double sinusoidMeanOffset(int length) {
    const cv::Mat r = kernels::phaseRowPattern(length, 0.0, length);
    return cv::mean(r)[0] - 128.0;
}
}  // namespace

cv::Mat PhaseShift2p1Encoder::axisPattern(int k, const CodecAxis& a) const {
    if (k == 0) return kernels::phaseRowPattern(a.length, 0.0, a.length);
    if (k == 1) return kernels::phaseRowPattern(a.length, CV_PI / 2, a.length);
    return cv::Mat(5, 5, CV_8U, cv::Scalar(128));
}

namespace {
// amp8 = sat8(B), for the wrap guard.
SL_SIMD_INLINE void row2p1Body(const uchar* __restrict p1, const uchar* __restrict p2, const uchar* __restrict p3, int n,
            float delta, float scale, float* __restrict u, uchar* __restrict m, uchar* __restrict sh,
            uchar* __restrict amp8) {
    for (int x = 0; x < n; ++x) {
        const float i3 = p3[x];
        float c = p1[x] - i3, s = p2[x] - i3;
        // One fixed-point step: the offset depends on the gain, i.e. on B itself.
        const float off = delta * std::sqrt(c * c + s * s);
        c -= off;
        s -= off;
        const float b = std::sqrt(c * c + s * s);
        u[x] = kernels::atan2p(s, c) * scale;
        amp8[x] = static_cast<uchar>(b > 255.0f ? 255.0f : b);
        const float sv = 2.0f * i3;
        sh[x] = static_cast<uchar>(sv > 255.0f ? 255.0f : sv);
        // The original required 80 < 2·I3 < 254, which masks everything under ambient light;
        // the intent is "not dark, not clipped": the sinusoid's peak I3 + B stays below 255.
        const bool ok = (b > 10.0f) & (i3 + b < 254.0f) & (p1[x] < 255) & (p2[x] < 255);
        m[x] = ok ? 255 : 0;
    }
}
SL_SIMD_DISPATCH(void, row2p1,
                 (const uchar* p1, const uchar* p2, const uchar* p3, int n, float delta, float scale, float* u,
                  uchar* m, uchar* sh, uchar* amp8),
                 (p1, p2, p3, n, delta, scale, u, m, sh, amp8))
}  // namespace

AxisMaps PhaseShift2p1Decoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const cv::Size size = frames[0].size();
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const float scale = a.length / kernels::kTwoPi;
    // Camera offset of the sinusoids = I3 + delta·gain, gain = B/127.5.
    const float delta = static_cast<float>(sinusoidMeanOffset(a.length)) / 127.5f;
    const int n = size.width;
    const float L = static_cast<float>(a.length);
    auto row = [&](int y, float* u, uchar* m, uchar* sh, uchar* amp8) {
        row2p1(frames[0].ptr<uchar>(y), frames[1].ptr<uchar>(y), frames[2].ptr<uchar>(y), n, delta, scale, u, m, sh,
               amp8);
        kernels::maskEdgeRow(u, L, n, m);
    };
    // One period: the wrap guard (kernels::measureWrapNoise) on sat8(B).
    std::vector<uchar> shScratch(n);
    const double K = kernels::measureWrapNoise(size.height, n, L, [&](int y, float* u, uchar* m, uchar* amp8) {
        row(y, u, m, shScratch.data(), amp8);
    });
    kernels::forRows(size.height, [&](int r0, int r1) {
        std::vector<uchar> amp8(n);
        for (int y = r0; y < r1; ++y) {
            float* u = out.coord.ptr<float>(y);
            uchar* m = out.mask.ptr<uchar>(y);
            row(y, u, m, out.shading.ptr<uchar>(y), amp8.data());
            kernels::maskWrapRow(u, amp8.data(), L, K, n, m);
        }
    });
    // An uncompensated projector γ bends the phase: the flat frame is not the sinusoids' mean
    // through it (kernels::correctOnePeriodGamma).
    kernels::correctOnePeriodGamma(out.coord, out.mask, L, kernels::PhaseFormula::TwoPlusOne);
    return out;
}

DecodedMaps PhaseShift2p1Decoder::decodeWithMotion(const FrameSequence& frames,
                                                   const cv::Mat& previousFlat,
                                                   cv::Point2d* shiftOut) const {
    checkFrames(frames);
    FrameSequence f = frames;
    int first = 0;
    cv::Point2d total(0, 0);
    for (size_t axis = 0; axis < codecAxes(params_).size(); ++axis) {
        const cv::Mat& flat = frames[first + 2];
        cv::Point2d shift(0, 0);
        if (!previousFlat.empty() && previousFlat.size() == flat.size()) {
            cv::Mat a32, b32;
            previousFlat.convertTo(a32, CV_32F);
            flat.convertTo(b32, CV_32F);
            shift = cv::phaseCorrelate(a32, b32);
        }
        total = shift;
        // Frames were taken at −2/3 and −1/3 of the way from the previous flat frame to this
        // one; move them forward to the flat frame's time.
        for (int k = 0; k < 2; ++k) {
            const double t = (2 - k) / 3.0;
            const cv::Matx23d M(1, 0, shift.x * t, 0, 1, shift.y * t);
            cv::warpAffine(frames[first + k], f[first + k], M, flat.size(), cv::INTER_LINEAR,
                           cv::BORDER_REPLICATE);
        }
        first += 3;
    }
    if (shiftOut) *shiftOut = total;
    return decode(f);
}

SL_REGISTER_CODEC("PhaseShift2p1", "2+1 phase shift (two sinusoids and a flat frame)", 3, false,
                  PhaseShift2p1Encoder, PhaseShift2p1Decoder);

}  // namespace sl
