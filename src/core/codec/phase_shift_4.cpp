#include "core/codec/phase_shift_4.h"

namespace sl {

cv::Mat PhaseShift4Encoder::axisPattern(int k, const CodecAxis& a) const {
    return phaseGroupPattern(k, 4, a.length, a.length);
}

AxisMaps PhaseShift4Decoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    PhaseChainOptions o;
    o.shadingScale = 2.0f;  // |F1| = 2B
    o.minAmplitude = 2.0f;
    o.wrapGuard = true;     // one period (the shading, 2B, is proportional to B)
    return decodePhaseChain(frames, {{0, kernels::StepWeights::uniform(4), double(a.length)}}, a, o);
}

SL_REGISTER_CODEC("PhaseShift4", "4-step phase shift, one period", 3, false, PhaseShift4Encoder,
                  PhaseShift4Decoder);

}  // namespace sl
