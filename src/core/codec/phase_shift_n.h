// PhaseShiftN: an N-step phase shift with a configurable number of steps and periods, made
// absolute by a short hierarchy of 3-step cues (temporal unwrapping with true period ratios
// and a consistency test at every level; see Zuo et al., "Phase shifting algorithms for fringe
// projection profilometry: a review", Opt. Lasers Eng. 109, 2018, for the N-step estimator and
// its insensitivity to harmonics below N−1). Frames per axis: N fine frames, then, when the
// period count exceeds 24, a 3-step cue with round(√periods) periods, then a 3-step
// single-period cue. Defaults: N = 8, 32 periods (14 frames per axis).
#pragma once

#include <vector>

#include "core/codec/axis_codec.h"

namespace sl {

struct PhaseShiftNOptions {
    int steps = 8;
    int periods = 32;
};

class PhaseShiftNEncoder : public AxisEncoder {
public:
    explicit PhaseShiftNEncoder(const CodecParams& p, PhaseShiftNOptions o = {});
    // Period counts of the groups, coarsest first (1, [√n], n).
    static std::vector<int> levels(const PhaseShiftNOptions& o);

protected:
    int axisPatternCount(const CodecAxis&) const override;
    cv::Mat axisPattern(int k, const CodecAxis& a) const override;

private:
    PhaseShiftNOptions o_;
};

class PhaseShiftNDecoder : public AxisDecoder {
public:
    explicit PhaseShiftNDecoder(const CodecParams& p, PhaseShiftNOptions o = {});

protected:
    int axisPatternCount(const CodecAxis&) const override;
    // shading = sat8(B) of the fine group, mask B > 10, no saturated sample, consistent.
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;

private:
    PhaseShiftNOptions o_;
};

}  // namespace sl
