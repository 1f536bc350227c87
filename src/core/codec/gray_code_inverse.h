// GrayCodeInverse: every bit plane of the reflected binary (Gray) code, ceil(log2 L) planes
// MSB first, each followed by its inverse, so the bit decision is a comparison of a pattern
// with its complement (independent of albedo, ambient light and projector gamma), and
// sub-pixel stripe-edge localisation: between two camera pixels whose codes differ by one
// column, the zero crossing of (pattern − inverse) of the plane that flips there locates the
// column boundary (code + ½) to a fraction of a camera pixel; the coordinate is then
// interpolated linearly between consecutive edges along the camera row (horizontal) or column
// (vertical). References: Inokuchi, Sato & Matsuda, "Range imaging system for 3-D object
// recognition", ICPR 1984 (Gray-code structured light); Trobina, "Error model of a
// coded-light range sensor", ETH Zürich BIWI-TR-164, 1995 (inverse patterns, sub-pixel edge
// location by zero crossing). The original GrayCode dropped the LSB plane(s) and had no
// sub-pixel step; this codec projects all of them.
#pragma once

#include "core/codec/axis_codec.h"

namespace sl {

class GrayCodeInverseEncoder : public AxisEncoder {
public:
    using AxisEncoder::AxisEncoder;
    static int bitsFor(int length);

protected:
    int axisPatternCount(const CodecAxis& a) const override { return 2 * bitsFor(a.length); }
    cv::Mat axisPattern(int k, const CodecAxis& a) const override;
};

class GrayCodeInverseDecoder : public AxisDecoder {
public:
    using AxisDecoder::AxisDecoder;
    static constexpr int kMinContrast = 12;  // |pattern − inverse|, grey levels

protected:
    int axisPatternCount(const CodecAxis& a) const override {
        return 2 * GrayCodeInverseEncoder::bitsFor(a.length);
    }
    // shading = the largest |pattern − inverse|; mask: at most one plane below kMinContrast
    // (the plane whose edge crosses the pixel), code inside [0, L).
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;
};

}  // namespace sl
