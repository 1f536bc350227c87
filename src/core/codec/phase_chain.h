// Decoding of a chain of N-step phase groups on one axis, coarsest first: the first group's
// period spans the axis (absolute phase), every following group is unwrapped temporally
// against the coordinate of the one before it, with the consistency test of
// kernels::unwrapRow (true period ratios, no clamping). One fused pass per image row.
// Used by PhaseShift4, PhaseShiftNStep, PhaseShiftN and the hybrid codecs.
#pragma once

#include <vector>

#include "core/codec/axis_codec.h"
#include "core/codec/phase_kernels.h"

namespace sl {

struct PhaseGroup {
    int firstFrame = 0;            // index of the group's first frame in the axis block
    kernels::StepWeights weights;  // one entry per frame of the group
    double period = 0;             // projector px
};

struct PhaseChainOptions {
    int shadingGroup = -1;       // group whose amplitude B gives shading and mask (-1: last)
    float shadingScale = 1.0f;   // shading = sat8(shadingScale · B)
    float minAmplitude = 0.0f;   // mask: B > minAmplitude (grey levels)
    bool maskSaturated = true;   // mask pixels where any frame of the chain reads 255
    // Measure an uncompensated projector γ by the chain's consistency and undo its bend of the
    // 3-step groups' phases (kernels::gammaFromChainConsistency; chains of two or more groups
    // with a 3-step group). A linear projector costs one probe on a ~1500-pixel sample. A
    // single uniform 3- or 4-step group of one period across the axis measures it by the ripple
    // of its bend instead (kernels::correctOnePeriodGamma).
    bool correctGamma = true;
    // A one-period chain (a single group whose period is the axis): mask the pixels that noise
    // could carry across the phase's wrap, which would decode a whole axis away
    // (kernels::measureWrapNoise; the shading must be proportional to B).
    bool wrapGuard = false;
};

AxisMaps decodePhaseChain(const cv::Mat* frames, const std::vector<PhaseGroup>& coarseToFine,
                          const CodecAxis& axis, const PhaseChainOptions& options);

// Patterns of `phaseVector` for every step of an evenly shifted group (δ_k = 2πk/n).
cv::Mat phaseGroupPattern(int step, int steps, double period, int length);

}  // namespace sl
