#include "core/codec/phase_shift_descatter.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/codec/avx2_math.h"
#include "core/codec/phase_chain.h"
#include "core/util/shared_cache.h"
#include "core/util/simd_dispatch.h"

namespace sl {

using E = PhaseShiftDescatterEncoder;

cv::Mat PhaseShiftDescatterEncoder::axisPattern(int k, const CodecAxis& a) const {
    if (k >= 3) return phaseGroupPattern(k - 3, 3, a.length, a.length);
    const float pi = static_cast<float>(CV_PI);
    const float p = static_cast<float>(double(a.length) / kPeriods);
    const float phi = 2.0f * pi * k / 3.0f;
    // Laid out along the axis: rows are the other screen coordinate.
    cv::Mat m(a.other, a.length, CV_8U);
    std::vector<float> ca(a.length);
    for (int c = 0; c < a.length; ++c) ca[c] = std::cos(2.0f * pi * c / p - phi);
    for (int r = 0; r < a.other; ++r) {
        const float cb = std::cos(2.0f * pi * r / static_cast<float>(kOtherPeriod) - phi);
        uchar* row = m.ptr<uchar>(r);
        for (int c = 0; c < a.length; ++c) {
            const float v = 255.0f * (0.5f + 0.5f * ca[c] * cb);
            row[c] = static_cast<uchar>(std::min(255.0f, std::max(0.0f, v)));
        }
    }
    return m;
}

namespace {
constexpr float kInvSqrt3 = 0.5773503f;
constexpr float kInvTwoPi = 0.159154943f;

// Round to nearest (ties to even) by the 1.5·2^23 trick: two additions, vectorisable on any
// x86-64; |x| < 2^22.
inline float rnd(float x) {
    const float magic = 12582912.f;
    return (x + magic) - magic;
}

// acos on [-1, 1], branch-free (Abramowitz & Stegun 4.4.45: |error| <= 6.8e-5 rad, which moves
// the coordinate by at most 6.8e-5/4π of a period, ~6e-4 px here).
inline float acosp(float x) {
    const float ax = std::fabs(x);
    const float p = ((-0.0187293f * ax + 0.0742610f) * ax - 0.2121144f) * ax + 1.5707288f;
    const float r = std::sqrt(1.f - ax) * p;
    return x < 0.f ? kernels::kPi - r : r;
}

// Linear interpolation in a table of n + 1 samples over [0, n] (t clamped to it).
inline float lerpTable(const float* lut, int n, float t) {
    t = t < 0.f ? 0.f : (t > float(n) ? float(n) : t);
    int b = static_cast<int>(t);
    b = b >= n ? n - 1 : b;
    const float w = t - float(b);
    return lut[b] + w * (lut[b + 1] - lut[b]);
}

// Power-law projector response v^γ, as tables: the 3-step phase error of a full-contrast
// sinusoid seen through it (measured → true phase), the response m(θ) = (½ + ½cos θ)^γ, and
// the inverse w^(1/γ). The cue phase is corrected for the response's harmonics, offset A and
// gain G are fitted to the three cue frames through m, and all six frames are mapped back to
// a linear response, A + G·((I − A)/G)^(1/γ), so the linear decoder applies.
class GammaModel {
public:
    explicit GammaModel(double gamma) : linear_(std::abs(gamma - 1.0) < 0.03) {
        if (linear_) return;
        // Response on a grid of M phases (M divisible by 3: the three shifted frames are the
        // same samples, shifted by M/3).
        const int M = 3 * kPhaseBins;
        std::vector<double> T(M);
        for (int j = 0; j < M; ++j) T[j] = std::pow(0.5 + 0.5 * std::cos(2 * CV_PI * j / M), gamma);
        // Forward map θ → measured phase, extended by a quarter turn each side, then inverted by
        // one merge walk (the map is monotone; its error is 2π-periodic and well below π).
        const int pad = M / 4;
        std::vector<double> th(M + 2 * pad + 1), est(M + 2 * pad + 1);
        for (int j = -pad; j <= M + pad; ++j) {
            auto v = [&](int k) { return T[(((j - k * M / 3) % M) + 2 * M) % M]; };
            const double S = kInvSqrt3 * (v(1) - v(2)), C = (2 * v(0) - v(1) - v(2)) / 3.0;
            const double t = 2 * CV_PI * j / M;
            th[j + pad] = t;
            est[j + pad] = t + std::remainder(std::atan2(S, C) - t, 2 * CV_PI);
        }
        phase_.resize(kPhaseBins + 1);
        size_t j = 0;
        for (int b = 0; b <= kPhaseBins; ++b) {
            const double e = 2 * CV_PI * b / kPhaseBins;
            while (j + 2 < est.size() && est[j + 1] <= e) ++j;
            const double de = est[j + 1] - est[j];
            const double w = de > 0 ? std::min(1.0, std::max(0.0, (e - est[j]) / de)) : 0.0;
            phase_[b] = static_cast<float>(th[j] + w * (th[j + 1] - th[j]));  // unwrapped: lerp-safe
        }
        // The response table is the forward grid's response, every third sample.
        resp_.resize(kRespBins + 1);
        for (int b = 0; b < kRespBins; ++b) resp_[b] = static_cast<float>(T[3 * b]);
        resp_[kRespBins] = resp_[0];
        inv_.resize(kInvBins + 1);
        for (int b = 0; b <= kInvBins; ++b) inv_[b] = static_cast<float>(std::pow(double(b) / kInvBins, 1.0 / gamma));
    }
    bool linear() const { return linear_; }

