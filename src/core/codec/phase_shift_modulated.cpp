#include "core/codec/phase_shift_modulated.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/codec/avx2_math.h"
#include "core/codec/axis_codec.h"
#include "core/codec/phase_kernels.h"
#include "core/error.h"
#include "core/util/simd_dispatch.h"

namespace sl {

namespace {
constexpr int kPeriodsX = 24, kPeriodsY = 16;
constexpr float kHalfSqrt3 = 0.8660254037844386f;

int countFor(const CodecParams& p) {
    codecAxes(p);  // validates
    return 9 + (hasHorizontal(p.dir) ? 3 : 0) + (hasVertical(p.dir) ? 3 : 0);
}

// Per-pixel estimator. The nine frames are I_xy = a + b·Lx·My (x: column carrier shift, y: row
// carrier shift). For the column phase θ two independent statistics exist (they use disjoint
// 2-D DFT bins of the 3×3 frame grid):
//  * D_x = |Σ_y I_xy e^{−2πiy/3}| = ¾b·Lx (the original's carrier removal; bins (·, ±1));
//    noise variance 3σ²/2, amplitude of its θ sinusoid B_D = 3b/8;
//  * S_x = Σ_y I_xy = 3a + (3/2)b·Lx (bins (·, 0)); noise variance 3σ², amplitude 3b/4.
// The maximum-likelihood combination of two independent 3-step estimates of one phase weights
// each one's (S, C) sums by amplitude / noise variance: (3/8)/(3/2) = (3/4)/3 = 1/4 for both, so
// the phase is taken from E_x = S_x + D_x. That triples the Fisher information on θ compared
// with the D route alone (27b²/64σ² against 9b²/64σ²), i.e. √3 less phase noise. A power-law
// projector response keeps the product form (I_xy = a + b·Lx^γ·My^γ), so S_x and D_x are both
// affine in Lx^γ and the known 3-step error of ½ + ½cos seen through v^γ still applies.
// Shading and mask follow the spec: B_D (sat8(|F1|·2/3) of the DFT over D), mask B_D > 20.
//
// Pass 1 of a row: g = the nine frames grouped by the shift of the decoded axis' carrier (g[3j+m]:
// carrier shift j, other carrier m), cue = the axis' three cue frames. Writes the fine phase,
// B_D and its sat8 shading, the mean of D (for the projector-response estimate), the cue
// phase, and 1 where any of the twelve samples is clipped. Pixels from i0 on.
#define SL_MOD_PASS1_ARGS                                                                  \
    const uchar *const *g, const uchar *const *cue, int i0, int n, float *__restrict phase, \
        float *__restrict amp, float *__restrict dmean, float *__restrict cphase,          \
        uchar *__restrict clip, uchar *__restrict shade
#define SL_MOD_PASS1_CALL g, cue, i0, n, phase, amp, dmean, cphase, clip, shade

inline __attribute__((always_inline)) void modulatedPass1Body(SL_MOD_PASS1_ARGS) {
    const uchar *__restrict g0 = g[0], *__restrict g1 = g[1], *__restrict g2 = g[2];
    const uchar *__restrict g3 = g[3], *__restrict g4 = g[4], *__restrict g5 = g[5];
    const uchar *__restrict g6 = g[6], *__restrict g7 = g[7], *__restrict g8 = g[8];
    const uchar *__restrict c0 = cue[0], *__restrict c1 = cue[1], *__restrict c2 = cue[2];
    for (int i = i0; i < n; ++i) {
        const float a0 = g0[i], b0 = g1[i], e0 = g2[i];
        const float a1 = g3[i], b1 = g4[i], e1 = g5[i];
        const float a2 = g6[i], b2 = g7[i], e2 = g8[i];
        const float r0 = a0 - 0.5f * (b0 + e0), q0 = kHalfSqrt3 * (b0 - e0);
        const float r1 = a1 - 0.5f * (b1 + e1), q1 = kHalfSqrt3 * (b1 - e1);
        const float r2 = a2 - 0.5f * (b2 + e2), q2 = kHalfSqrt3 * (b2 - e2);
        const float D0 = std::sqrt(r0 * r0 + q0 * q0);
        const float D1 = std::sqrt(r1 * r1 + q1 * q1);
        const float D2 = std::sqrt(r2 * r2 + q2 * q2);
        const float E0 = D0 + a0 + b0 + e0, E1 = D1 + a1 + b1 + e1, E2 = D2 + a2 + b2 + e2;
        const float cD = D0 - 0.5f * (D1 + D2), sD = kHalfSqrt3 * (D1 - D2);
        const float B = (2.0f / 3.0f) * std::sqrt(cD * cD + sD * sD);
        amp[i] = B;
        shade[i] = static_cast<uchar>(B > 254.5f ? 255.0f : B + 0.5f);
        dmean[i] = (D0 + D1 + D2) * (1.0f / 3.0f);
        phase[i] = kernels::atan2p(kHalfSqrt3 * (E1 - E2), E0 - 0.5f * (E1 + E2));
        const float k0 = c0[i], k1 = c1[i], k2 = c2[i];
        cphase[i] = kernels::atan2p(kHalfSqrt3 * (k1 - k2), k0 - 0.5f * (k1 + k2));
        const float m = std::max(std::max(std::max(std::max(a0, b0), std::max(e0, a1)),
                                          std::max(std::max(b1, e1), std::max(a2, b2))),
                                 std::max(std::max(e2, k0), std::max(k1, k2)));
        clip[i] = m >= 255.0f ? 1 : 0;
    }
}

// Pass 2: temporal unwrapping of the fine phase (`periods` periods over the axis of `length`
// px) against the cue phase with the consistency test (the cue must lie within a quarter
// period of the unwrapped value), the screen-edge test, B_D > 20 and no clipped sample.
#define SL_MOD_PASS2_ARGS                                                                     \
    const float *__restrict phase, const float *__restrict cphase, const float *__restrict amp, \
        const uchar *__restrict clip, int n, float periods, float length,                     \
        float *__restrict coord, uchar *__restrict mask
#define SL_MOD_PASS2_CALL phase, cphase, amp, clip, n, periods, length, coord, mask

inline __attribute__((always_inline)) void modulatedPass2Body(SL_MOD_PASS2_ARGS) {
    const float inv2pi = 1.0f / kernels::kTwoPi, period = length / periods, maxK = periods - 1;
    const float edge = length - 0.5f;
    for (int i = 0; i < n; ++i) {
        const float f = phase[i] * inv2pi;
        const float kr = cphase[i] * inv2pi * periods - f;
        const float k = kernels::roundNearest(kr);
        const float d = kr - k;
        const float c = (f + k) * period;
        coord[i] = c;
        const bool ok = (d < 0.25f) & (d > -0.25f) & (k >= 0.0f) & (k <= maxK) & (c < edge) &
                        (amp[i] > 20.0f) & (clip[i] == 0);
        mask[i] = ok ? mask[i] : 0;
    }
}

// Both passes are compiled for AVX2 + FMA and for baseline x86-64 and chosen at run time
// (simd::activeLevel, so tests can force the baseline build).
// Pass 1 is written with AVX2 intrinsics: its five square roots and two divisions per pixel
// limit an auto-vectorised loop, so they use the hardware approximations refined by one Newton
// step (relative error ~1e-7, far below the frames' noise); the shared helpers are in
// avx2_math.h.
#if defined(SL_HAVE_AVX2_KERNELS)
#pragma GCC push_options
#pragma GCC optimize("fp-contract=fast")
using avx2::atan2p8;
using avx2::load8;
using avx2::sqrt8;
__attribute__((target("avx2,fma"))) void modulatedPass1Avx2(SL_MOD_PASS1_ARGS) {
    const __m256 half = _mm256_set1_ps(0.5f), hs3 = _mm256_set1_ps(kHalfSqrt3);
    const __m256 twoThirds = _mm256_set1_ps(2.0f / 3.0f), third = _mm256_set1_ps(1.0f / 3.0f);
    const __m128i all = _mm_set1_epi8(static_cast<char>(0xff));
    int i = i0;
    constexpr int U = 2;  // 8-pixel blocks per step; the atan2s interleaved (avx2::atan2p8n)
    for (; i + 8 * U <= n; i += 8 * U) {
        __m256 sE[U], cE[U], sC[U], cC[U], ph[U], cph[U];
#pragma GCC unroll 2
        for (int u = 0; u < U; ++u) {
            const int o = i + 8 * u;
            __m256 D[3], E[3];
            __m128i mx = _mm_setzero_si128();
            for (int j = 0; j < 3; ++j) {
                const uchar *pa = g[3 * j] + o, *pb = g[3 * j + 1] + o, *pe = g[3 * j + 2] + o;
                mx = _mm_max_epu8(mx, _mm_loadl_epi64(reinterpret_cast<const __m128i*>(pa)));
                mx = _mm_max_epu8(mx, _mm_loadl_epi64(reinterpret_cast<const __m128i*>(pb)));
                mx = _mm_max_epu8(mx, _mm_loadl_epi64(reinterpret_cast<const __m128i*>(pe)));
                const __m256 a = load8(pa), b = load8(pb), e = load8(pe);
                const __m256 be = _mm256_add_ps(b, e);
                const __m256 r = _mm256_fnmadd_ps(half, be, a);
                const __m256 q = _mm256_mul_ps(hs3, _mm256_sub_ps(b, e));
                D[j] = sqrt8(_mm256_fmadd_ps(r, r, _mm256_mul_ps(q, q)));
                E[j] = _mm256_add_ps(D[j], _mm256_add_ps(a, be));
            }
            const __m256 cD = _mm256_fnmadd_ps(half, _mm256_add_ps(D[1], D[2]), D[0]);
            const __m256 sD = _mm256_mul_ps(hs3, _mm256_sub_ps(D[1], D[2]));
            const __m256 B = _mm256_mul_ps(twoThirds, sqrt8(_mm256_fmadd_ps(cD, cD, _mm256_mul_ps(sD, sD))));
            _mm256_storeu_ps(amp + o, B);
            _mm256_storeu_ps(dmean + o, _mm256_mul_ps(third, _mm256_add_ps(D[0], _mm256_add_ps(D[1], D[2]))));
            avx2::storeSat8(shade + o, B);
            cE[u] = _mm256_fnmadd_ps(half, _mm256_add_ps(E[1], E[2]), E[0]);
            sE[u] = _mm256_mul_ps(hs3, _mm256_sub_ps(E[1], E[2]));
            const __m256 k0 = load8(cue[0] + o), k1 = load8(cue[1] + o), k2 = load8(cue[2] + o);
            mx = _mm_max_epu8(mx, _mm_loadl_epi64(reinterpret_cast<const __m128i*>(cue[0] + o)));
            mx = _mm_max_epu8(mx, _mm_loadl_epi64(reinterpret_cast<const __m128i*>(cue[1] + o)));
            mx = _mm_max_epu8(mx, _mm_loadl_epi64(reinterpret_cast<const __m128i*>(cue[2] + o)));
            cC[u] = _mm256_fnmadd_ps(half, _mm256_add_ps(k1, k2), k0);
            sC[u] = _mm256_mul_ps(hs3, _mm256_sub_ps(k1, k2));
            _mm_storel_epi64(reinterpret_cast<__m128i*>(clip + o),
                             _mm_and_si128(_mm_cmpeq_epi8(mx, all), _mm_set1_epi8(1)));
        }
        avx2::atan2p8n<U>(sE, cE, ph);
        avx2::atan2p8n<U>(sC, cC, cph);
#pragma GCC unroll 2
        for (int u = 0; u < U; ++u) {
            _mm256_storeu_ps(phase + i + 8 * u, ph[u]);
            _mm256_storeu_ps(cphase + i + 8 * u, cph[u]);
        }
    }
    if (i < n) modulatedPass1Body(g, cue, i, n, phase, amp, dmean, cphase, clip, shade);
}
__attribute__((target("avx2,fma"))) void modulatedPass2Avx2(SL_MOD_PASS2_ARGS) {
    modulatedPass2Body(SL_MOD_PASS2_CALL);
}
#pragma GCC pop_options
void modulatedPass1Base(SL_MOD_PASS1_ARGS) { modulatedPass1Body(SL_MOD_PASS1_CALL); }
void modulatedPass2Base(SL_MOD_PASS2_ARGS) { modulatedPass2Body(SL_MOD_PASS2_CALL); }
void modulatedPass1(SL_MOD_PASS1_ARGS) {
    simd::activeLevel() >= 1 ? modulatedPass1Avx2(SL_MOD_PASS1_CALL) : modulatedPass1Base(SL_MOD_PASS1_CALL);
}
void modulatedPass2(SL_MOD_PASS2_ARGS) {
    simd::activeLevel() >= 1 ? modulatedPass2Avx2(SL_MOD_PASS2_CALL) : modulatedPass2Base(SL_MOD_PASS2_CALL);
}
#else
void modulatedPass1(SL_MOD_PASS1_ARGS) { modulatedPass1Body(SL_MOD_PASS1_CALL); }
void modulatedPass2(SL_MOD_PASS2_ARGS) { modulatedPass2Body(SL_MOD_PASS2_CALL); }
#endif

// Frame pointers of row y for one axis: the nine frames grouped by that axis' carrier shift.
void groupRows(const FrameSequence& frames, int axis, int y, const uchar* g[9]) {
    for (int j = 0; j < 3; ++j)
        for (int m = 0; m < 3; ++m)
            g[3 * j + m] = frames[axis == 0 ? 3 * j + m : 3 * m + j].ptr<uchar>(y);
}

// Projector response self-calibration. D_j is proportional to the carrier seen through the
// projector response R, free of ambient light, and the product patterns are separable, so a
// power law R(v) = v^γ bends the demodulated phase exactly as it bends a 3-step phase of one
// full-contrast sinusoid, and the cue's alike (up to ±0.28 rad at γ = 2.2, ±4.5 % of the axis on
// the one-period cue). The γ is measured by the consistency of the two phases on a sample of
// about 3000 well-lit, unclipped pixels (kernels::gammaFromChainConsistency). The mean 3-step
// modulation depth of D, which is 1 for a linear projector, measured it before; but a camera's
// blur (and the interpolation of a rendering) lowers the depth of the 24-period carrier, which
// biased the estimate by −0.2 at γ = 2.2 on the real skull capture's geometry.
double estimateGamma(const FrameSequence& frames, int axis, int cueFrame, int periods) {
    const cv::Size size = frames[0].size();
    const int n = size.width;
    const int step = std::max(2, static_cast<int>(std::sqrt(size.area() / 3000.0)));
    kernels::RowScratch s(4, n);
    std::vector<uchar> clip(n), shade(n);
    kernels::ChainSample sample(2);
    for (int y = step / 2; y < size.height; y += step) {
        const uchar* g[9];
        groupRows(frames, axis, y, g);
        const uchar* cue[3] = {frames[cueFrame].ptr<uchar>(y), frames[cueFrame + 1].ptr<uchar>(y),
                               frames[cueFrame + 2].ptr<uchar>(y)};
        float *phase = s.row(0), *amp = s.row(1), *dmean = s.row(2), *cphase = s.row(3);
        modulatedPass1(g, cue, 0, n, phase, amp, dmean, cphase, clip.data(), shade.data());
        for (int i = step / 2; i < n; i += step) {
            if (clip[i] || !(amp[i] >= 20.0f)) continue;
            sample[0].push_back(cphase[i]);
            sample[1].push_back(phase[i]);
        }
    }
    return kernels::gammaFromChainConsistency(sample, {1.0, 1.0 / periods}, {true, true});
}
}  // namespace

PhaseShiftModulatedEncoder::PhaseShiftModulatedEncoder(const CodecParams& p) : Encoder(p) {
    countFor(p);
}
int PhaseShiftModulatedEncoder::numPatterns() const { return countFor(params_); }

cv::Mat PhaseShiftModulatedEncoder::pattern(int k) const {
    const int W = params_.screenCols, H = params_.screenRows;
    if (k < 0 || k >= numPatterns()) throw CodecError("PhaseShiftModulated: pattern index out of range");
    if (k < 9) {
        const int x = k / 3, y = k % 3;
        std::vector<double> L(W), M(H);
        for (int c = 0; c < W; ++c)
            L[c] = 0.5 + 0.5 * std::cos(2 * CV_PI * c / (double(W) / kPeriodsX) - 2 * CV_PI * x / 3);
        for (int r = 0; r < H; ++r)
            M[r] = 0.5 + 0.5 * std::cos(2 * CV_PI * r / (double(H) / kPeriodsY) - 2 * CV_PI * y / 3);
        cv::Mat p(H, W, CV_8U);
        for (int r = 0; r < H; ++r) {
            uchar* row = p.ptr<uchar>(r);
            for (int c = 0; c < W; ++c) row[c] = cv::saturate_cast<uchar>(255.0 * L[c] * M[r]);
        }
        return p;
    }
    k -= 9;
    const bool vertical = !hasHorizontal(params_.dir) || k >= 3;
    const int step = k % 3;
    const int len = vertical ? H : W;
    cv::Mat row = kernels::phaseRowPattern(len, 2.0 * CV_PI * step / 3, len);
    if (!vertical) return row;
    cv::Mat col;
    cv::transpose(row, col);
    return col;
}

PhaseShiftModulatedDecoder::PhaseShiftModulatedDecoder(const CodecParams& p) : Decoder(p) {
    countFor(p);
}
int PhaseShiftModulatedDecoder::numPatterns() const { return countFor(params_); }

DecodedMaps PhaseShiftModulatedDecoder::decode(const FrameSequence& frames) const {
    checkFrames(frames);
    const cv::Size size = frames[0].size();
    const int n = size.width;
    DecodedMaps out;
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const bool doH = hasHorizontal(params_.dir), doV = hasVertical(params_.dir);
    if (doH) out.up.create(size, CV_32F);
    if (doV) out.vp.create(size, CV_32F);
    const double gamma = estimateGamma(frames, doH ? 0 : 1, 9, doH ? kPeriodsX : kPeriodsY);
    const kernels::GammaPhaseCorrection& corr = kernels::GammaPhaseCorrection::shared(gamma);
    kernels::forRows(size.height, [&](int r0, int r1) {
        kernels::RowScratch s(4, n);
        float *phase = s.row(0), *amp = s.row(1), *dmean = s.row(2), *cphase = s.row(3);
        std::vector<uchar> clip(n), shade(n);
        for (int y = r0; y < r1; ++y) {
            uchar* mask = out.mask.ptr<uchar>(y);
            std::fill(mask, mask + n, uchar(255));
            int cueFrame = 9;
            bool first = true;
            for (int axis = 0; axis < 2; ++axis) {
                if ((axis == 0 && !doH) || (axis == 1 && !doV)) continue;
                const uchar* g[9];
                groupRows(frames, axis, y, g);
                const uchar* cue[3] = {frames[cueFrame].ptr<uchar>(y), frames[cueFrame + 1].ptr<uchar>(y),
                                       frames[cueFrame + 2].ptr<uchar>(y)};
                cueFrame += 3;
                modulatedPass1(g, cue, 0, n, phase, amp, dmean, cphase, clip.data(),
                               first ? out.shading.ptr<uchar>(y) : shade.data());
                corr.apply(phase, n);
                corr.apply(cphase, n);
                const float L = float(axis == 0 ? params_.screenCols : params_.screenRows);
                const float periods = float(axis == 0 ? kPeriodsX : kPeriodsY);
                float* coord = axis == 0 ? out.up.ptr<float>(y) : out.vp.ptr<float>(y);
                modulatedPass2(phase, cphase, amp, clip.data(), n, periods, L, coord, mask);
                first = false;
            }
        }
    });
    return out;
}

SL_REGISTER_CODEC("PhaseShiftModulated", "3x3 carrier-modulated phase shift, 24 periods, with a cue", 3,
                  false, PhaseShiftModulatedEncoder, PhaseShiftModulatedDecoder);

}  // namespace sl
