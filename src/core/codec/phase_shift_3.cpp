#include "core/codec/phase_shift_3.h"

#include <opencv2/core/utility.hpp>

#include "core/codec/phase_ripple.h"
#include "core/codec/phase_tools.h"
#include "core/util/simd_dispatch.h"

namespace sl {

namespace {
// round(255 * 0.5 * (1 + cos(2*pi*i/L - 2*pi*k/3))) for i = 0..L-1, as an L x 1 column.
cv::Mat roundedCosine(int length, int k) {
    cv::Mat v(length, 1, CV_8U);
    for (int i = 0; i < length; ++i) {
        const float c = std::cos(pstools::kTwoPi * static_cast<float>(i) / length -
                                 pstools::kTwoPi * k / 3.f);
        v.at<uchar>(i) = cv::saturate_cast<uchar>(255.f * 0.5f * (1.f + c));
    }
    return v;
}
}  // namespace

PhaseShift3Encoder::PhaseShift3Encoder(const CodecParams& p) : Encoder(p) {
    const int W = p.screenCols, H = p.screenRows;
    if (hasHorizontal(p.dir))
        for (int k = 0; k < 3; ++k)
            patterns_.push_back(cv::repeat(roundedCosine(W, k).t(), H, 1));
    if (hasVertical(p.dir))
        for (int k = 0; k < 3; ++k) patterns_.push_back(cv::repeat(roundedCosine(H, k), 1, W));
}

int PhaseShift3Decoder::numPatterns() const {
    return 3 * ((hasHorizontal(dir()) ? 1 : 0) + (hasVertical(dir()) ? 1 : 0));
}

namespace {
// One row of the jump test: a pixel keeps its mask when neither its horizontal nor its
// vertical central difference exceeds maxJump (branch-free, dispatched).
SL_SIMD_INLINE void jumpRowBody(const float* __restrict c, const float* __restrict cu, const float* __restrict cd,
                                const uchar* __restrict m, float maxJump, int n, uchar* __restrict o) {
    for (int x = 1; x < n - 1; ++x) {
        const bool smooth = (std::fabs(c[x + 1] - c[x - 1]) < maxJump) & (std::fabs(cd[x] - cu[x]) < maxJump);
        o[x] = ((m[x] != 0) & smooth) ? 255 : 0;
    }
}
SL_SIMD_DISPATCH(void, jumpRow,
                 (const float* c, const float* cu, const float* cd, const uchar* m, float maxJump, int n, uchar* o),
                 (c, cu, cd, m, maxJump, n, o))
}  // namespace

void maskCoordinateJumps(const cv::Mat& coord, float maxJump, cv::Mat& mask) {
    const int w = coord.cols, h = coord.rows;
    cv::Mat out(mask.size(), CV_8U);
    // The border rows and columns have no central difference: masked.
    if (h > 0) out.row(0).setTo(0), out.row(h - 1).setTo(0);
    cv::parallel_for_(cv::Range(1, h - 1), [&](const cv::Range& r) {
        for (int y = r.start; y < r.end; ++y) {
            uchar* o = out.ptr<uchar>(y);
            o[0] = 0;
            o[w - 1] = 0;
            jumpRow(coord.ptr<float>(y), coord.ptr<float>(y - 1), coord.ptr<float>(y + 1), mask.ptr<uchar>(y), maxJump,
                    w, o);
        }
    });
    mask = out;
}

DecodedMaps PhaseShift3Decoder::decode(const FrameSequence& frames) const {
    checkFrames(frames);
    DecodedMaps out;
    constexpr float kMinShading = 10.f;  // on 3B, as the original
    int first = 0;
    if (hasHorizontal(dir())) {
        const float W = static_cast<float>(params_.screenCols);
        // One period: with the wrap guard (pixels that noise could carry across the phase's wrap).
        pstools::decodePhase3(frames, 0, W, kMinShading, out.up, out.mask, &out.shading, true);
        kernels::correctOnePeriodGamma(out.up, out.mask, W, kernels::PhaseFormula::ThreeStep);
        maskCoordinateJumps(out.up, W / 8.f, out.mask);
        first = 3;
    }
    if (hasVertical(dir())) {
        const float H = static_cast<float>(params_.screenRows);
        cv::Mat maskV;
        pstools::decodePhase3(frames, first, H, kMinShading, out.vp, maskV,
                              first == 0 ? &out.shading : nullptr, true);
        kernels::correctOnePeriodGamma(out.vp, maskV, H, kernels::PhaseFormula::ThreeStep);
        maskCoordinateJumps(out.vp, H / 8.f, maskV);
        if (out.mask.empty())
            out.mask = maskV;
        else
            cv::bitwise_and(out.mask, maskV, out.mask);
    }
    return out;
}

SL_REGISTER_CODEC("PhaseShift3", "3-step phase shift, one period (ambiguity-free, noisier)", 3,
                  false, PhaseShift3Encoder, PhaseShift3Decoder);

}  // namespace sl