    // Linearises the six samples of one pixel in place (a no-op for a linear response or a
    // pixel too dark to fit, which the amplitude test masks).
    void linearise(float* v) const {
        const float Sc = kInvSqrt3 * (v[4] - v[5]), Cc = (2 * v[3] - v[4] - v[5]) / 3.0f;
        const float measured = kernels::atan2p(Sc, Cc);
        const float theta = lerpTable(phase_.data(), kPhaseBins, measured * (kPhaseBins * kInvTwoPi));
        const float rs = kRespBins * kInvTwoPi;
        float m[3], mm = 0, mi = 0;
        for (int k = 0; k < 3; ++k) {
            float t = theta - kernels::kTwoPi * k / 3.0f;
            t -= kernels::kTwoPi * std::floor(t * kInvTwoPi);
            m[k] = lerpTable(resp_.data(), kRespBins, t * rs);
            mm += m[k] / 3;
            mi += v[3 + k] / 3;
        }
        float sxx = 0, sxy = 0;
        for (int k = 0; k < 3; ++k) sxx += (m[k] - mm) * (m[k] - mm), sxy += (m[k] - mm) * (v[3 + k] - mi);
        const float G = sxx > 1e-6f ? sxy / sxx : 0.f, A = mi - G * mm;
        if (!(G > 1)) return;
        const float iG = kInvBins / G;
        for (int k = 0; k < 6; ++k) v[k] = A + G * lerpTable(inv_.data(), kInvBins, (v[k] - A) * iG);
    }

private:
    static constexpr int kPhaseBins = 1024, kRespBins = kPhaseBins, kInvBins = 4096;
    bool linear_;
    std::vector<float> phase_, resp_, inv_;
};

// Models per γ in tenths (the only values estimateGamma gives), built once and shared: a model's
// tables take a third of a millisecond, as much as the rest of the estimate.
const GammaModel& gammaModel(double gamma) {
    const long key = std::lround(gamma * 10);
    return sharedByKey<GammaModel>(key, [&] { return GammaModel(key / 10.0); });
}

// The six samples of the unclipped pixels of a sparse grid of about 4000 pixels (at least every
// 8th pixel of every 8th row), read once for all the trial γ.
std::vector<std::array<float, 6>> sampleFrames(const cv::Mat* frames, int first) {
    const int rows = frames[0].rows, cols = frames[0].cols;
    const int step = std::max(8, static_cast<int>(std::sqrt(double(rows) * cols / 4000.0)));
    std::vector<std::array<float, 6>> out;
    out.reserve(static_cast<size_t>(rows / step + 1) * (cols / step + 1));
    const uchar* I[6];
    for (int y = step / 4; y < rows; y += step) {
        for (int k = 0; k < 6; ++k) I[k] = frames[first + k].ptr<uchar>(y);
        for (int x = step / 8; x < cols; x += step) {
            std::array<float, 6> v;
            uchar peak = 0;
            for (int k = 0; k < 6; ++k) v[k] = I[k][x], peak = std::max(peak, I[k][x]);
            if (peak < 255) out.push_back(v);
        }
    }
    return out;
}

// For a linear projector the fine amplitude is half the cue's at every pixel (blur or scatter
// may lower that ratio, but uniformly, not with the phase); a wrong response model makes it
// vary with the phases. Spread = mean absolute deviation of the ratio from its median over the
// sample's well-lit pixels.
double spreadFor(const std::vector<std::array<float, 6>>& sample, double gamma) {
    const GammaModel& model = gammaModel(gamma);
    std::vector<float> r;
    r.reserve(sample.size());
    for (std::array<float, 6> v : sample) {
        if (!model.linear()) model.linearise(v.data());
        const float S = kInvSqrt3 * (v[1] - v[2]), C = (2 * v[0] - v[1] - v[2]) / 3.0f;
        const float Sc = kInvSqrt3 * (v[4] - v[5]), Cc = (2 * v[3] - v[4] - v[5]) / 3.0f;
        const float Bc = std::sqrt(Sc * Sc + Cc * Cc);
        if (3 * Bc < 50.0f) continue;
        r.push_back(std::sqrt(S * S + C * C) / Bc);
    }
    if (r.size() < 50) return 1e9;
    std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
    const float med = r[r.size() / 2];
    double sum = 0;
    for (float v : r) sum += std::abs(v - med);
    return sum / r.size();
}

// The γ of 1 to 3 (steps of 0.1) with the least spread; γ = 1 unless another one at least
// halves the spread. When the spread grows from γ = 1 to 1.1 the projector is taken as linear
// (the spread has one minimum, at the true γ) and nothing else is tried; otherwise a coarse
// grid (steps of 0.3) and its best point's neighbours are evaluated.
double estimateGamma(const cv::Mat* frames, int first) {
    const std::vector<std::array<float, 6>> sample = sampleFrames(frames, first);
    const double r1 = spreadFor(sample, 1.0);
    const double r11 = spreadFor(sample, 1.1);
    if (!(r11 < r1)) return 1.0;
    double best = r11;
    int bestG = 11;
    auto tryG = [&](int g) {
        if (g < 11 || g > 30) return;
        const double r = spreadFor(sample, g / 10.0);
        if (r < best) best = r, bestG = g;
    };
    for (int g = 14; g <= 30; g += 3) tryG(g);
    const int c = bestG;
    for (int g : {c - 1, c + 1}) if (g != 11) tryG(g);
    return best < 0.5 * r1 ? bestG / 10.0 : 1.0;
}

// --- Row kernels: branch-free loops over float rows (uchar only in the light conversion
// passes, so the heavy loops run one pixel per float lane without spilling). Each is built for
// AVX-512, AVX2 + FMA and baseline x86-64 (util/simd_dispatch.h). ---
#define SL_AI SL_SIMD_INLINE

// Six uchar rows to float, and their per-pixel maximum.
SL_AI void toFloat6Body(const uchar* __restrict a0, const uchar* __restrict a1, const uchar* __restrict a2,
                        const uchar* __restrict a3, const uchar* __restrict a4, const uchar* __restrict a5,
                        int n, float* __restrict o0, float* __restrict o1, float* __restrict o2,
                        float* __restrict o3, float* __restrict o4, float* __restrict o5,
                        float* __restrict peak) {
    for (int x = 0; x < n; ++x) {
        o0[x] = a0[x], o1[x] = a1[x], o2[x] = a2[x], o3[x] = a3[x], o4[x] = a4[x], o5[x] = a5[x];
        const uchar m1 = a0[x] > a1[x] ? a0[x] : a1[x], m2 = a2[x] > a3[x] ? a2[x] : a3[x];
        const uchar m3 = a4[x] > a5[x] ? a4[x] : a5[x], m12 = m1 > m2 ? m1 : m2;
        peak[x] = m12 > m3 ? m12 : m3;
    }
}

// One 6-frame block: P = −φ/2π of the fine frames (φ measures −(a + b)), the cue coordinate
// scaled by `cueScale` per radian, the fine and cue amplitudes and the mean difference of
// the fine and cue frames.
SL_AI void blockBody(const float* __restrict v, int n, float cueScale, float* __restrict P,
                     float* __restrict cue, float* __restrict B, float* __restrict Bc,
                     float* __restrict dm) {
    const float *f0 = v, *f1 = v + n, *f2 = v + 2 * n, *c0 = v + 3 * n, *c1 = v + 4 * n, *c2 = v + 5 * n;
    for (int x = 0; x < n; ++x) {
        const float F0 = f0[x], F1 = f1[x], F2 = f2[x], C0 = c0[x], C1 = c1[x], C2 = c2[x];
        const float S = kInvSqrt3 * (F1 - F2), C = (2 * F0 - F1 - F2) * (1.f / 3);
        const float Sc = kInvSqrt3 * (C1 - C2), Cc = (2 * C0 - C1 - C2) * (1.f / 3);
        P[x] = -kernels::atan2p(S, C) * kInvTwoPi;
        cue[x] = kernels::atan2p(Sc, Cc) * cueScale;
        B[x] = std::sqrt(S * S + C * C);
        Bc[x] = std::sqrt(Sc * Sc + Cc * Cc);
        dm[x] = ((F0 + F1 + F2) - (C0 + C1 + C2)) * (1.f / 3);
    }
}

// Single axis. z = cue coordinate in periods; A = acos(cos(a − b))/2π with cos(a − b) =
// 2·dm/Bc. Candidates for a/2π are ½(P ± A) + m/2 (m integer): per sign the one nearest to z
// is z + δ, δ in [−¼, ¼], and the other sign's distance is the second best (the m ± 1
// candidates are at least ¼ away). Writes the coordinate and the mask margin g (> 0: valid).
SL_AI void chooseBody(const float* __restrict Pp, const float* __restrict zp, const float* __restrict Bp,
                      const float* __restrict Bcp, const float* __restrict dmp, const float* __restrict pk,
                      int n, float p, float* __restrict u, float* __restrict g) {
    const float maxBest = 0.6f * kInvTwoPi, minGap = 0.25f * kInvTwoPi;
    for (int x = 0; x < n; ++x) {
        const float P = Pp[x], z = zp[x];
        // A pixel without cue amplitude gets a huge |x| and is masked.
        const float xr = 2.f * dmp[x] / std::max(Bcp[x], 1e-20f);
        const float xc = xr < -1.f ? -1.f : (xr > 1.f ? 1.f : xr);
        const float A = acosp(xc) * kInvTwoPi;
        const float hm = 0.5f * (P - A) - z, hp = 0.5f * (P + A) - z;
        const float dMinus = hm - 0.5f * rnd(2.f * hm), dPlus = hp - 0.5f * rnd(2.f * hp);
        const float am = std::fabs(dMinus), ap = std::fabs(dPlus);
        // Ties go to the minus sign (the original's first candidate).
        const float best = std::min(am, ap), second = std::max(am, ap);
        const float coord = z + (am <= ap ? dMinus : dPlus);
        u[x] = coord * p;
        // Every test as a margin that must be positive: 3B > 25, no clipped sample,
        // sin α > 0.15, best < 0.6 rad, second > best + 0.25 rad, 0 <= coordinate < L, |x| < 1.2.
        const float g1 = std::min(3.f * Bp[x] - 25.f, 255.f - pk[x]);
        const float g2 = std::min(0.9775f - xc * xc, maxBest - best);
        const float g3 = std::min(second - best - minGap, coord + 1e-6f);
        const float g4 = std::min(float(E::kPeriods) - coord, 1.2f - std::fabs(xr));
        g[x] = std::min(std::min(g1, g2), std::min(g3, g4));
    }
}

struct BothConsts {
    float W, H, ph, pv, a11, a12, a21, a22, i11, i12, i21, i22;
};

// Both directions: the two fine phases give nh = c/ph + r/Q and nv = c/Q + r/pv (periods);
// the periods are chosen with the cues, then the 2x2 system is solved exactly.
SL_AI void solveBody(const float* __restrict fhp, const float* __restrict c0p, const float* __restrict Bh,
                     const float* __restrict pkh, const float* __restrict fvp, const float* __restrict r0p,
                     const float* __restrict Bv, const float* __restrict pkv, int n, const BothConsts& k,
                     float* __restrict up, float* __restrict vp, float* __restrict g) {
    const float W = k.W, H = k.H, qh = 0.25f * k.ph, qv = 0.25f * k.pv;
    const float a11 = k.a11, a12 = k.a12, a21 = k.a21, a22 = k.a22;
    const float i11 = k.i11, i12 = k.i12, i21 = k.i21, i22 = k.i22;
    for (int x = 0; x < n; ++x) {
        const float fh = fhp[x], fv = fvp[x], c0 = c0p[x], r0 = r0p[x];
        const float nh = fh + rnd(c0 * a11 + r0 * a12 - fh);
        const float nv = fv + rnd(r0 * a22 + c0 * a21 - fv);
        const float c = i11 * nh + i12 * nv, r = i21 * nh + i22 * nv;
        up[x] = c;
        vp[x] = r;
        // Margins: 3B > 25 on both blocks, no clipped sample, |c − c0| < ph/4, |r − r0| < pv/4,
        // −0.5 < c < W, −0.5 < r < H.
        const float g1 = std::min(3.f * std::min(Bh[x], Bv[x]) - 25.f, 255.f - std::max(pkh[x], pkv[x]));
        const float g2 = std::min(qh - std::fabs(c - c0), qv - std::fabs(r - r0));
        const float g3 = std::min(std::min(c + 0.5f, W - c), std::min(r + 0.5f, H - r));
        g[x] = std::min(g1, std::min(g2, g3));
    }
}

// mask = 255 where the margin is positive; shading = sat8(3B).
SL_AI void finishBody(const float* __restrict g, const float* __restrict B, int n, uchar* __restrict m,
                      uchar* __restrict sh) {
    for (int x = 0; x < n; ++x) {
        m[x] = static_cast<uchar>(g[x] > 0.f ? 255.f : 0.f);
        const float s = 3.f * B[x];
        sh[x] = static_cast<uchar>(s > 255.f ? 255.f : s + 0.5f);
    }
}

#define SL_TOF_ARGS                                                                               \
    (const uchar* __restrict a0, const uchar* __restrict a1, const uchar* __restrict a2,            \
     const uchar* __restrict a3, const uchar* __restrict a4, const uchar* __restrict a5, int n,     \
     float* __restrict o0, float* __restrict o1, float* __restrict o2, float* __restrict o3,        \
     float* __restrict o4, float* __restrict o5, float* __restrict peak)
#define SL_TOF_CALL (a0, a1, a2, a3, a4, a5, n, o0, o1, o2, o3, o4, o5, peak)
#define SL_BLOCK_ARGS                                                                              \
    (const float* __restrict v, int n, float cueScale, float* __restrict P, float* __restrict cue, \
     float* __restrict B, float* __restrict Bc, float* __restrict dm)
#define SL_BLOCK_CALL (v, n, cueScale, P, cue, B, Bc, dm)
#define SL_CHOOSE_ARGS                                                                                   \
    (const float* __restrict Pp, const float* __restrict zp, const float* __restrict Bp,                  \
     const float* __restrict Bcp, const float* __restrict dmp, const float* __restrict pk, int n, float p, \
     float* __restrict u, float* __restrict g)
#define SL_CHOOSE_CALL (Pp, zp, Bp, Bcp, dmp, pk, n, p, u, g)
#define SL_SOLVE_ARGS                                                                                    \
    (const float* __restrict fhp, const float* __restrict c0p, const float* __restrict Bh,                \
     const float* __restrict pkh, const float* __restrict fvp, const float* __restrict r0p,               \
     const float* __restrict Bv, const float* __restrict pkv, int n, const BothConsts& k,                 \
     float* __restrict up, float* __restrict vp, float* __restrict g)
#define SL_SOLVE_CALL (fhp, c0p, Bh, pkh, fvp, r0p, Bv, pkv, n, k, up, vp, g)
#define SL_FINISH_ARGS (const float* __restrict g, const float* __restrict B, int n, uchar* __restrict m, uchar* __restrict sh)
#define SL_FINISH_CALL (g, B, n, m, sh)

SL_SIMD_DISPATCH(void, toFloat6, SL_TOF_ARGS, SL_TOF_CALL)
SL_SIMD_DISPATCH(void, block, SL_BLOCK_ARGS, SL_BLOCK_CALL)
#if defined(SL_HAVE_AVX2_KERNELS)
#pragma GCC push_options
#pragma GCC optimize("fp-contract=fast")
// chooseBody in AVX2, 8 pixels per step, the same arithmetic.
__attribute__((target("avx2,fma"))) void chooseAvx2 SL_CHOOSE_ARGS {
    const __m256 half = _mm256_set1_ps(0.5f), one = _mm256_set1_ps(1.f), two = _mm256_set1_ps(2.f);
    const __m256 absMask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
    const __m256 magic = _mm256_set1_ps(12582912.f), inv2pi = _mm256_set1_ps(kInvTwoPi);
    const __m256 maxBest = _mm256_set1_ps(0.6f * kInvTwoPi), minGap = _mm256_set1_ps(0.25f * kInvTwoPi);
    const __m256 periods = _mm256_set1_ps(float(E::kPeriods)), pv = _mm256_set1_ps(p);
    int x = 0;
    constexpr int U = 4;  // 8-pixel blocks per step, statements interleaved
    for (; x + 8 * U <= n; x += 8 * U) {
        __m256 xr[U], xc[U], ax[U], r[U], A[U], hm[U], hp[U];
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            const int o = x + 8 * j;
            xr[j] = _mm256_div_ps(_mm256_mul_ps(two, _mm256_loadu_ps(dmp + o)),
                                  _mm256_max_ps(_mm256_loadu_ps(Bcp + o), _mm256_set1_ps(1e-20f)));
            xc[j] = _mm256_min_ps(_mm256_max_ps(xr[j], _mm256_set1_ps(-1.f)), one);
            ax[j] = _mm256_and_ps(xc[j], absMask);
        }
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            // acosp(xc)
            __m256 poly = _mm256_fmadd_ps(_mm256_set1_ps(-0.0187293f), ax[j], _mm256_set1_ps(0.0742610f));
            poly = _mm256_fmadd_ps(poly, ax[j], _mm256_set1_ps(-0.2121144f));
            poly = _mm256_fmadd_ps(poly, ax[j], _mm256_set1_ps(1.5707288f));
            r[j] = _mm256_mul_ps(_mm256_sqrt_ps(_mm256_sub_ps(one, ax[j])), poly);
        }
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            const int o = x + 8 * j;
            const __m256 ac = _mm256_blendv_ps(r[j], _mm256_sub_ps(_mm256_set1_ps(kernels::kPi), r[j]),
                                               _mm256_cmp_ps(xc[j], _mm256_setzero_ps(), _CMP_LT_OQ));
            A[j] = _mm256_mul_ps(ac, inv2pi);
            const __m256 P = _mm256_loadu_ps(Pp + o), z = _mm256_loadu_ps(zp + o);
            hm[j] = _mm256_fmsub_ps(half, _mm256_sub_ps(P, A[j]), z);
            hp[j] = _mm256_fmsub_ps(half, _mm256_add_ps(P, A[j]), z);
        }
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            const int o = x + 8 * j;
            const __m256 z = _mm256_loadu_ps(zp + o);
            const __m256 rm = _mm256_sub_ps(_mm256_add_ps(_mm256_mul_ps(two, hm[j]), magic), magic);
            const __m256 rp = _mm256_sub_ps(_mm256_add_ps(_mm256_mul_ps(two, hp[j]), magic), magic);
            const __m256 dMinus = _mm256_fnmadd_ps(half, rm, hm[j]), dPlus = _mm256_fnmadd_ps(half, rp, hp[j]);
            const __m256 am = _mm256_and_ps(dMinus, absMask), ap = _mm256_and_ps(dPlus, absMask);
            const __m256 best = _mm256_min_ps(am, ap), second = _mm256_max_ps(am, ap);
            const __m256 coord =
                _mm256_add_ps(z, _mm256_blendv_ps(dPlus, dMinus, _mm256_cmp_ps(am, ap, _CMP_LE_OQ)));
            _mm256_storeu_ps(u + o, _mm256_mul_ps(coord, pv));
            const __m256 g1 = _mm256_min_ps(
                _mm256_fmsub_ps(_mm256_set1_ps(3.f), _mm256_loadu_ps(Bp + o), _mm256_set1_ps(25.f)),
                _mm256_sub_ps(_mm256_set1_ps(255.f), _mm256_loadu_ps(pk + o)));
            const __m256 g2 =
                _mm256_min_ps(_mm256_fnmadd_ps(xc[j], xc[j], _mm256_set1_ps(0.9775f)), _mm256_sub_ps(maxBest, best));
            const __m256 g3 = _mm256_min_ps(_mm256_sub_ps(_mm256_sub_ps(second, best), minGap),
                                            _mm256_add_ps(coord, _mm256_set1_ps(1e-6f)));
            const __m256 g4 = _mm256_min_ps(_mm256_sub_ps(periods, coord),
                                            _mm256_sub_ps(_mm256_set1_ps(1.2f), _mm256_and_ps(xr[j], absMask)));
            _mm256_storeu_ps(g + o, _mm256_min_ps(_mm256_min_ps(g1, g2), _mm256_min_ps(g3, g4)));
        }
    }
    if (x < n) chooseBody(Pp + x, zp + x, Bp + x, Bcp + x, dmp + x, pk + x, n - x, p, u + x, g + x);
}
#pragma GCC pop_options
#endif
SL_SIMD_DISPATCH_HAND_AVX2(void, choose, SL_CHOOSE_ARGS, SL_CHOOSE_CALL)
SL_SIMD_DISPATCH(void, solve, SL_SOLVE_ARGS, SL_SOLVE_CALL)
SL_SIMD_DISPATCH(void, finish, SL_FINISH_ARGS, SL_FINISH_CALL)

