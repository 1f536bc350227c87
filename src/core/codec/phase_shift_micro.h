// PhaseShiftMicro (spec §1.13): micro phase shifting after Gupta & Nayar, "Micro Phase
// Shifting", CVPR 2012. Ten pitches p = 75.02, 70.00, … 80.00 px, all close to each other, so
// every frame is a high-frequency pattern (robust to global illumination). Frames 0–2: three
// shifts of the first pitch (cos(2πc/p0 + 2πk/3)); frames 3–11: one frame for each other pitch,
// sign-alternating. The decoder gets A, B·cos θ0, B·sin θ0 from frames 0–2 and cos θi from the
// others, then finds the period index: the candidates are the columns c0 + k·p0 with the
// measured θ0, scored against tabulated cos(2πc/pi) for all nine pitches (a ~25-candidate
// search per pixel instead of the original's search over every column), and the coordinate is
// (θ0/2π + k)·p0 with the true pitch (the original truncated W/p0 to an integer, a 1.3 % scale
// error). Writes no files. Works along either axis; "both" is H block then V block.
// An uncompensated power-law projector response v^γ is fitted per sequence by the match
// residual and undone before the search (see docs/codecs.md, "Projector gamma").
#pragma once

#include "core/codec/axis_codec.h"

namespace sl {

class PhaseShiftMicroEncoder : public AxisEncoder {
public:
    using AxisEncoder::AxisEncoder;
    static const double kPitches[10];

protected:
    int axisPatternCount(const CodecAxis&) const override { return 12; }
    cv::Mat axisPattern(int k, const CodecAxis& a) const override;
};

class PhaseShiftMicroDecoder : public AxisDecoder {
public:
    using AxisDecoder::AxisDecoder;

protected:
    int axisPatternCount(const CodecAxis&) const override { return 12; }
    // shading = sat8(2B); mask: 2B > 20, no saturated sample, match residual small.
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;
};

}  // namespace sl
