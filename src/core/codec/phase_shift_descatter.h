// PhaseShiftDescatter (spec §1.11): three 2-D fine patterns, the product of a column carrier
// (16 periods) and a row carrier (period 200 px) shifted together,
//   trunc8(255·(½ + ½·cos(2πc/p − φk)·cos(2πr/200 − φk))), p = W/16, φk = 2πk/3,
// then a 3-step single-period cue. High-frequency 2-D patterns keep global (scattered) light
// in the constant term (Nayar et al., "Fast separation of direct and global components of a
// scene using high frequency illumination", SIGGRAPH 2006).
//
// A decoder that matches this encoder: the product expands to
//   ½cos(a − b) + ½cos(a + b − 2φk),  a = 2πc/p, b = 2πr/200,
// so the 3-step phase measures −(a + b) (the original treated it as a and was wrong), and the
// frames' mean, compared with the cue's mean and amplitude, measures cos(a − b).
//  * Horizontal only: a = (ψ ± acos(cos(a − b)))/2 + mπ. The two signs give a and b swapped,
//    and the 1-period cue alone cannot tell them apart where they lie close. b follows the
//    projector row, so it is smooth over a surface: the decoder learns its field on 16 x 16
//    pixel blocks from every 8th row (first from the pixels whose cue choice is clear, then
//    from those that field decides with a margin), lets the field pick the sign at every pixel
//    and the cue the half period. Masked: sin α < 0.3 (acos ill-conditioned), the field more
//    than 0.05 turns from the chosen candidate, the cue more than 0.15 periods from it, and
//    islands half a period off their surroundings (kernels::IslandFilter over the pixels that
//    pass their own tests). About 18 % of a plane is masked; docs/codecs.md has the errors.
//  * Both directions (the vertical block is the transposed pattern set): the two fine phases
//    ψh = a + 2πr/200 and ψv = 2πr/pv + 2πc/200 form a 2x2 linear system in (c, r), solved
//    exactly after choosing the integer periods with the cues.
//  * Vertical only: the horizontal case transposed.
// Each cue wraps at its screen edge: the one-period codes' wrap guard masks the pixels whose
// coordinate lies within four noise deviations of it (kernels::measureWrapNoise).
// An uncompensated power-law projector response v^γ is fitted per sequence (the fine/cue
// amplitude ratio must not vary with the phase) and undone before decoding (docs/codecs.md).
#pragma once

#include "core/codec/axis_codec.h"

namespace sl {

class PhaseShiftDescatterEncoder : public AxisEncoder {
public:
    using AxisEncoder::AxisEncoder;
    static constexpr double kOtherPeriod = 200.0;
    static constexpr int kPeriods = 16;

protected:
    int axisPatternCount(const CodecAxis&) const override { return 6; }
    cv::Mat axisPattern(int k, const CodecAxis& a) const override;
};

class PhaseShiftDescatterDecoder : public AxisDecoder {
public:
    using AxisDecoder::AxisDecoder;
    DecodedMaps decode(const FrameSequence& frames) const override;

protected:
    int axisPatternCount(const CodecAxis&) const override { return 6; }
    // Single-axis decode; shading = sat8(3B) of the fine frames, mask 3B > 25.
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;
};

}  // namespace sl