// toFloat6 + block for a linear projector: the frames go straight into the block arithmetic.
// v: scratch of 6 rows (unused by the AVX2 build, which reads the bytes itself).
SL_AI void blockRowBody(const uchar* const* I, int n, float cueScale, float* v, float* peak, float* P, float* cue,
                        float* B, float* Bc, float* dm) {
    toFloat6Body(I[0], I[1], I[2], I[3], I[4], I[5], n, v, v + n, v + 2 * n, v + 3 * n, v + 4 * n, v + 5 * n, peak);
    blockBody(v, n, cueScale, P, cue, B, Bc, dm);
}
#if defined(SL_HAVE_AVX2_KERNELS)
#pragma GCC push_options
#pragma GCC optimize("fp-contract=fast")
__attribute__((target("avx2,fma"))) void blockRowAvx2(const uchar* const* I, int n, float cueScale, float* v,
                                                      float* peak, float* P, float* cue, float* B, float* Bc,
                                                      float* dm) {
    const __m256 is3 = _mm256_set1_ps(kInvSqrt3), third = _mm256_set1_ps(1.f / 3), two = _mm256_set1_ps(2.f);
    const __m256 negInv2Pi = _mm256_set1_ps(-kInvTwoPi), cs = _mm256_set1_ps(cueScale);
    int x = 0;
    constexpr int U = 4;  // 8-pixel blocks per step, statements interleaved (avx2::atan2p8n)
    for (; x + 8 * U <= n; x += 8 * U) {
        if ((x & 63) == 0) avx2::prefetchAhead(I, 6, x);
        __m256 S[U], C[U], Sc[U], Cc[U], ph[U], phc[U];
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            const int o = x + 8 * j;
            __m128i b[6];
            __m256 f[6];
            for (int k = 0; k < 6; ++k) {
                b[k] = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(I[k] + o));
                f[k] = _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(b[k]));
            }
            const __m128i pk = _mm_max_epu8(_mm_max_epu8(_mm_max_epu8(b[0], b[1]), _mm_max_epu8(b[2], b[3])),
                                            _mm_max_epu8(b[4], b[5]));
            _mm256_storeu_ps(peak + o, _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(pk)));
            S[j] = _mm256_mul_ps(is3, _mm256_sub_ps(f[1], f[2]));
            C[j] = _mm256_mul_ps(_mm256_sub_ps(_mm256_fmsub_ps(two, f[0], f[1]), f[2]), third);
            Sc[j] = _mm256_mul_ps(is3, _mm256_sub_ps(f[4], f[5]));
            Cc[j] = _mm256_mul_ps(_mm256_sub_ps(_mm256_fmsub_ps(two, f[3], f[4]), f[5]), third);
            const __m256 sf = _mm256_add_ps(_mm256_add_ps(f[0], f[1]), f[2]);
            const __m256 sc = _mm256_add_ps(_mm256_add_ps(f[3], f[4]), f[5]);
            _mm256_storeu_ps(dm + o, _mm256_mul_ps(_mm256_sub_ps(sf, sc), third));
        }
        avx2::atan2p8n<U>(S, C, ph);
        avx2::atan2p8n<U>(Sc, Cc, phc);
