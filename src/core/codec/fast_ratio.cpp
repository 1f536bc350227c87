#include "core/codec/fast_ratio.h"

#include "core/codec/phase_kernels.h"
#include "core/util/simd_dispatch.h"

namespace sl {

cv::Mat FastRatioEncoder::axisPattern(int k, const CodecAxis& a) const {
    if (k == 0) return cv::Mat(1, 1, CV_8U, cv::Scalar(128));
    if (k == 1) return cv::Mat(1, 1, CV_8U, cv::Scalar(255));
    cv::Mat ramp(1, a.length, CV_8U);
    for (int c = 0; c < a.length; ++c)
        ramp.at<uchar>(0, c) = static_cast<uchar>(c * 255.0 / (a.length - 1));
    return ramp;
}

namespace {
// Ramp level v = 128 + 127·(I3 − I1)/(I2 − I1). A truncated level v covers columns
// [v, v+1)·(L−1)/255, whose centre is the best estimate; columns are pixel centres.
SL_SIMD_INLINE void ratioRowBody(const uchar* __restrict i1, const uchar* __restrict i2, const uchar* __restrict i3,
                                 int n, float colPerLevel, float maxCoord, float* __restrict u,
                                 uchar* __restrict m) {
    using D = FastRatioDecoder;
    for (int x = 0; x < n; ++x) {
        const float d = static_cast<float>(i2[x]) - i1[x];
        const float v = 128.0f + 127.0f * (static_cast<float>(i3[x]) - i1[x]) / (d > 0 ? d : 1.0f);
        const float c = (v + 0.5f) * colPerLevel - 0.5f;
        u[x] = c < 0 ? 0 : (c > maxCoord ? maxCoord : c);
        // Level-0 response implied by a linear projector: I(0) = I1 − 128·(I2 − I1)/127.
        // A dark level below zero means the response is not linear (see the header).
        const float dark = (255.0f * i1[x] - 128.0f * i2[x]) / 127.0f;
        const bool linear = dark > -(D::kDarkSlack + D::kDarkSlackRel * d);
        const bool ok = (d > D::kMinContrast) & (i2[x] < 255) & (v > -0.5f) & (v < 255.5f) & linear;
        m[x] = ok ? 255 : 0;
    }
}
SL_SIMD_DISPATCH(void, ratioRow,
                 (const uchar* i1, const uchar* i2, const uchar* i3, int n, float colPerLevel, float maxCoord,
                  float* u, uchar* m),
                 (i1, i2, i3, n, colPerLevel, maxCoord, u, m))
}  // namespace

AxisMaps FastRatioDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const cv::Size size = frames[0].size();
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    frames[1].copyTo(out.shading);
    const int n = size.width;
    const float colPerLevel = (a.length - 1) / 255.0f;
    const float maxCoord = static_cast<float>(a.length - 1);
    kernels::forRows(size.height, [&](int r0, int r1) {
        for (int y = r0; y < r1; ++y)
            ratioRow(frames[0].ptr<uchar>(y), frames[1].ptr<uchar>(y), frames[2].ptr<uchar>(y), n, colPerLevel,
                     maxCoord, out.coord.ptr<float>(y), out.mask.ptr<uchar>(y));
    });
    return out;
}

SL_REGISTER_CODEC("FastRatio", "intensity ratio against flat frames (3 patterns)", 3, false,
                  FastRatioEncoder, FastRatioDecoder);

}  // namespace sl
