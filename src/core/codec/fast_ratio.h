// FastRatio (spec §1.16): a flat 128 frame, a flat 255 frame and a linear ramp
// trunc8(c·255/(L−1)). The two flat frames give the per-pixel offset and gain, so the ramp
// value, and hence the coordinate, follows from one ratio. Fixes the original's 16-bit mask
// thresholds (its mask was always empty with 8-bit cameras) and models the pattern levels
// exactly (128 and 255, truncated ramp), instead of assuming 127.5. Resolution is limited to
// L/255 px by the 8-bit ramp.
#pragma once

#include "core/codec/axis_codec.h"

namespace sl {

class FastRatioEncoder : public AxisEncoder {
public:
    using AxisEncoder::AxisEncoder;

protected:
    int axisPatternCount(const CodecAxis&) const override { return 3; }
    cv::Mat axisPattern(int k, const CodecAxis& a) const override;
};

class FastRatioDecoder : public AxisDecoder {
public:
    using AxisDecoder::AxisDecoder;
    // Minimum contrast between the flat 255 and flat 128 frames (grey levels, 8-bit camera).
    static constexpr float kMinContrast = 12.0f;

protected:
    int axisPatternCount(const CodecAxis&) const override { return 3; }
    // shading = I(255 frame); mask: contrast > kMinContrast, white frame not saturated,
    // 0 <= coordinate <= L-1.
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;
};

}  // namespace sl