#pragma GCC unroll 4
        for (int j = 0; j < U; ++j) {
            const int o = x + 8 * j;
            _mm256_storeu_ps(P + o, _mm256_mul_ps(ph[j], negInv2Pi));
            _mm256_storeu_ps(cue + o, _mm256_mul_ps(phc[j], cs));
            _mm256_storeu_ps(B + o, _mm256_sqrt_ps(_mm256_fmadd_ps(S[j], S[j], _mm256_mul_ps(C[j], C[j]))));
            _mm256_storeu_ps(Bc + o, _mm256_sqrt_ps(_mm256_fmadd_ps(Sc[j], Sc[j], _mm256_mul_ps(Cc[j], Cc[j]))));
        }
    }
    if (x < n) {
        const uchar* tail[6];
        for (int k = 0; k < 6; ++k) tail[k] = I[k] + x;
        blockRowBody(tail, n - x, cueScale, v, peak + x, P + x, cue + x, B + x, Bc + x, dm + x);
    }
}
#pragma GCC pop_options
#endif
SL_SIMD_DISPATCH_HAND_AVX2(void, blockRow,
                           (const uchar* const* I, int n, float cueScale, float* v, float* peak, float* P,
                            float* cue, float* B, float* Bc, float* dm),
                           (I, n, cueScale, v, peak, P, cue, B, Bc, dm))

