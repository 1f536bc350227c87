// Shared per-pixel machinery of the phase-shift codecs: pattern vectors (spec §1.2), a fast
// atan2 with known accuracy, the fused 3-step + cue kernel with temporal unwrapping and a
// consistency test. Kernels run over row pointers, are written so the compiler vectorises
// them, and are compiled for AVX-512, AVX2 + FMA and baseline x86-64 (picked at run time,
// util/simd_dispatch.h).
#pragma once

#include <cmath>

#include <opencv2/core.hpp>

#include "core/codec/codec.h"
#include "core/codec/phase_kernels.h"

namespace sl::pstools {

using kernels::kPi;
using kernels::kTwoPi;

// Spec §1.2: v(i) = trunc8(255 * 0.5 * (1 + cos(2*pi*i/period - phi0))), i = 0..L-1, computed
// in single precision, returned as an L x 1 CV_8U column (transpose for horizontal patterns).
cv::Mat phaseVector(int length, float phi0, float period);

// atan2(y, x) mapped to [0, 2*pi), max abs error < 2e-5 rad (the shared kernel).
using kernels::atan2p;

// A cheaper atan2 mapped to [0, 2*pi) for cue phases that only select a period: max abs error
// < 5e-3 rad (tested), i.e. < 0.08 rad after multiplication by 16 periods.
inline float atan2pCoarse(float y, float x) {
    const float ax = std::fabs(x), ay = std::fabs(y);
    const float mx = ax > ay ? ax : ay;
    const float mn = ax > ay ? ay : ax;
    const float t = mn / (mx + 1e-30f);
    float r = t * (0.78539816f + 0.2733f * (1.f - t));
    r = ay > ax ? 1.57079632679f - r : r;
    r = x < 0.f ? kPi - r : r;
    r = y < 0.f ? kTwoPi - r : r;
    return r >= kTwoPi ? r - kTwoPi : r;
}

// Parameters of a 3-step fine phase + 3-step single-period cue decode (PhaseShift2x3 family).
struct PhaseCue3Params {
    int periods = 16;          // fine periods across the extent
    float extent = 0;          // W for up, H for vp (projector pixels)
    float minShading = 55.f;   // mask threshold on 3B (the magnitude3 scale of spec §1.2)
    // Consistency limit on |n*phi_cue - phi_fine - 2*pi*P| (radians); spec §7.3 suggests pi/2.
    float maxCueResidual = kPi / 2.f;
    // Measure an uncompensated power-law projector response v^γ on the sequence and undo its
    // phase error before unwrapping (estimateCueGamma); a linear projector costs one probe.
    bool correctGamma = true;
};

// The projector's γ (1 to 3, in hundredths) that makes the fine and cue phases of a sparse
// sample of frames[0..5] most consistent after correcting both for it; 1 unless a γ fits
// clearly better (by three standard errors of the paired residual differences).
double estimateCueGamma(const cv::Mat* frames, int periods, float minShading);

// Decodes frames[first .. first+5] (3 fine, 3 cue) into `coord` (CV_32F, projector pixels)
// and `mask` (CV_8U 0/255). Writes `shading` (CV_8U, sat8(3B) of the fine frames) if non-null.
// Unwrapping: P = round((n*phi_c - phi_f)/2pi) taken modulo n (the cue wraps at the screen
// edge), pixels failing the consistency test are masked, and so are pixels with a clipped
// (255) sample in any of the six frames. With p.correctGamma, both phases are first corrected
// for a measured projector γ (when it is not 1). Parallel over rows.
void decodePhaseCue3(const FrameSequence& frames, int first, const PhaseCue3Params& p,
                     cv::Mat& coord, cv::Mat& mask, cv::Mat* shading);

// Single 3-step phase (one period over `extent`): coord = phi * extent / 2pi, shading = sat8(3B),
// mask = 3B > minShading and no clipped (255) sample; with wrapGuard, also masked where noise
// could carry the phase across its wrap (kernels::measureWrapNoise). Parallel over rows.
void decodePhase3(const FrameSequence& frames, int first, float extent, float minShading,
                  cv::Mat& coord, cv::Mat& mask, cv::Mat* shading, bool wrapGuard = false);

}  // namespace sl::pstools
