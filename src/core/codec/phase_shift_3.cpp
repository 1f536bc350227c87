#include "core/codec/phase_shift_3.h"

#include <opencv2/core/utility.hpp>

#include "core/codec/phase_tools.h"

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

void maskCoordinateJumps(const cv::Mat& coord, float maxJump, cv::Mat& mask) {
    const int w = coord.cols, h = coord.rows;
    cv::Mat out(mask.size(), CV_8U, cv::Scalar(0));
    cv::parallel_for_(cv::Range(1, h - 1), [&](const cv::Range& r) {
        for (int y = r.start; y < r.end; ++y) {
            const float* c = coord.ptr<float>(y);
            const float* cu = coord.ptr<float>(y - 1);
            const float* cd = coord.ptr<float>(y + 1);
            const uchar* m = mask.ptr<uchar>(y);
            uchar* o = out.ptr<uchar>(y);
            for (int x = 1; x < w - 1; ++x) {
                const bool smooth = std::fabs(c[x + 1] - c[x - 1]) < maxJump &&
                                    std::fabs(cd[x] - cu[x]) < maxJump;
                o[x] = (m[x] && smooth) ? 255 : 0;
            }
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
        pstools::decodePhase3(frames, 0, W, kMinShading, out.up, out.mask, &out.shading);
        maskCoordinateJumps(out.up, W / 8.f, out.mask);
        first = 3;
    }
    if (hasVertical(dir())) {
        const float H = static_cast<float>(params_.screenRows);
        cv::Mat maskV;
        pstools::decodePhase3(frames, first, H, kMinShading, out.vp, maskV,
                              first == 0 ? &out.shading : nullptr);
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