// One 6-frame block row as float samples (linearised through a non-linear model) and the
// raw per-pixel peak.
void loadBlockRow(const uchar* const* I, int n, const GammaModel& model, float* v, float* peak) {
    toFloat6(I[0], I[1], I[2], I[3], I[4], I[5], n, v, v + n, v + 2 * n, v + 3 * n, v + 4 * n, v + 5 * n, peak);
    if (model.linear()) return;
    for (int x = 0; x < n; ++x) {
        float s[6];
        for (int k = 0; k < 6; ++k) s[k] = v[static_cast<size_t>(k) * n + x];
        model.linearise(s);
        for (int k = 0; k < 6; ++k) v[static_cast<size_t>(k) * n + x] = s[k];
    }
}

// One 6-frame block: the samples (linearised through the projector model unless it is linear),
// the raw per-pixel peak and the block quantities of blockBody.
void blockFrames(const uchar* const* I, int n, const GammaModel& model, float cueScale, float* v, float* peak,
                 float* P, float* cue, float* B, float* Bc, float* dm) {
    if (model.linear()) return blockRow(I, n, cueScale, v, peak, P, cue, B, Bc, dm);
    loadBlockRow(I, n, model, v, peak);
    block(v, n, cueScale, P, cue, B, Bc, dm);
}
}  // namespace

