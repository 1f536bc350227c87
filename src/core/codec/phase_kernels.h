// Per-pixel building blocks shared by the phase-shift, Gray-code and hybrid codecs: N-step
// phase from precomputed cos/sin weights, a polynomial atan2 of known accuracy, temporal
// unwrapping with a consistency test, modulation/saturation masks and Gray-code bit planes.
// Everything works on one image row at a time (raw pointers, no allocation, branch-free inner
// loops the compiler vectorises), so that a codec can fuse its steps per row inside one
// cv::parallel_for_ and never stream a full float image more than once.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>

#include "core/util/simd_dispatch.h"

// Every row function is compiled for AVX-512, AVX2 + FMA and baseline x86-64 and picked at run
// time (SL_SIMD_DISPATCH, core/util/simd_dispatch.h).

namespace sl::kernels {

constexpr float kPi = 3.14159265358979f;
constexpr float kTwoPi = 6.28318530717959f;

// atan2(y, x) mapped to [0, 2π), branch-free. Maximum error 2.2e-6 rad measured, below 2e-5 (in
// tests/codecs/test_phase_kernels.cpp against std::atan2 over the full circle).
SL_SIMD_INLINE float atan2p(float y, float x) {
    const float ax = std::fabs(x), ay = std::fabs(y);
    const float mx = ax > ay ? ax : ay;
    const float mn = ax > ay ? ay : ax;
    const float t = mn / (mx + 1e-30f);
    const float s = t * t;
    // Minimax polynomial for atan on [0, 1].
    float r = ((((-0.0117212f * s + 0.05265332f) * s - 0.11643287f) * s + 0.19354346f) * s -
               0.33262347f) * s * t + 0.99997726f * t;
    r = ay > ax ? 1.57079632679f - r : r;
    r = x < 0.f ? kPi - r : r;
    r = y < 0.f ? kTwoPi - r : r;
    return r >= kTwoPi ? r - kTwoPi : r;
}

// Round to nearest (halves away from zero) with plain SSE2 conversions, so loops using it
// vectorise without SSE4.1; |x| < 2^31.
SL_SIMD_INLINE float roundNearest(float x) {
    return static_cast<float>(static_cast<int>(x + (x >= 0 ? 0.5f : -0.5f)));
}

// Weights of one N-step group whose frame k carries I_k = A + B·cos(φ − δ_k).
// Then S = Σ I_k sin δ_k = (N/2)·B·sin φ and C = Σ I_k cos δ_k = (N/2)·B·cos φ for evenly
// spread shifts; for other shift sets the 3x3 least-squares inverse is folded into the weights,
// so S and C keep that meaning.
struct StepWeights {
    std::vector<float> c, s, a;  // per frame: cos weight, sin weight, mean weight
    float ampScale = 1;          // B = ampScale · hypot(S, C)
    int size() const { return static_cast<int>(c.size()); }

