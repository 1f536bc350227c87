#include "core/codec/phase_shift_nstep.h"

#include <cmath>

namespace sl {

cv::Mat PhaseShiftNStepEncoder::axisPattern(int k, const CodecAxis& a) const {
    if (k < kSteps) return phaseGroupPattern(k, kSteps, double(a.length) / kPeriods, a.length);
    return phaseGroupPattern(k - kSteps, 3, a.length, a.length);
}

AxisMaps PhaseShiftNStepDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    using E = PhaseShiftNStepEncoder;
    // The cue, then the fine group; shading sat8(B) and mask B > 20 of the fine group. The
    // chain measures an uncompensated projector γ by its consistency and undoes the cue's bend
    // (a 3-step group aliases the response's 2nd harmonic onto the fundamental), which keeps
    // the period choice right.
    PhaseChainOptions o;
    o.minAmplitude = 20.0f;
    return decodePhaseChain(frames,
                            {{E::kSteps, kernels::StepWeights::uniform(3), double(a.length)},
                             {0, kernels::StepWeights::uniform(E::kSteps), double(a.length) / E::kPeriods}},
                            a, o);
}

SL_REGISTER_CODEC("PhaseShiftNStep", "9-step phase shift, 24 periods, with a 3-step cue", 3, false,
                  PhaseShiftNStepEncoder, PhaseShiftNStepDecoder);

}  // namespace sl