AxisMaps PhaseShiftDescatterDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const cv::Size size = frames[0].size();
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const float p = static_cast<float>(a.length) / E::kPeriods;
    const GammaModel& model = gammaModel(estimateGamma(frames, 0));
    const int n = size.width;
    // Per stripe: 6 sample rows, peak, P, z, B, Bc, dm, margin (~80 KB, cache-resident).
    auto decodeRow = [&](kernels::RowScratch& s, int y, float* coord, uchar* mask, uchar* shading) {
        float *v = s.row(0), *peak = s.row(6), *P = s.row(7), *z = s.row(8), *B = s.row(9), *Bc = s.row(10),
              *dm = s.row(11), *g = s.row(12);
        const uchar* I[6];
        for (int k = 0; k < 6; ++k) I[k] = frames[k].ptr<uchar>(y);
        blockFrames(I, n, model, float(E::kPeriods) * kInvTwoPi, v, peak, P, z, B, Bc, dm);
        choose(P, z, B, Bc, dm, peak, n, p, coord, g);
        finish(g, B, n, mask, shading);
    };
    // The cue wraps at the screen's edge, so the fine phase's noise can carry a pixel seeing one
    // end of the screen to the other (a whole axis off): the wrap guard of the one-period codes.
    kernels::RowScratch sampleScratch(13, n);
    const double K = kernels::measureWrapNoise(size.height, n, static_cast<float>(a.length),
                                               [&](int y, float* c, uchar* m, uchar* sh) {
                                                   decodeRow(sampleScratch, y, c, m, sh);
                                               });
    kernels::forRows(size.height, [&](int r0, int r1) {
        kernels::RowScratch s(13, n);
        for (int y = r0; y < r1; ++y) {
            decodeRow(s, y, out.coord.ptr<float>(y), out.mask.ptr<uchar>(y), out.shading.ptr<uchar>(y));
            kernels::maskWrapRow(out.coord.ptr<float>(y), out.shading.ptr<uchar>(y), static_cast<float>(a.length), K,
                                 n, out.mask.ptr<uchar>(y));
        }
    });
    return out;
}