    // δ_k = phi0 + sign·2πk/N.
    static StepWeights uniform(int n, double phi0 = 0.0, int sign = +1);
    // Arbitrary shifts (at least 3 distinct ones): least-squares fit of A, B cos φ, B sin φ.
    static StepWeights fromShifts(const std::vector<double>& deltas);
};

// One N-step group on a row: S, C and the mean A (any output may be null); `maxOut` gets the
// per-pixel maximum sample (for saturation tests), also optional.
void accumulateRow(const uchar* const* rows, const StepWeights& w, int n, float* S, float* C,
                   float* mean, uchar* maxOut);

// phase = atan2p(S, C) in [0, 2π); amp = B (optional).
void phaseRow(const float* S, const float* C, float ampScale, int n, float* phase, float* amp);

// One N-step group on a row in a single fused pass (the sums never leave registers): phase in
// [0, 2π), amplitude B = ampScale·hypot(S, C) and mean A (each optional), and
// maxInOut = max(maxInOut, every sample of the group) (optional; the caller initialises it, so
// several groups can share one saturation record). Specialised for the common group sizes
// (3, 4, 5, 6, 8, 9, 12 steps); other sizes take accumulateRow + phaseRow.
void phaseGroupRow(const uchar* const* rows, const StepWeights& w, int n, float* phase, float* amp,
                   float* mean, uchar* maxInOut);

// phaseGroupRow's phase for a cue group, whose phase only selects the period of a finer group:
// the error stays below 5e-3 rad (3.8e-3 measured; the AVX2 build uses the coarse atan2, a
// third cheaper, the others the exact one). A cue of ratio R to the next group moves that
// group's consistency test by at most R·8e-4 periods of its quarter-period margin.
// ampSq (optional) gets the squared amplitude B² (no square root: it is only compared).
void cuePhaseGroupRow(const uchar* const* rows, const StepWeights& w, int n, float* phase, uchar* maxInOut,
                      float* ampSq = nullptr);

// The end of a temporal chain in one pass: unwrapRow of `phase` (period `period`, 0 ≤ k ≤ maxK)
// against `coarse` (null: no unwrapping, coord = phase·period/2π), then mask &= amp > minAmp, maxSample < 255 and coord < length − 0.5
// (maskEdgeRow); shading = sat8(shadingScale·amp). Writes coord and shading; ANDs into mask.
void unwrapFinishRow(const float* phase, const float* coarse, float period, int maxK, const float* amp,
                     float minAmp, float shadingScale, const uchar* maxSample, float length, int n,
                     float* coord, uchar* mask, uchar* shading);

// Temporal unwrapping of a fine phase (period `period` px) against a coarse absolute coordinate
// (px) of the same axis: k = round(coarse/period − φ/2π). The pixel keeps its mask only when
// the coarse estimate lies within a quarter period of the unwrapped value (the consistency test
// |n·φc − φf − 2πk| < π/2) and 0 ≤ k ≤ maxK. Writes the absolute coordinate in px.
void unwrapRow(const float* phase, const float* coarse, float period, int maxK, int n, float* out,
               uchar* mask);

// Projector pixels cover [−0.5, L − 0.5). A periodic code reads the left half of pixel 0 as
// L − 0.5 … L, where noise near the right edge also lands: such values are ambiguous, so
// mask &= (coord < L − 0.5).
void maskEdgeRow(const float* coord, float length, int n, uchar* mask);

// The wrap guard of a one-period code. Its phase is periodic over the whole axis, so column 0
// and column L share a phase: where noise carries a pixel's phase across that point it decodes
// a whole axis away (a pixel seeing column L − 3 decodes near 0). With B a pixel's amplitude
// and σ_c its coordinate noise, σ_c·B = K is the same for every pixel of a sequence (grey-level
// noise times the code's gain), and measureWrapNoise measures it from the sequence itself: on
// every 16th row, decoded ahead by `decodeRow(y, coord, mask, amp)` (amp: a CV_8U value
// proportional to B, such as a codec's shading; any fixed scale, it cancels), the second
// difference of the coordinate (every 8th pixel whose row neighbours are valid, the difference
// taken modulo L) is 6σ_c² in variance where the surface is smooth, so
// K = median(|d2|·amp) / (0.6745·√6), robust to edges. The noise is measured on unsaturated
// pixels (all of them if fewer than 100 are; a saturated value only widens a bright pixel's
// small margin). Returns 0 when fewer than 100 samples exist: then nothing is masked.
double measureWrapNoise(int rows, int cols, float length,
                        const std::function<void(int, float*, uchar*, uchar*)>& decodeRow);
// One row of the guard: every valid pixel within 4σ_c = 4K/amp of the wrap
// (min(c, L − c) < 4K/amp, and within L/4) is masked.
void maskWrapRow(const float* coord, const uchar* amp, float length, double K, int n, uchar* mask);


// A limit for a per-pixel consistency statistic whose spread is set by the camera noise, which
// grows with the pixel's mean level A (shot noise): from a sample of (A, q) over mostly clean
// pixels, the median of q in eight A-quantile bins times `factor`, fitted by offset + slope·A
// with both ≥ 0 (read noise plus shot noise). Linear in the sample size. Fewer than 400
// samples give no limit (+inf), so tiny frames are never masked by it.
struct NoiseLimitByMean {
    float offset = std::numeric_limits<float>::infinity(), slope = 0;
    float at(float mean) const { return offset + slope * mean; }
    static NoiseLimitByMean fromSample(const std::vector<std::pair<float, float>>& sample, double factor);
};

// Gray-code helpers.
inline uint32_t grayEncode(uint32_t b) { return b ^ (b >> 1); }
inline uint32_t grayDecode(uint32_t g) {
    g ^= g >> 1;
    g ^= g >> 2;
    g ^= g >> 4;
    g ^= g >> 8;
    g ^= g >> 16;
    return g;
}
// The binary code of `count` Gray bit planes (most significant first) on a row, bit = frame >
// reference (e.g. the mean of a phase-shift group, ≥ 0). With `unsure` (and amp ≥ 0):
// unsure = −(the number of planes with ⌊reference − h⌋ < frame ≤ ⌊reference + h⌋),
// h = halfScale·amp, i.e. of the bits decided within h of their level.
void grayCodeRow(const uchar* const* planes, int count, const float* reference, const float* amp, float halfScale,
                 int n, uint16_t* code, int16_t* unsure);

// 16 pixels in 16-bit lanes, for the bit-plane kernels. GCC vector types, so every dispatched
// build uses its own register width; signed lanes, whose compares and shifts SSE2 and AVX2 have.
typedef uint8_t U8x16 __attribute__((vector_size(16)));
typedef int16_t I16x16 __attribute__((vector_size(32)));
typedef int16_t I16x8 __attribute__((vector_size(16)));
typedef int32_t I32x8 __attribute__((vector_size(32)));
typedef float F32x8 __attribute__((vector_size(32)));
// By reference: a vector return type would change the baseline build's ABI (-Wpsabi).
SL_SIMD_INLINE void load16(const uchar* p, I16x16& out) {
    U8x16 v;
    std::memcpy(&v, p, sizeof v);
    out = __builtin_convertvector(v, I16x16);
}
// Appends one bit: g = (g << 1) | (a > mid), from the sign of mid − a (|a|, |mid| < 2^14).
SL_SIMD_INLINE void appendBit(I16x16& g, const I16x16& a, const I16x16& mid) {
    g = (g << 1) | (((mid - a) >> 15) & 1);
}
SL_SIMD_INLINE void grayDecode16(I16x16& g) {
    g ^= g >> 1;
    g ^= g >> 2;
    g ^= g >> 4;
    g ^= g >> 8;
}

// The sinusoid of SLStudio's `phaseVector` (spec §1.2): v(i) = trunc8(255·½(1 + cos(2πi/p − φ0))),
// evaluated in single precision, as a 1 x length CV_8U row.
cv::Mat phaseRowPattern(int length, double phi0, double period);

// Runs fn(rowBegin, rowEnd) over row stripes with cv::parallel_for_ (honours
// cv::setNumThreads). Stripes are at least 16 rows to keep per-stripe buffers cheap.
void forRows(int rows, const std::function<void(int, int)>& fn);

// Per-stripe scratch: `count` float rows of `n` values each.
struct RowScratch {
    RowScratch(int count, int n) : buf(static_cast<size_t>(count) * n), n_(n) {}
    float* row(int i) { return buf.data() + static_cast<size_t>(i) * n_; }
    std::vector<float> buf;
    int n_;
};

// Power-law projector response v^γ seen by a 3-step phase shift of a full-contrast sinusoid
// ½ + ½cos(θ − φk) (shifts 0, 2π/3, 4π/3 in any order): the measured phase and modulation depth
// (amplitude / mean) at true phase θ. For γ = 1 they are θ and 1.
void threeStepThroughGamma(double theta, double gamma, double& phase, double& depth);
// Per-pixel phase formulas of the library's one-group decoders. Through a power-law projector
// response v^γ each bends the phase by a function of the phase alone: the camera's gain and
// ambient light, and the projector's black level, cancel in every one of them.
enum class PhaseFormula {
    ThreeStep,    // atan2 of three samples shifted by 2π/3 (PhaseShift3, the 3-step groups)
    FourStep,     // atan2 of four samples shifted by π/2 (PhaseShift4)
    SectorRatio,  // the sector intensity ratio of three samples (PhaseShift3FastWrap)
    TwoPlusOne,   // atan2 of two quadrature samples less a flat mid-grey frame (PhaseShift2p1)
};
// The phase that `formula` measures, in [0, 2π), at true phase θ of full-contrast sinusoids
// ½ + ½cos(θ − δk) seen through v^γ (TwoPlusOne: the flat frame is mid-grey, 128/255, and the
// sinusoids are the truncated 8-bit ones, a grey level darker on average, as its decoder
// assumes). For γ = 1 every formula gives θ (TwoPlusOne to 1e-4 rad).
double phaseThroughGamma(PhaseFormula formula, double theta, double gamma);
// Inverts the phase error of such a response (3-step: up to ±0.28 rad at γ = 2.2): a table
// from measured to true phase. A no-op when γ is within 0.03 of 1.
class GammaPhaseCorrection {
public:
    explicit GammaPhaseCorrection(double gamma, PhaseFormula formula = PhaseFormula::ThreeStep);
    // The table for γ rounded to hundredths, built once per process and shared (thread-safe).
    static const GammaPhaseCorrection& shared(double gamma, PhaseFormula formula = PhaseFormula::ThreeStep);
    bool active() const { return !lut_.empty(); }
    void apply(float* phase, int n) const;  // in place, [0, 2π)

private:
    static constexpr int kBins = 2048;
    std::vector<float> lut_;
};

// Phases of a pixel sample for every group of a temporal chain: [group][pixel], in [0, 2π).
using ChainSample = std::vector<std::vector<float>>;
// The projector γ of a chain of phase groups (coarsest first; group 0 spans the axis once),
// measured by their temporal consistency. A power law v^γ bends the phase of every 3-step group
// of full-contrast sinusoids by the same known function of the phase (up to ±0.28 rad at
// γ = 2.2; groups of more steps are insensitive to the low harmonics). Unwrapping multiplies a
// cue's bend by the period ratio, so a strong γ makes wrong periods that the consistency test,
// which sees residuals modulo 2π only, cannot tell from right ones. The γ (1 to 3, tenths, then
// hundredths around the best) whose correction of the `bent` groups leaves the smallest mean
// consistency residual is the estimate; 1 unless it beats 1 by three standard errors of the
// paired residual differences. A linear projector costs one probe: the search runs only if
// γ = 1.1 fits clearly better, or if more than 5 % of the sample fails the consistency test (a
// strong γ wraps the residuals, and then 1.1 fits no better than 1). A sample whose finest
// phases leave an eighth of the cycle nearly empty (under 1.5 % of the sample: a scene smaller
// than about one fine period, or constant frames, which any γ could fit) or of under 200 pixels
// gives 1. `period`: the groups'
// periods as fractions of the axis.
double gammaFromChainConsistency(const ChainSample& phases, const std::vector<double>& period,
                                 const std::vector<bool>& bent);

}  // namespace sl::kernels
