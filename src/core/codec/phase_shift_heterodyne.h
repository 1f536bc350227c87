// PhaseShiftHeterodyne: multi-frequency heterodyne temporal unwrapping (Reich, Ritter &
// Thesing, "White light heterodyne principle for 3D-measurement", Proc. SPIE 3100, 1997;
// frequency choice after Towers, Towers & Jones, "Optimum frequency selection in
// multifrequency interferometry", Opt. Lett. 28(11), 2003; compared in Zuo et al., "Temporal
// phase unwrapping algorithms for fringe projection profilometry", Opt. Lasers Eng. 85, 2016).
// Three N-step groups with 70, 64 and 59 periods across the axis. Their beats φ1−φ2 (6
// periods) and φ2−φ3 (5 periods) beat again to one period, which is absolute; it unwraps the
// 6-period beat, which unwraps the 70-period phase. Every unwrapping step uses the
// consistency test of the shared kernel. Frames per axis: 3·N (default N = 4), finest first.
#pragma once

#include "core/codec/axis_codec.h"

namespace sl {

struct PhaseShiftHeterodyneOptions {
    int steps = 4;
    int periods[3] = {70, 64, 59};  // need (p1 − p2) − (p2 − p3) = 1
};

class PhaseShiftHeterodyneEncoder : public AxisEncoder {
public:
    explicit PhaseShiftHeterodyneEncoder(const CodecParams& p, PhaseShiftHeterodyneOptions o = {});

protected:
    int axisPatternCount(const CodecAxis&) const override { return 3 * o_.steps; }
    cv::Mat axisPattern(int k, const CodecAxis& a) const override;

private:
    PhaseShiftHeterodyneOptions o_;
};

class PhaseShiftHeterodyneDecoder : public AxisDecoder {
public:
    explicit PhaseShiftHeterodyneDecoder(const CodecParams& p, PhaseShiftHeterodyneOptions o = {});

protected:
    int axisPatternCount(const CodecAxis&) const override { return 3 * o_.steps; }
    // shading = sat8(B) of the finest group; mask: every group's B > 10, no saturated sample,
    // both unwrapping steps consistent.
    AxisMaps decodeAxis(const cv::Mat* frames, const CodecAxis& a) const override;

private:
    PhaseShiftHeterodyneOptions o_;
};

}  // namespace sl