DecodedMaps PhaseShiftDescatterDecoder::decode(const FrameSequence& frames) const {
    if (params_.dir != CodecDir::Both) return AxisDecoder::decode(frames);
    checkFrames(frames);
    const cv::Size size = frames[0].size();
    DecodedMaps out;
    out.up.create(size, CV_32F);
    out.vp.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const double W = params_.screenCols, H = params_.screenRows, Q = E::kOtherPeriod;
    const double ph = W / E::kPeriods, pv = H / E::kPeriods;
    // [1/ph 1/Q; 1/Q 1/pv] [c; r] = [nh; nv] (in periods)
    const double a11 = 1 / ph, a12 = 1 / Q, a21 = 1 / Q, a22 = 1 / pv;
    const double det = a11 * a22 - a12 * a21;
    const BothConsts k{float(W),         float(H),          float(ph),         float(pv),
                       float(a11),       float(a12),        float(a21),        float(a22),
                       float(a22 / det), float(-a12 / det), float(-a21 / det), float(a11 / det)};
    // One response model for the sequence, fitted on the horizontal block.
    const GammaModel& model = gammaModel(estimateGamma(&frames[0], 0));
    const int n = size.width;
    // Per stripe: 6 sample rows (reused per block), and per block peak, P, cue, B, Bc, dm.
    auto decodeRow = [&](kernels::RowScratch& s, int y, float* up, float* vp, uchar* mask, uchar* shading) {
        float* v = s.row(0);
        float *pkh = s.row(6), *fh = s.row(7), *c0 = s.row(8), *Bh = s.row(9), *Bch = s.row(10), *dmh = s.row(11);
        float *pkv = s.row(12), *fv = s.row(13), *r0v = s.row(14), *Bv = s.row(15), *Bcv = s.row(16),
              *dmv = s.row(17), *g = s.row(18);
        const uchar *Ih[6], *Iv[6];
        for (int j = 0; j < 6; ++j) Ih[j] = frames[j].ptr<uchar>(y), Iv[j] = frames[6 + j].ptr<uchar>(y);
        blockFrames(Ih, n, model, float(W) * kInvTwoPi, v, pkh, fh, c0, Bh, Bch, dmh);
        blockFrames(Iv, n, model, float(H) * kInvTwoPi, v, pkv, fv, r0v, Bv, Bcv, dmv);
        solve(fh, c0, Bh, pkh, fv, r0v, Bv, pkv, n, k, up, vp, g);
        finish(g, Bh, n, mask, shading);
    };
    // The wrap guard on both coordinates (each cue wraps at its screen edge; see decodeAxis),
    // each with its own noise, from the same sampled rows: the vertical pass reads the rows the
    // horizontal one decoded.
    struct Sampled {
        std::vector<float> up, vp;
        std::vector<uchar> mask, shading;
    };
    std::vector<Sampled> sampled(size.height);
    kernels::RowScratch sampleScratch(19, n);
    auto sampledRow = [&](int y) -> const Sampled& {
        Sampled& r = sampled[y];
        if (r.up.empty()) {
            r.up.resize(n), r.vp.resize(n), r.mask.resize(n), r.shading.resize(n);
            decodeRow(sampleScratch, y, r.up.data(), r.vp.data(), r.mask.data(), r.shading.data());
        }
        return r;
    };
    auto guardNoise = [&](float length, std::vector<float> Sampled::*coord) {
        return kernels::measureWrapNoise(size.height, n, length, [&](int y, float* c, uchar* m, uchar* sh) {
            const Sampled& r = sampledRow(y);
            std::copy((r.*coord).begin(), (r.*coord).end(), c);
            std::copy(r.mask.begin(), r.mask.end(), m);
            std::copy(r.shading.begin(), r.shading.end(), sh);
        });
    };
    const double Kh = guardNoise(float(W), &Sampled::up), Kv = guardNoise(float(H), &Sampled::vp);
    kernels::forRows(size.height, [&](int r0, int r1) {
        kernels::RowScratch s(19, n);
        for (int y = r0; y < r1; ++y) {
            uchar *m = out.mask.ptr<uchar>(y), *sh = out.shading.ptr<uchar>(y);
            decodeRow(s, y, out.up.ptr<float>(y), out.vp.ptr<float>(y), m, sh);
            kernels::maskWrapRow(out.up.ptr<float>(y), sh, float(W), Kh, n, m);
            kernels::maskWrapRow(out.vp.ptr<float>(y), sh, float(H), Kv, n, m);
        }
    });
    return out;
}

SL_REGISTER_CODEC("PhaseShiftDescatter", "2-D modulated 3-step phase shift, 16 periods, with a cue", 3,
                  false, PhaseShiftDescatterEncoder, PhaseShiftDescatterDecoder);

}  // namespace sl
