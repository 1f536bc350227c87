// PhaseShiftNStep (spec §1.10): 9 fine sinusoids with 24 periods across the axis
// (phaseVector(L, 2πk/9, L/24)), then a 3-step single-period cue. Decoded with the N-step
// weights and temporal unwrapping with the consistency test. Fixes the original's vertical
// scale (it used W instead of H) and its redundant second DFT. An uncompensated projector gamma
// is measured by the chain's consistency and its bend of the 3-step cue undone
// (decodePhaseChain), so it does not break the period choice.
#pragma once

#include "core/codec/phase_chain.h"

namespace sl {

class PhaseShiftNStepEncoder : public AxisEncoder {
public:
    using AxisEncoder::AxisEncoder;
    static constexpr int kSteps = 9, kPeriods = 24;

protected:
    int axisPatternCount(const CodecAxis&) const override { return kSteps + 3; }
    cv::Mat axisPattern(int k, const CodecAxis& a) const override;
};

class PhaseShiftNStepDecoder : public AxisDecoder {
public:
    using AxisDecoder::AxisDecoder;

protected:
    int axisPatternCount(const CodecAxis&) const override { return 12; }
    // shading = sat8(B) of the fine group, mask B > 20.
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;
};

}  // namespace sl
