// PhaseShift3FastWrap (spec §1.8): three 120°-shifted one-period sinusoids (phaseVector, 1 x L),
// decoded without atan2 by the sector intensity ratio of Huang & Zhang, "Fast three-step
// phase-shifting algorithm", Appl. Opt. 45(21), 2006. Fixes of the original: 8-bit frames are
// read as 8-bit (it read them as 16-bit), the scale is one sector = L/6 (it used L/2π), and
// the ratio's non-linearity against sinusoids is corrected exactly: inside a sector the
// ratio r = (mid − min)/(max − min) relates to the phase offset θ by θ = atan(√3·r/(2 − r)),
// evaluated branch-free with the library's polynomial arctangent (error < 2e-5 rad), so the
// sector decoder is as fast as its table-free form allows and as exact as an atan2 decoder.
#pragma once

#include "core/codec/axis_codec.h"

namespace sl {

class PhaseShift3FastWrapEncoder : public AxisEncoder {
public:
    using AxisEncoder::AxisEncoder;

protected:
    int axisPatternCount(const CodecAxis&) const override { return 3; }
    cv::Mat axisPattern(int k, const CodecAxis& a) const override;
};

class PhaseShift3FastWrapDecoder : public AxisDecoder {
public:
    using AxisDecoder::AxisDecoder;
    // Phase offset inside a sector for ratio r in [0, 1]: atan(√3 r / (2 − r)).
    static float sectorPhase(float r);

protected:
    int axisPatternCount(const CodecAxis&) const override { return 3; }
    // shading = max(I0, I1, I2); mask: 15 < max < 255 and max − min > 10.
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;
};

}  // namespace sl
