// PhaseShift4 (spec §1.6): four phase-shifted sinusoids of one period across the axis,
// phaseVector(L, kπ/2, L), decoded by the N-step formula. Single period, so no unwrapping is
// needed, but the depth resolution is that of a one-period code. Direction is honoured
// (the original always encoded horizontally); "both" is the H block, then the V block.
#pragma once

#include "core/codec/phase_chain.h"

namespace sl {

class PhaseShift4Encoder : public AxisEncoder {
public:
    using AxisEncoder::AxisEncoder;

protected:
    int axisPatternCount(const CodecAxis&) const override { return 4; }
    cv::Mat axisPattern(int k, const CodecAxis& a) const override;
};

class PhaseShift4Decoder : public AxisDecoder {
public:
    using AxisDecoder::AxisDecoder;

protected:
    int axisPatternCount(const CodecAxis&) const override { return 4; }
    // up = φ·L/2π; shading = sat8(|F1|) = sat8(2B); mask |F1| > 4, no saturated sample.
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;
};

}  // namespace sl
