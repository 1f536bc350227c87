// PhaseShiftMicro (spec §1.13): micro phase shifting after Gupta & Nayar, "Micro Phase
// Shifting", CVPR 2012. Ten pitches p = 75.02, 70.00, … 80.00 px, all close to each other, so
// every frame is a high-frequency pattern (robust to global illumination). Frames 0–2: three
// shifts of the first pitch (cos(2πc/p0 + 2πk/3)); frames 3–11: one frame for each other pitch,
// sign-alternating. The decoder gets A, B, θ0 from frames 0–2, then the period index: the
// candidates are the columns c0 + k·p0 with the measured θ0 (k = −1 … ⌈L/p0⌉), scored by the
// maximum-likelihood fit of offset and gain to all twelve frames (tabulated per θ0 bin; ~27
// candidates per pixel instead of the original's search over every column); a likelihood
// margin over the runner-up, against a noise model fitted per sequence, masks ambiguous
// pixels. One Gauss–Newton step of the twelve-frame sinusoid model then refines the coordinate
// with every frame. The true pitch is used (the original truncated W/p0 to an integer, a 1.3 %
// scale error). Writes no files. Works along either axis; "both" is H block then V block.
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
    // shading = sat8(2B); mask: 2B > 20, no saturated sample, match residual small, likelihood
    // margin over the runner-up period, refinement step < 2 px, coordinate on the screen.
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;
};

}  // namespace sl
