#include "core/codec/phase_shift_n.h"

#include <cmath>

#include "core/codec/phase_chain.h"
#include "core/error.h"

namespace sl {

std::vector<int> PhaseShiftNEncoder::levels(const PhaseShiftNOptions& o) {
    if (o.steps < 3 || o.periods < 1 || o.periods > 512)
        throw CodecError("PhaseShiftN: need steps >= 3 and 1 <= periods <= 512");
    std::vector<int> l{1};
    if (o.periods > 24) l.push_back(static_cast<int>(std::lround(std::sqrt(double(o.periods)))));
    if (o.periods > 1) l.push_back(o.periods);
    return l;
}

namespace {
int countFor(const PhaseShiftNOptions& o) {
    const auto l = PhaseShiftNEncoder::levels(o);
    return o.periods > 1 ? o.steps + 3 * (static_cast<int>(l.size()) - 1) : o.steps;
}
}  // namespace

PhaseShiftNEncoder::PhaseShiftNEncoder(const CodecParams& p, PhaseShiftNOptions o) : AxisEncoder(p), o_(o) {
    levels(o_);
}
PhaseShiftNDecoder::PhaseShiftNDecoder(const CodecParams& p, PhaseShiftNOptions o) : AxisDecoder(p), o_(o) {
    PhaseShiftNEncoder::levels(o_);
}
int PhaseShiftNEncoder::axisPatternCount(const CodecAxis&) const { return countFor(o_); }
int PhaseShiftNDecoder::axisPatternCount(const CodecAxis&) const { return countFor(o_); }

cv::Mat PhaseShiftNEncoder::axisPattern(int k, const CodecAxis& a) const {
    const auto l = levels(o_);
    if (k < o_.steps) return phaseGroupPattern(k, o_.steps, double(a.length) / o_.periods, a.length);
    k -= o_.steps;
    // Cues after the fine group: finer cue first, single period last.
    const int cue = static_cast<int>(l.size()) - 2 - k / 3;
    return phaseGroupPattern(k % 3, 3, double(a.length) / l[cue], a.length);
}

AxisMaps PhaseShiftNDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const auto l = PhaseShiftNEncoder::levels(o_);
    std::vector<PhaseGroup> g;
    const int cues = static_cast<int>(l.size()) - 1;
    for (int i = 0; i < cues; ++i)  // coarsest first; frames: fine, cue[cues-1] .. cue[0]
        g.push_back({o_.steps + 3 * (cues - 1 - i), kernels::StepWeights::uniform(3), double(a.length) / l[i]});
    g.push_back({0, kernels::StepWeights::uniform(o_.steps), double(a.length) / o_.periods});
    PhaseChainOptions opt;
    opt.minAmplitude = 10.0f;
    return decodePhaseChain(frames, g, a, opt);
}

SL_REGISTER_CODEC("PhaseShiftN", "N-step phase shift, configurable steps and periods (default 8 x 32)", 3,
                  false, PhaseShiftNEncoder, PhaseShiftNDecoder);

}  // namespace sl
