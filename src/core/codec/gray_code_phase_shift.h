// GrayCodePhaseShift: an N-step phase shift with 2^m periods plus m+1 Gray-code planes that
// index half periods ("complementary Gray code"), decoded by the rule of Zhang, Su, Xiang &
// Sun, "3-D shape measurement based on complementary Gray-code light", Opt. Lasers Eng.
// 50(4), 2012 (building on Sansoni, Carocci & Rodella, Appl. Opt. 38(31), 1999):
//   φ ≤ π/2:        k = k2' = ⌊(k2 + 1)/2⌋   (edges of k2' lie mid-period, far from here)
//   π/2 < φ < 3π/2: k = k1 = k2 >> 1         (edges at the period borders, far from here)
//   φ ≥ 3π/2:       k = k2' − 1
// so stripe edges that are blurred or misaligned by up to a quarter period cause no period
// errors. Absolute phase without a cue sequence; bits are decided against the phase frames'
// mean (offset + half the gain), so no all-on/all-off frames are needed.
// Frames per axis: N phase frames, then the m+1 planes MSB first. Defaults N = 4, m = 5.
#pragma once

#include "core/codec/axis_codec.h"

namespace sl {

struct GrayCodePhaseShiftOptions {
    int steps = 4;       // N
    int periodBits = 5;  // m: 2^m periods across the axis
};

class GrayCodePhaseShiftEncoder : public AxisEncoder {
public:
    explicit GrayCodePhaseShiftEncoder(const CodecParams& p, GrayCodePhaseShiftOptions o = {});

protected:
    int axisPatternCount(const CodecAxis&) const override { return o_.steps + o_.periodBits + 1; }
    cv::Mat axisPattern(int k, const CodecAxis& a) const override;

private:
    GrayCodePhaseShiftOptions o_;
};

class GrayCodePhaseShiftDecoder : public AxisDecoder {
public:
    explicit GrayCodePhaseShiftDecoder(const CodecParams& p, GrayCodePhaseShiftOptions o = {});

protected:
    int axisPatternCount(const CodecAxis&) const override { return o_.steps + o_.periodBits + 1; }
    // shading = sat8(B); mask: B > 10, no saturated phase sample.
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;

private:
    GrayCodePhaseShiftOptions o_;
};

}  // namespace sl
