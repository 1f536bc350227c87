// The projector γ of a decoder whose phase has no second phase to be checked against: a
// one-period code (PhaseShift3, PhaseShift4, PhaseShift3FastWrap, PhaseShift2p1) or a spatially
// unwrapped one (PhaseShift3Unwrap).
//
// Through an uncompensated response v^γ such a decoder measures θ + b(θ), with b a known
// function of the phase for its formula (kernels::phaseThroughGamma); a smooth surface then
// carries a ripple of a few cycles per fringe. Along the direction in which the phase runs, the
// second difference over d pixels, u(x) − ½(u(x − d) + u(x + d)), keeps the ripple (about
// −½·b''(θ)·Δθ²) and drops the surface's slope. Its least-squares coefficient on the ripple's
// own shape b''(θ) is zero for a linear projector (a surface's curvature is not tied to the
// projector's phase), nonzero through γ > 1 (negative; for four steps, whose bend changes sign
// at γ = 2, positive below it), and zero again once the phase is corrected for the true γ: that
// crossing is the estimate. The shape is read at a neighbouring pixel's phase, whose noise
// does not enter the difference (with the pixel's own phase the product is biased wherever a
// scene's phases are not uniform), and a quadratic in the phase is removed from both first.
//
// A false γ would bend every decode of a linear projector, so γ = 1 is kept unless the ripple
// at γ = 1 is five standard errors from zero, with the error taken over blocks of the image
// (neighbouring samples share the surface's curvature, so they are not independent), and the
// crossing lies in [1.3, 3]: a scene's own curvature and texture can mimic a weak ripple
// (γ = 1.07–1.13 on the real calibration boards), so a milder response is left uncorrected.
// Samples over depth edges, and the dimmest, noisiest ones, are left out first, and the fit
// weighs each block of samples by the inverse of its residual variance. The estimate is biased
// low where one convex object fills much of the view (2.11 for 2.2 in
// PhaseRipple.OnePeriodMaps…), but still removes most of the bend.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "core/codec/phase_kernels.h"

namespace sl::kernels {

struct RippleSample {
    float um, u0, up;  // the phase (cycles, unwrapped) at x − d, x, x + d
    float ref;         // at a neighbour of x across the direction: the phase the shape is read at
    int block;         // image block of x, for the standard error
};

// The crossing (hundredths; 1 when not clearly away from a linear projector), for phases
// measured by `formula`. Fewer than 1000 samples give 1.
double rippleGamma(std::vector<RippleSample> samples, PhaseFormula formula);

// u (cycles, unwrapped: the integer part is kept) corrected for the bend of `corr` in place.
// scratch: n floats.
void bendCorrect(const GammaPhaseCorrection& corr, float* u, int n, float* scratch);

// For a one-period decoder: measures γ on its coordinate map (CV_32F, in [0, length) where
// `mask` is set) and corrects the valid pixels in place. Samples every 8th pixel of lines dense
// enough for about 9000 samples (every 4th to 64th line) along the image axis in which the
// coordinate changes most, d = 32 px; pixels whose neighbours at ±d are a quarter period or
// more apart (a depth edge, the phase's wrap) are left out. Returns the γ found (1: nothing
// changed).
double correctOnePeriodGamma(cv::Mat& coord, const cv::Mat& mask, double length, PhaseFormula formula);

}  // namespace sl::kernels
