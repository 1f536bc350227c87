// FastRatio (spec §1.16): a flat 128 frame, a flat 255 frame and a linear ramp
// trunc8(c·255/(L−1)). The two flat frames give the per-pixel offset and gain, so the ramp
// value, and hence the coordinate, follows from one ratio. Fixes the original's 16-bit mask
// thresholds (its mask was always empty with 8-bit cameras) and models the pattern levels
// exactly (128 and 255, truncated ramp), instead of assuming 127.5. Resolution is limited to
// L/255 px by the 8-bit ramp.
//
// Projector response: three frames hold three unknowns per pixel (offset, gain, coordinate), so
// a non-linear response cannot be identified, but it can be detected. A linear projector and a
// camera whose black level is not negative give an implied level-0 response
// I1 − 128·(I2 − I1)/127 ≥ 0; an uncompensated gamma γ > 1 pulls the 128 frame down (to 22 %
// of white at γ = 2.2) and makes that value strongly negative (about −0.5 of white). Such pixels
// are masked: under gamma 2.2 FastRatio masks the whole view rather than decoding it up to
// ±40 % of the axis wrong. The slack admits quantisation and noise and lets responses within
// about γ ≈ 1.07 through, whose coordinate error stays below 5 % of the axis.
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
    // Tolerated negative implied dark level: kDarkSlack + kDarkSlackRel · (I2 − I1), grey levels.
    static constexpr float kDarkSlack = 3.0f, kDarkSlackRel = 0.05f;

protected:
    int axisPatternCount(const CodecAxis&) const override { return 3; }
    // shading = I(255 frame); mask: contrast > kMinContrast, white frame not saturated,
    // 0 <= coordinate <= L-1, implied dark level not below −slack (linear response).
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;
};

}  // namespace sl
