#include "core/codec/phase_shift_micro.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "core/codec/islands.h"
#include "core/codec/phase_kernels.h"
#include "core/error.h"
#include "core/util/shared_cache.h"
#include "core/util/simd_dispatch.h"

namespace sl {

const double PhaseShiftMicroEncoder::kPitches[10] = {75.02, 70.00, 71.32, 72.47, 73.72,
                                                     76.23, 77.35, 78.40, 79.22, 80.00};
namespace {
constexpr float kMinPitch = 70.0f;  // the shortest of kPitches
}  // namespace

cv::Mat PhaseShiftMicroEncoder::axisPattern(int k, const CodecAxis& a) const {
    if (k < 3) return kernels::phaseRowPattern(a.length, -2.0 * CV_PI * k / 3, kPitches[0]);
    const int i = k - 2;  // 1..9
    return kernels::phaseRowPattern(a.length, (i % 2) ? CV_PI : 0.0, kPitches[i]);
}

namespace {
constexpr int kBins = 128;  // quantisation of θ0 for the candidate tables

struct MicroTables {
    int K = 0, Kpad = 0;
    std::vector<float> T;     // [bin][i][k]: cos(2π(c0 + k p0)/p_i), 0 for padding
    std::vector<float> half;  // [bin][k]: ½ Σ_i T², +inf-like for candidates beyond the axis
    // The likelihood score of the linear decoder (see pass B): regressors t_j of the twelve
    // frames for candidate k, the three shifted frames' part being the same for every k.
    std::vector<float> Ts;      // [bin][i][k]: ±T with the frame's sign (the regressor t_{3+i})
    std::vector<int16_t> Tq;    // [bin][pair][k][2]: Ts·2¹⁴ of frames 2·pair and 2·pair + 1 (pair 4: frame 8, 0)
    std::vector<float> St;      // [bin][k]: Σ_j t_j over the twelve frames
    std::vector<float> invDen;  // [bin][k]: 1 / (Σ_j t_j² − (Σ_j t_j)²/12), 0 for padding
};

// Candidate j is period k = j − 1, for k = −1 … ⌈L/p0⌉: one period beyond each end of the axis.
// A pixel at the screen edge (or a mixed one straddling it) then matches the off-screen period
// and is masked by the coordinate range instead of matching the nearest on-screen period, 75 px
// off (θ0 of projector pixel 0 wraps to just below 2π).
MicroTables makeTables(int L) {
    const double* p = PhaseShiftMicroEncoder::kPitches;
    MicroTables t;
    t.K = static_cast<int>(std::ceil(L / p[0])) + 2;
    t.Kpad = (t.K + 7) / 8 * 8;
    if (t.Kpad > 32)
        throw CodecError("PhaseShiftMicro: axis of " + std::to_string(L) +
                         " px needs more than 32 period candidates (at most 2250 px supported)");
    t.T.assign(static_cast<size_t>(kBins) * 9 * t.Kpad, 0.0f);
    t.half.assign(static_cast<size_t>(kBins) * t.Kpad, 1e6f);
    t.Ts.assign(t.T.size(), 0.0f);
    t.Tq.assign(static_cast<size_t>(kBins) * 5 * t.Kpad * 2, 0);
    t.St.assign(t.half.size(), 0.0f);
    t.invDen.assign(t.half.size(), 0.0f);
    static const double sign[9] = {-1, 1, -1, 1, -1, 1, -1, 1, -1};
    for (int b = 0; b < kBins; ++b) {
        const double c0 = (b + 0.5) * p[0] / kBins;
        for (int k = 0; k < t.K; ++k) {
            const double c = c0 + (k - 1) * p[0];
            double h = 0, st = 0;
            for (int i = 0; i < 9; ++i) {
                const double cv = std::cos(2 * CV_PI * c / p[i + 1]);
                const float v = static_cast<float>(cv);
                t.T[(static_cast<size_t>(b) * 9 + i) * t.Kpad + k] = v;
                t.Ts[(static_cast<size_t>(b) * 9 + i) * t.Kpad + k] = static_cast<float>(sign[i] * cv);
                t.Tq[((static_cast<size_t>(b) * 5 + i / 2) * t.Kpad + k) * 2 + i % 2] =
                    static_cast<int16_t>(std::lround(sign[i] * cv * 16384.0));
                h += cv * cv;
                st += sign[i] * cv;
            }
            const size_t bk = static_cast<size_t>(b) * t.Kpad + k;
            t.half[bk] = static_cast<float>(0.5 * h);
            // The shifted frames add Σ cos(θ0 + 2πj/3) = 0 and Σ cos² = 3/2.
            t.St[bk] = static_cast<float>(st);
            t.invDen[bk] = static_cast<float>(1.0 / (h + 1.5 - st * st / 12));
        }
    }
    return t;
}
}  // namespace

namespace {
constexpr float kSign[9] = {-1, 1, -1, 1, -1, 1, -1, 1, -1};  // frames 3..11: φ_i = π for odd i
constexpr float kInvSqrt3 = 0.57735026918962576f;
// Margin of the best correspondence over the runner-up, in units of one frame's noise
// variance σ²: with RSS_k the residual sum of squares of candidate k (see pass B), a wrong
// candidate beats the true one by RSS_2 − RSS_1 > τ·σ² only with probability ≤ Φ(−√τ); τ = 25
// is a 5σ test (~3·10⁻⁷ per pixel).
constexpr float kMarginSigma2 = 25.0f;
// The best candidate's own residual: RSS_1 ~ σ²·χ²₉ for a pixel that sees one surface, which
// exceeds 33.7·σ² with probability 1e-4. A pixel on a depth edge mixes two surfaces' pitches
// into a vector that no single column explains; without this test such pixels passed the
// margin test with a wrong period (57 of 2400 mixed pixels up to 67 px off both surfaces in
// Robustness.MixedPixelsOnDepthEdges…).
constexpr float kResidualSigma2 = 33.7f;
// Plus the noise-free part of RSS_1 (the candidate table's phase steps before the refinement,
// pattern quantisation): kModelFloor·B², 0.02·B rms per frame.
constexpr float kModelFloor = 5e-3f;

// Best and runner-up candidate of one pixel: returns the best index, D1 and D2 (sums over the
// nine pitches). KP is the padded candidate count (compile-time, so the loops vectorise).
template <int KP>
inline int bestTwo(const float* v, const float* T, const float* H, float& d1, float& d2, int* others = nullptr) {
    float sc[KP];
    for (int k = 0; k < KP; ++k) sc[k] = -H[k];
    for (int i = 0; i < 9; ++i) {
        const float vi = v[i];
        const float* Ti = T + i * KP;
        for (int k = 0; k < KP; ++k) sc[k] += vi * Ti[k];
    }
    int best = 0;
    float m1 = sc[0], m2 = -3e38f;
    for (int k = 1; k < KP; ++k) {
        const float x = sc[k];
        if (x > m1) m2 = m1, m1 = x, best = k;
        else if (x > m2) m2 = x;
    }
    if (others) {  // the second and third best indices
        int i2 = -1, i3 = -1;
        for (int k = 0; k < KP; ++k) {
            if (k == best) continue;
            if (i2 < 0 || sc[k] > sc[i2]) i3 = i2, i2 = k;
            else if (i3 < 0 || sc[k] > sc[i3]) i3 = k;
        }
        others[0] = i2, others[1] = i3;
    }
    float vv = 0;
    for (int i = 0; i < 9; ++i) vv += v[i] * v[i];
    d1 = vv - 2.0f * m1;
    d2 = vv - 2.0f * m2;
    return best;
}
inline int bestTwoAny(const MicroTables& tab, const float* v, const float* T, const float* H,
                      float& d1, float& d2, int* others = nullptr) {
    return tab.Kpad == 32   ? bestTwo<32>(v, T, H, d1, d2, others)
           : tab.Kpad == 24 ? bestTwo<24>(v, T, H, d1, d2, others)
           : tab.Kpad == 16 ? bestTwo<16>(v, T, H, d1, d2, others)
                            : bestTwo<8>(v, T, H, d1, d2, others);
}

// Power law v^γ and its inverse as tables (linear interpolation over [0, 1]).
struct PowTable {
    static constexpr int kN = 1024;
    std::vector<float> t;
    PowTable(double e) : t(kN + 2) {
        for (int i = 0; i <= kN + 1; ++i) t[i] = static_cast<float>(std::pow(std::min(1.0, double(i) / kN), e));
    }
    float operator()(float x) const {  // x in [0, 1]
        const float f = x * kN;
        const int i = static_cast<int>(f);
        return t[i] + (f - i) * (t[i + 1] - t[i]);
    }
};

// Projector response v^γ (γ ≠ 1): the 3-step phase is corrected for the response's harmonics,
// offset A0 and gain G are fitted to the three shifted frames through v^γ, and each single
// frame is linearised, cos = 2·((I − A0)/G)^(1/γ) − 1, before the same candidate search.
// Returns false where the pixel cannot be evaluated.
// gammaPixel's fit of offset and gain through v^γ, and the linearised match's second and third
// candidates.
struct GammaFit {
    float A0 = 0, G = 1;
    int others[2] = {0, 0};  // the linearised match's second and third candidates
};
struct GammaModel {
    double gamma;
    kernels::GammaPhaseCorrection corr;
    PowTable fwd, inv;
    explicit GammaModel(double g) : gamma(g), corr(g), fwd(g), inv(1.0 / g) {}
};
bool gammaPixel(const uchar* const* I, int x, float measured, const GammaModel& gm,
                const MicroTables& tab, float binScale, float& theta, int& best, float& d1,
                float& d2, GammaFit* fit = nullptr) {
    theta = measured;
    gm.corr.apply(&theta, 1);
    // Model values of the three shifted frames (phase shifts +2πk/3, see the encoder).
    float s[3], ms = 0, mi = 0;
    for (int k = 0; k < 3; ++k) {
        s[k] = gm.fwd(0.5f + 0.5f * std::cos(theta + kernels::kTwoPi * k / 3));
        ms += s[k] / 3;
        mi += I[k][x] / 3.0f;
    }
    float sxx = 0, sxy = 0;
    for (int k = 0; k < 3; ++k) sxx += (s[k] - ms) * (s[k] - ms), sxy += (s[k] - ms) * (I[k][x] - mi);
    if (!(sxx > 1e-6f)) return false;
    const float G = sxy / sxx, A0 = mi - G * ms;
    if (!(G > 10)) return false;
    if (fit) fit->A0 = A0, fit->G = G;
    float v[9];
    const float invG = 1.0f / G;
    for (int i = 0; i < 9; ++i) {
        const float w = std::min(1.0f, std::max(0.0f, (I[3 + i][x] - A0) * invG));
        v[i] = kSign[i] * (2 * gm.inv(w) - 1);
    }
    int bin = static_cast<int>(theta * binScale);
    bin = bin < 0 ? 0 : (bin >= kBins ? kBins - 1 : bin);
    const float* T = tab.T.data() + static_cast<size_t>(bin) * 9 * tab.Kpad;
    const float* H = tab.half.data() + static_cast<size_t>(bin) * tab.Kpad;
    best = bestTwoAny(tab, v, T, H, d1, d2, fit ? fit->others : nullptr);
    return true;
}

// ---- Linear-projector row passes -----------------------------------------------------------
// Pass A (per pixel, vectorised): A, B, θ0 of the three shifted frames, the mean and the sum of
// squares of all twelve frames, the θ0 table bin, shading sat8(2B) and validity (2B > 20, no
// clipped sample).
struct RowBuffers {
    float *A, *B, *theta, *mean, *syy, *s1, *s2, *u, *y[9];
    int *bin, *k;
    int32_t* yp[5];  // frames 3 + 2p and 4 + 2p as int16 pairs (pass B's VNNI path)
    uchar* valid;
};

inline __attribute__((always_inline)) void microPhaseBody(const uchar* __restrict f0, const uchar* __restrict f1,
                                                          const uchar* __restrict f2, int n, float* __restrict A,
                                                          float* __restrict B, float* __restrict th,
                                                          float* __restrict sum, float* __restrict sq) {
    for (int x = 0; x < n; ++x) {
        const float i0 = f0[x], i1 = f1[x], i2 = f2[x];
        const float c = (2.0f / 3.0f) * (i0 - 0.5f * (i1 + i2)), s = kInvSqrt3 * (i2 - i1);
        A[x] = (i0 + i1 + i2) * (1.0f / 3.0f);
        B[x] = std::sqrt(c * c + s * s);
        th[x] = kernels::atan2p(s, c);
        sum[x] = i0 + i1 + i2;
        sq[x] = i0 * i0 + i1 * i1 + i2 * i2;
    }
}
inline __attribute__((always_inline)) void microBinBody(const float* __restrict th, const float* __restrict B,
                                                        const uchar* __restrict f0, const uchar* __restrict f1,
                                                        const uchar* __restrict f2, float binScale, int n,
                                                        int* __restrict bin, uchar* __restrict shading,
                                                        uchar* __restrict valid) {
    for (int x = 0; x < n; ++x) {
        const int q = static_cast<int>(th[x] * binScale);
        bin[x] = q < 0 ? 0 : (q >= kBins ? kBins - 1 : q);
    }
    for (int x = 0; x < n; ++x) {
        const float b = B[x], sh = 2.0f * b + 0.5f;
        shading[x] = static_cast<uchar>(sh > 255.0f ? 255.0f : sh);
        const uchar m = std::max(std::max(f0[x], f1[x]), f2[x]);
        valid[x] = (2.0f * b > 20.0f) & (m < 255) ? 1 : 0;
    }
}
// Two single frames a, b (frames 3 + 2p, 4 + 2p): moments, float copies, the int16 pair, clipping.
inline __attribute__((always_inline)) void microPairBody(const uchar* __restrict a, const uchar* __restrict b, int n,
                                                         float* __restrict sum, float* __restrict sq,
                                                         uchar* __restrict valid, float* __restrict ya,
                                                         float* __restrict yb, int32_t* __restrict pair) {
    for (int x = 0; x < n; ++x) {
        const float va = a[x], vb = b[x];
        ya[x] = va, yb[x] = vb;
        sum[x] += va + vb;
        sq[x] += va * va + vb * vb;
        pair[x] = static_cast<int32_t>(a[x]) | (static_cast<int32_t>(b[x]) << 16);
        valid[x] = (a[x] < 255) & (b[x] < 255) ? valid[x] : 0;
    }
}
// The last single frame (frame 11), with the mean of all twelve.
inline __attribute__((always_inline)) void microLastBody(const uchar* __restrict a, int n, float* __restrict sum,
                                                         float* __restrict sq, uchar* __restrict valid,
                                                         float* __restrict ya, int32_t* __restrict pair) {
    for (int x = 0; x < n; ++x) {
        const float va = a[x];
        ya[x] = va;
        sum[x] = (sum[x] + va) * (1.0f / 12);
        sq[x] += va * va;
        pair[x] = static_cast<int32_t>(a[x]);
        valid[x] = a[x] < 255 ? valid[x] : 0;
    }
}
#define SL_MICRO_A_ARGS const uchar *const *I, int n, float binScale, const RowBuffers &r, uchar *__restrict shading
#define SL_MICRO_A_CALL I, n, binScale, r, shading
inline __attribute__((always_inline)) void microPassABody(SL_MICRO_A_ARGS) {
    microPhaseBody(I[0], I[1], I[2], n, r.A, r.B, r.theta, r.mean, r.syy);
    microBinBody(r.theta, r.B, I[0], I[1], I[2], binScale, n, r.bin, shading, r.valid);
    for (int p = 0; p < 4; ++p)
        microPairBody(I[3 + 2 * p], I[4 + 2 * p], n, r.mean, r.syy, r.valid, r.y[2 * p], r.y[2 * p + 1], r.yp[p]);
    microLastBody(I[11], n, r.mean, r.syy, r.valid, r.y[8], r.yp[4]);
}

// Pass B (per pixel): the period candidate. For candidate k the model of the twelve frames is
// I_j = A + B·t_j with known regressors t_j (cos(θ0 + 2πj/3) for the shifted frames, ±cos of the
// candidate's column for the single frames) and A, B free: the least-squares fit leaves
//   RSS_k = Σ(I − Ī)² − q_k²/den_k,  q_k = Σ_j I_j t_j − Ī·Σ_j t_j,  den_k = Σ t² − (Σ t)²/12,
// so the candidate of maximum score_k = max(q_k, 0)²/den_k is the maximum-likelihood one with a
// positive gain B (q_k ≤ 0 would need B ≤ 0 and scores 0). Σ_j I_j t_j over the shifted frames is 3B/2 for every k. Writes k, score_1 and score_2 (the
// runner-up).
inline int bestTwoScores(const MicroTables& tab, int bin, const float* y, float mean, float s3,
                         float& s1, float& s2) {
    const int KP = tab.Kpad;
    const float* T = tab.Ts.data() + static_cast<size_t>(bin) * 9 * KP;
    const size_t o = static_cast<size_t>(bin) * KP;
    int best = 0;
    s1 = -1.0f, s2 = -1.0f;
    for (int k = 0; k < KP; ++k) {
        float q = s3 - tab.St[o + k] * mean;
        for (int i = 0; i < 9; ++i) q += y[i] * T[i * KP + k];
        const float qp = q > 0 ? q : 0.0f;
        const float sc = qp * qp * tab.invDen[o + k];
        if (sc > s1) s2 = s1, s1 = sc, best = k;
        else if (sc > s2) s2 = sc;
    }
    return best;
}

// Pass C (per pixel, vectorised): the coordinate of the chosen candidate, x0 = (θ0/2π + k)·p0,
// refined by one Gauss–Newton step of the twelve-frame model I_j = A + B·cos(2πx/p_j + δ_j)
// over (A, B, x) (normal equations of the linearisation, solved by Cramer's rule), then the
// mask: valid, a residual RSS_1 < 0.9·B² (the original's mean normalised residual < 0.1) and
// RSS_1 < 33.7·σ² + 5e-3·B² (χ²₉ at 1e-4 plus the model's own error),
// margin score_1 − score_2 = RSS_2 − RSS_1 > τ·σ² with σ² = α·Ī + β (the sequence's noise
// model), a refinement step under 2 px and the coordinate on the screen.
struct NoiseModel {
    float alpha = 0, beta = 1;  // one frame's variance α·I + β (DN²)
};
// sin and cos of 2π·t for 0 ≤ t < 2²¹ (|error| < 3e-5), branch-free. The half turns q = round(2t)
// come from the 1.5·2²³ rounding trick, whose sum also holds q's parity in its lowest mantissa
// bit: an odd q flips both signs. No float-integer conversion (one per cycle at most on
// common cores, three per call before).
inline __attribute__((always_inline)) void sinCos2Pi(float t, float& sn, float& cs) {
    const float magic = 12582912.f;
    const float m = 2.0f * t + magic;
    const float q = m - magic;                     // half turns
    const float u = kernels::kPi * (2.0f * t - q);  // [−π/2, π/2]
    const float u2 = u * u;
    const float sp = u * (1.0f + u2 * (-1.0f / 6 + u2 * (1.0f / 120 + u2 * (-1.0f / 5040 + u2 * (1.0f / 362880)))));
    const float cp = 1.0f + u2 * (-0.5f + u2 * (1.0f / 24 + u2 * (-1.0f / 720 + u2 * (1.0f / 40320))));
    uint32_t mb, sb, cb;
    std::memcpy(&mb, &m, 4);
    std::memcpy(&sb, &sp, 4);
    std::memcpy(&cb, &cp, 4);
    const uint32_t flip = mb << 31;
    sb ^= flip, cb ^= flip;
    std::memcpy(&sn, &sb, 4);
    std::memcpy(&cs, &cb, 4);
}

// Residual sums of squares (DN²) of the nine single frames for candidates cand[0 … count−1]
// through the forward model I = A0 + G·(½ ± ½cos(2πx/p_i))^γ at each candidate's exact column
// x. The linearised match weighs every frame alike, but near the dark floor of v^γ one grey
// level of noise moves a linearised value by a third of the cosine's range; in grey levels the
// noise is the same for every frame, so this is the likelihood that decides between the leading
// candidates. cand[0] must be valid, the others may be −1 (rss 1e30). One sine and cosine per
// frame; the other candidates' come by rotation, since they lie whole periods p0 apart.
inline void forwardRssOf(const uchar* const* I, int x, float theta, const int* cand, int count,
                         const GammaFit& fit, const GammaModel& gm, float* rss) {
    constexpr int kMaxShift = 40;  // candidates differ by fewer than 32 periods
    // (cos, sin) of 2π·Δ·p0/p_i for Δ = −kMaxShift … kMaxShift.
    static const std::vector<float> rot = [] {
        const double* P = PhaseShiftMicroEncoder::kPitches;
        std::vector<float> r(static_cast<size_t>(2 * kMaxShift + 1) * 9 * 2);
        for (int d = -kMaxShift; d <= kMaxShift; ++d)
            for (int i = 0; i < 9; ++i) {
                const double a = 2 * CV_PI * d * P[0] / P[i + 1];
                r[((d + kMaxShift) * 9 + i) * 2] = static_cast<float>(std::cos(a));
                r[((d + kMaxShift) * 9 + i) * 2 + 1] = static_cast<float>(std::sin(a));
            }
        return r;
    }();
    const double* P = PhaseShiftMicroEncoder::kPitches;
    const float col = (theta / kernels::kTwoPi + static_cast<float>(cand[0] - 1)) * static_cast<float>(P[0]);
    for (int c = 0; c < count; ++c) rss[c] = cand[c] >= 0 ? 0.0f : 1e30f;
    for (int i = 0; i < 9; ++i) {
        float sn, cs;
        sinCos2Pi(col / static_cast<float>(P[i + 1]) + 4.0f, sn, cs);  // + whole turns: t ≥ 0
        for (int c = 0; c < count; ++c) {
            if (cand[c] < 0) continue;
            const float* r = rot.data() + ((cand[c] - cand[0] + kMaxShift) * 9 + i) * 2;
            const float t = cs * r[0] - sn * r[1];
            const float e = I[3 + i][x] - (fit.A0 + fit.G * gm.fwd(0.5f + 0.5f * kSign[i] * t));
            rss[c] += e * e;
        }
    }
}

// The Gauss–Newton step on one row: u in/out; fail = 1 where the step failed. The three
// shifted frames' part of the normal equations is known in closed form: x0 reproduces their
// 3-step phase θ0 exactly, so with c_j = cos(θ0 + 2πj/3), g_j = −ω0·sin(θ0 + 2πj/3):
// Σc = Σg = Σcg = 0, Σc² = 3/2, Σg² = 3ω0²/2, ΣI = 3A, ΣI·c = 3B/2, ΣI·g = 0.
inline __attribute__((always_inline)) void microRefineBody(const float* const* y, const float* __restrict A,
                                                           const float* __restrict B, int n, float* __restrict u,
                                                           float* __restrict fail) {
    const double* P = PhaseShiftMicroEncoder::kPitches;
    float invP[10], omega[10];
    for (int i = 0; i < 10; ++i)
        invP[i] = static_cast<float>(1.0 / P[i]), omega[i] = static_cast<float>(2 * CV_PI / P[i]);
    const float *__restrict h0 = y[0], *__restrict h1 = y[1], *__restrict h2 = y[2];
    const float *__restrict h3 = y[3], *__restrict h4 = y[4], *__restrict h5 = y[5];
    const float *__restrict h6 = y[6], *__restrict h7 = y[7], *__restrict h8 = y[8];
    const float gg0 = 1.5f * omega[0] * omega[0];
    for (int x = 0; x < n; ++x) {
        const float x0 = u[x];
        // Sums of the normal equations for the regressors (1, c_j, g_j), g_j = −ω_j·s_j.
        float sc = 0, sg = 0, scc = 1.5f, scg = 0, sgg = gg0, sy = 3.0f * A[x], syc = 1.5f * B[x], syg = 0;
        auto add = [&](float c, float s, float w, float yv) {
            const float g = -w * s;
            sc += c, sg += g, scc += c * c, scg += c * g, sgg += g * g;
            sy += yv, syc += yv * c, syg += yv * g;
        };
        // Frames 3–11: ±cos(2πx/p_i).
        const float y9[9] = {h0[x], h1[x], h2[x], h3[x], h4[x], h5[x], h6[x], h7[x], h8[x]};
#pragma GCC unroll 9
        for (int i = 0; i < 9; ++i) {
            float sn, cs;
            sinCos2Pi(x0 * invP[i + 1], sn, cs);
            add(kSign[i] * cs, kSign[i] * sn, omega[i + 1], y9[i]);
        }
        // [12 sc sg; sc scc scg; sg scg sgg]·(A, B, e) = (sy, syc, syg), dx = e / B: Cramer's
        // rule, the common determinant cancels in the ratio.
        const float m01 = sc, m02 = sg, m11 = scc, m12 = scg, m22 = sgg;
        const float det = 12.0f * (m11 * m22 - m12 * m12) + m01 * (m02 * m12 - m01 * m22) +
                          m02 * (m01 * m12 - m02 * m11);
        const float detB = 12.0f * (syc * m22 - m12 * syg) - sy * (m01 * m22 - m12 * m02) +
                           m02 * (m01 * syg - syc * m02);
        const float detE = 12.0f * (m11 * syg - syc * m12) - m01 * (m01 * syg - syc * m02) +
                           sy * (m01 * m12 - m11 * m02);
        const float dx = detE / (detB + (detB >= 0 ? 1e-20f : -1e-20f));
        const bool ok = (det > 0) & (detB > 0) & (dx < 2.0f) & (dx > -2.0f);
        u[x] = ok ? x0 + dx : x0;
        fail[x] = ok ? 0.0f : 1.0f;
    }
}
inline __attribute__((always_inline)) void microStartBody(const float* __restrict th, const int* __restrict kk,
                                                          float p0, int n, float* __restrict u) {
    const float inv2pi = 1.0f / kernels::kTwoPi;
    for (int x = 0; x < n; ++x) u[x] = (th[x] * inv2pi + static_cast<float>(kk[x] - 1)) * p0;
}
inline __attribute__((always_inline)) void microMaskBody(const float* __restrict B, const float* __restrict mean,
                                                         const float* __restrict syy, const float* __restrict s1,
                                                         const float* __restrict s2, const uchar* __restrict valid,
                                                         const float* __restrict u, float alpha, float beta,
                                                         float edge, int n, float* __restrict coord,
                                                         uchar* __restrict mask) {
    for (int x = 0; x < n; ++x) {
        const float b2 = B[x] * B[x];
        const float rss = syy[x] - 12.0f * mean[x] * mean[x] - s1[x];
        const float var = alpha * mean[x] + beta;
        const bool ok = (valid[x] != 0) & (s1[x] > 0.0f) & (rss < 0.9f * b2) & (rss < kResidualSigma2 * var + kModelFloor * b2) &
                        (s1[x] - s2[x] > kMarginSigma2 * var) &
                        (coord[x] == 0.0f) & (u[x] < edge) & (u[x] >= -0.5f);
        mask[x] = ok ? 255 : 0;
        coord[x] = ok ? u[x] : 0.0f;
    }
}

#define SL_MICRO_C_ARGS                                                                      \
    int n, float p0, float length, const NoiseModel &nm, const RowBuffers &r, \
        float *__restrict coord, uchar *__restrict mask
#define SL_MICRO_C_CALL n, p0, length, nm, r, coord, mask
inline __attribute__((always_inline)) void microPassCBody(SL_MICRO_C_ARGS) {
    microStartBody(r.theta, r.k, p0, n, r.u);
    microRefineBody(r.y, r.A, r.B, n, r.u, coord);
    microMaskBody(r.B, r.mean, r.syy, r.s1, r.s2, r.valid, r.u, nm.alpha, nm.beta, length - 0.5f, n, coord, mask);
}

void microPassBBase(const uchar* const* I, const MicroTables& tab, int n, const RowBuffers& r) {
    for (int x = 0; x < n; ++x) {
        if (!r.valid[x]) {
            r.k[x] = 0, r.s1[x] = 0, r.s2[x] = 0;
            continue;
        }
        float y[9];
        for (int i = 0; i < 9; ++i) y[i] = I[3 + i][x];
        r.k[x] = bestTwoScores(tab, r.bin[x], y, r.mean[x], 1.5f * r.B[x], r.s1[x], r.s2[x]);
    }
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#pragma GCC push_options
#pragma GCC optimize("fp-contract=fast")
inline float keyToFloat(int key) {  // keys are non-negative scores with the index in bits 0-4
    float f;
    std::memcpy(&f, &key, sizeof f);
    return f;
}
// Pass B with AVX2 or AVX-512 VNNI on int16 pairs: Σ_i y_i·t_ik with the tables scaled by 2¹⁴
// (error below 10⁻⁴ DN): per eight candidates five loads and pair products (vpmaddwd and an add,
// or one VNNI dot product) instead of nine loads and FMAs, from tables half the size (a pixel's
// candidates come from L2: the float tables of the 128 bins fill 150 kB). With AVX2 this is
// ~5 % of the whole decode faster than the float kernel it replaced.
// The scores of one pixel from its pair sums acc (R registers of 8 candidates), as
// order-preserving integer keys with the candidate index in the low 5 bits (2⁻¹⁸ of the score,
// far below the margin test's resolution): top two per lane, then across lanes, with no index
// search. Writes k, score 1 and score 2 of pixel x.
template <int KP>
__attribute__((target("avx2,fma"), always_inline)) inline void storeTopTwo(const MicroTables& tab, size_t o,
                                                                           const __m256i* acc, int x,
                                                                           const RowBuffers& r) {
    constexpr int R = KP / 8;
    const __m256i lowest = _mm256_set1_epi32(INT32_MIN), clear5 = _mm256_set1_epi32(~31);
    const float *St = tab.St.data(), *invDen = tab.invDen.data();
    const __m256 scale = _mm256_set1_ps(1.0f / 16384);
    const __m256 mean = _mm256_set1_ps(r.mean[x]), s3 = _mm256_set1_ps(1.5f * r.B[x]);
    __m256i key[R];
    for (int j = 0; j < R; ++j) {
        const __m256 q = _mm256_fmadd_ps(_mm256_cvtepi32_ps(acc[j]), scale,
                                         _mm256_fnmadd_ps(_mm256_loadu_ps(St + o + 8 * j), mean, s3));
        // q ≤ 0 (a negative gain) is no fit: score 0, like the padding (invDen = 0).
        const __m256 qp = _mm256_max_ps(q, _mm256_setzero_ps());
        const __m256 v = _mm256_mul_ps(_mm256_mul_ps(qp, qp), _mm256_loadu_ps(invDen + o + 8 * j));
        // Non-negative floats order like their bit patterns.
        const __m256i idx = _mm256_add_epi32(_mm256_set1_epi32(8 * j), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
        key[j] = _mm256_or_si256(_mm256_and_si256(_mm256_castps_si256(v), clear5), idx);
    }
    // Top two per lane: pairs of registers first, then their merges (a tree, not a chain).
    __m256i k1, k2;
    if (R == 1) {
        k1 = key[0], k2 = lowest;
    } else {
        __m256i t1[R / 2], t2[R / 2];
        for (int j = 0; j < R / 2; ++j)
            t1[j] = _mm256_max_epi32(key[2 * j], key[2 * j + 1]), t2[j] = _mm256_min_epi32(key[2 * j], key[2 * j + 1]);
        k1 = t1[0], k2 = t2[0];
        for (int j = 1; j < R / 2; ++j) {
            k2 = _mm256_max_epi32(_mm256_min_epi32(k1, t1[j]), _mm256_max_epi32(k2, t2[j]));
            k1 = _mm256_max_epi32(k1, t1[j]);
        }
        if (R % 2) {
            k2 = _mm256_max_epi32(k2, _mm256_min_epi32(k1, key[R - 1]));
            k1 = _mm256_max_epi32(k1, key[R - 1]);
        }
    }
    // Top two across lanes in one tree: (a1, a2) ∪ (b1, b2) → (max(a1, b1), max(min(a1, b1), a2, b2)).
    {
        __m256i b1v = _mm256_permute2x128_si256(k1, k1, 1), b2v = _mm256_permute2x128_si256(k2, k2, 1);
        k2 = _mm256_max_epi32(_mm256_min_epi32(k1, b1v), _mm256_max_epi32(k2, b2v));
        k1 = _mm256_max_epi32(k1, b1v);
        b1v = _mm256_shuffle_epi32(k1, _MM_SHUFFLE(1, 0, 3, 2)), b2v = _mm256_shuffle_epi32(k2, _MM_SHUFFLE(1, 0, 3, 2));
        k2 = _mm256_max_epi32(_mm256_min_epi32(k1, b1v), _mm256_max_epi32(k2, b2v));
        k1 = _mm256_max_epi32(k1, b1v);
        b1v = _mm256_shuffle_epi32(k1, _MM_SHUFFLE(2, 3, 0, 1)), b2v = _mm256_shuffle_epi32(k2, _MM_SHUFFLE(2, 3, 0, 1));
        k2 = _mm256_max_epi32(_mm256_min_epi32(k1, b1v), _mm256_max_epi32(k2, b2v));
        k1 = _mm256_max_epi32(k1, b1v);
    }
    const int b1 = _mm256_cvtsi256_si32(k1);
    const int b2 = _mm256_cvtsi256_si32(k2);
    r.k[x] = b1 & 31;
    r.s1[x] = keyToFloat(b1);
    r.s2[x] = keyToFloat(b2);
}
// The valid pixels of a row chunk with vpmaddwd; the products of a pair need no accumulation
// chain (the add has latency 1). (Two pixels side by side were no faster: the compiler spills.)
template <int KP>
__attribute__((target("avx2,fma"))) void microPassBMaddT(const MicroTables& tab, int n, const RowBuffers& r) {
    constexpr int R = KP / 8;
    for (int x = 0; x < n; ++x) {
        if (!r.valid[x]) {
            r.k[x] = 0, r.s1[x] = 0, r.s2[x] = 0;
            continue;
        }
        const size_t o = static_cast<size_t>(r.bin[x]) * KP;
        const int16_t* T = tab.Tq.data() + o * 10;
        __m256i acc[R];
        for (int j = 0; j < R; ++j) acc[j] = _mm256_setzero_si256();
        for (int p = 0; p < 5; ++p) {
            const __m256i yv = _mm256_set1_epi32(r.yp[p][x]);
            for (int j = 0; j < R; ++j) {
                const __m256i t = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(T + (p * KP + 8 * j) * 2));
                acc[j] = _mm256_add_epi32(acc[j], _mm256_madd_epi16(yv, t));
            }
        }
        storeTopTwo<KP>(tab, o, acc, x, r);
    }
}
template <int KP>
__attribute__((target("avx2,fma,avx512f,avx512vl,avx512vnni"))) void microPassBVnniT(const MicroTables& tab, int n,
                                                                                   const RowBuffers& r) {
    constexpr int R = KP / 8;
    const int16_t* Tq = tab.Tq.data();
    for (int x = 0; x < n; ++x) {
        if (!r.valid[x]) {
            r.k[x] = 0, r.s1[x] = 0, r.s2[x] = 0;
            continue;
        }
        const size_t o = static_cast<size_t>(r.bin[x]) * KP;
        const int16_t* T = Tq + o * 10;
        // Two partial sums per register: the dot product accumulates (a latency chain).
        __m256i acc[R], acc2[R];
        for (int j = 0; j < R; ++j) acc[j] = _mm256_setzero_si256(), acc2[j] = _mm256_setzero_si256();
        for (int p = 0; p < 5; ++p) {
            const __m256i yv = _mm256_set1_epi32(r.yp[p][x]);
            for (int j = 0; j < R; ++j) {
                const __m256i t = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(T + (p * KP + 8 * j) * 2));
                if (p % 2) acc2[j] = _mm256_dpwssd_epi32(acc2[j], yv, t);
                else acc[j] = _mm256_dpwssd_epi32(acc[j], yv, t);
            }
        }
        for (int j = 0; j < R; ++j) acc[j] = _mm256_add_epi32(acc[j], acc2[j]);
        storeTopTwo<KP>(tab, o, acc, x, r);
    }
}
bool haveVnni() {
    static const bool yes = [] {
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx512vnni") && __builtin_cpu_supports("avx512vl");
    }();
    return yes;
}
#pragma GCC pop_options
#endif

void microPassB(const uchar* const* I, const MicroTables& tab, int n, const RowBuffers& r) {
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
    const int level = simd::activeLevel();
    if (level >= 2 && haveVnni() && tab.Kpad == 32) return microPassBVnniT<32>(tab, n, r);
    if (level >= 2 && haveVnni() && tab.Kpad == 16) return microPassBVnniT<16>(tab, n, r);
    if (level >= 1) {
        switch (tab.Kpad) {
            case 32: return microPassBMaddT<32>(tab, n, r);
            case 24: return microPassBMaddT<24>(tab, n, r);
            case 16: return microPassBMaddT<16>(tab, n, r);
            default: return microPassBMaddT<8>(tab, n, r);
        }
    }
#endif
    microPassBBase(I, tab, n, r);
}

// Passes A and C: AVX-512, AVX2 + FMA or baseline builds of the bodies, picked at run time.
SL_SIMD_DISPATCH(void, microPassA, (SL_MICRO_A_ARGS), (SL_MICRO_A_CALL))
SL_SIMD_DISPATCH(void, microPassC, (SL_MICRO_C_ARGS), (SL_MICRO_C_CALL))

// Per-stripe scratch for the row passes.
struct RowScratchMicro {
    std::vector<float> f;
    std::vector<int> i;
    std::vector<uchar> u8;
    RowBuffers r;
    explicit RowScratchMicro(int n) : f(static_cast<size_t>(17) * n), i(static_cast<size_t>(7) * n), u8(n) {
        float* p = f.data();
        for (int k = 0; k < 9; ++k) r.y[k] = p + (8 + k) * n;
        r.A = p, r.B = p + n, r.theta = p + 2 * n, r.mean = p + 3 * n, r.syy = p + 4 * n;
        r.s1 = p + 5 * n, r.s2 = p + 6 * n, r.u = p + 7 * n;
        r.bin = i.data(), r.k = i.data() + n;
        for (int k = 0; k < 5; ++k) r.yp[k] = i.data() + (2 + k) * n;
        r.valid = u8.data();
    }
};

// What a sparse sample of the sequence (every 32nd row, every 16th column) tells before the
// decode: the mean capped match residual for γ = 1 (comparable with gammaResidual) and the
// noise model.
struct SampleStats {
    double residual = 1e9;
    NoiseModel noise;
    std::vector<cv::Point> pixels;  // the sampled well-lit, unclipped pixels
};

// Noise model from the sample: for the chosen candidate RSS_1/9 estimates one frame's variance
// (twelve frames, three parameters; it includes model errors such as the table's phase
// quantisation, which matter for the margin test alike). Medians of it in brightness bins
// (medians, so that wrong or mixed matches do not count), divided by the median of χ²₉/9
// (0.934), are fitted by a line α·Ī + β weighted by the bins' counts (shot noise makes the
// variance grow with the brightness).
NoiseModel fitNoise(const std::vector<std::pair<float, float>>& s) {
    NoiseModel nm;
    constexpr int kAB = 16;
    std::vector<std::vector<float>> bins(kAB);
    for (const auto& [a, r] : s) bins[std::min(kAB - 1, std::max(0, static_cast<int>(a / 16)))].push_back(r);
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    std::vector<float> all;
    for (int b = 0; b < kAB; ++b) {
        auto& v = bins[b];
        all.insert(all.end(), v.begin(), v.end());
        if (v.size() < 20) continue;
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        const double med = v[v.size() / 2] / 0.934, x = 16.0 * b + 8, w = double(v.size());
        sw += w, sx += w * x, sy += w * med, sxx += w * x * x, sxy += w * x * med;
    }
    double overall = 1.0;
    if (!all.empty()) {
        std::nth_element(all.begin(), all.begin() + all.size() / 2, all.end());
        overall = all[all.size() / 2] / 0.934;
    }
    const double den = sw * sxx - sx * sx;
    if (sw > 0 && den > 1e-9 * sw * sw) {
        const double alpha = (sw * sxy - sx * sy) / den;
        const double beta = (sy - alpha * sx) / sw;
        if (alpha > 0) {
            nm.alpha = static_cast<float>(alpha);
            nm.beta = static_cast<float>(std::max(beta, 0.25 * overall));
        } else {
            nm.beta = static_cast<float>(overall);
        }
    } else {
        nm.beta = static_cast<float>(overall);
    }
    nm.beta = std::max(nm.beta, 0.1f);  // at least the 8-bit quantisation (1/12 DN²)
    return nm;
}

SampleStats sampleSequence(const cv::Mat* frames, const MicroTables& tab, float binScale) {
    SampleStats st;
    const int n = frames[0].cols;
    RowScratchMicro s(n);
    std::vector<uchar> shade(n);
    std::vector<std::pair<float, float>> noise;
    double sum = 0;
    for (int y = 8; y < frames[0].rows; y += 32) {
        const uchar* I[12];
        for (int k = 0; k < 12; ++k) I[k] = frames[k].ptr<uchar>(y);
        microPassA(I, n, binScale, s.r, shade.data());
        for (int x = 4; x < n; x += 16) {
            if (!s.r.valid[x]) continue;
            const float A = s.r.A[x], B = s.r.B[x];
            float v[9], yv[9], d1, d2, s1, s2;
            for (int i = 0; i < 9; ++i) yv[i] = I[3 + i][x], v[i] = kSign[i] * (yv[i] - A) / B;
            const float* T = tab.T.data() + static_cast<size_t>(s.r.bin[x]) * 9 * tab.Kpad;
            const float* H = tab.half.data() + static_cast<size_t>(s.r.bin[x]) * tab.Kpad;
            bestTwoAny(tab, v, T, H, d1, d2);
            st.pixels.emplace_back(x, y);
            sum += std::min(d1 / 9.0f, 0.2f);
            bestTwoScores(tab, s.r.bin[x], yv, s.r.mean[x], 1.5f * B, s1, s2);
            const float rss = s.r.syy[x] - 12.0f * s.r.mean[x] * s.r.mean[x] - s1;
            noise.emplace_back(s.r.mean[x], rss / 9.0f);
        }
    }
    if (st.pixels.size() > 50) st.residual = sum / st.pixels.size();
    st.noise = fitNoise(noise);
    return st;
}

// Candidate tables per axis length and power-law models per γ (in tenths), built once and
// shared by all decoders (they depend on nothing else).
const MicroTables& tablesFor(int length) {
    return sharedByKey<MicroTables>(length, [&] { return makeTables(length); });
}
const GammaModel& gammaModel(double gamma) {
    const long key = std::lround(gamma * 10);
    return sharedByKey<GammaModel>(key, [&] { return GammaModel(key / 10.0); });
}

// gammaPixel of a sampled pixel p; I receives its rows (twelve pointers).
bool gammaSample(const cv::Mat* frames, cv::Point p, const GammaModel& gm, const MicroTables& tab, float binScale,
                 const uchar** I, float& theta, int& best, float& d1, float& d2, GammaFit* fit = nullptr) {
    for (int k = 0; k < 12; ++k) I[k] = frames[k].ptr<uchar>(p.y);
    const float i0 = I[0][p.x], i1 = I[1][p.x], i2 = I[2][p.x];
    const float C = (2.0f / 3.0f) * (i0 - 0.5f * (i1 + i2)), S = kInvSqrt3 * (i2 - i1);
    return gammaPixel(I, p.x, kernels::atan2p(S, C), gm, tab, binScale, theta, best, d1, d2, fit);
}

// Mean capped match residual of the sampled pixels for a trial γ.
double gammaResidual(const cv::Mat* frames, const std::vector<cv::Point>& pixels, double gamma,
                     const MicroTables& tab, float binScale) {
    const GammaModel& gm = gammaModel(gamma);
    double sum = 0;
    long count = 0;
    for (const cv::Point& p : pixels) {
        const uchar* I[12];
        float theta, d1, d2;
        int best;
        if (!gammaSample(frames, p, gm, tab, binScale, I, theta, best, d1, d2)) continue;
        sum += std::min(d1 / 9.0f, 0.2f);
        ++count;
    }
    return count > 50 ? sum / count : 1e9;
}

// One frame's noise variance κ (DN²) of a sequence seen through a fitted γ: the median over the
// sampled pixels of the best candidate's forward residual over nine (forwardRssOf), divided by
// the median of χ²₉/9 (0.934).
float gammaNoise(const cv::Mat* frames, const std::vector<cv::Point>& pixels, const GammaModel& gm,
                 const MicroTables& tab, float binScale) {
    std::vector<float> s;
    s.reserve(pixels.size());
    for (const cv::Point& p : pixels) {
        const uchar* I[12];
        float theta, d1, d2, rss;
        int best;
        GammaFit fit;
        if (!gammaSample(frames, p, gm, tab, binScale, I, theta, best, d1, d2, &fit)) continue;
        forwardRssOf(I, p.x, theta, &best, 1, fit, gm, &rss);
        s.push_back(rss / 9.0f);
    }
    if (s.size() < 50) return 0.0f;
    std::nth_element(s.begin(), s.begin() + s.size() / 2, s.end());
    return s[s.size() / 2] / 0.934f;
}
}  // namespace

AxisMaps PhaseShiftMicroDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const MicroTables& tab = tablesFor(a.length);
    const float p0 = static_cast<float>(PhaseShiftMicroEncoder::kPitches[0]);
    const cv::Size size = frames[0].size();
    const int n = size.width;
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const float binScale = kBins / kernels::kTwoPi;
    // Projector response: the γ (1 to 3 in steps of 0.1) whose model leaves the smallest match
    // residual on a sparse sample; γ = 1 unless another one fits clearly better. Linear
    // projectors are the common case: two probes (γ 1.5 and 2.2) decide whether the full search
    // is needed at all, which keeps its cost off ordinary decodes.
    const SampleStats st = sampleSequence(frames, tab, binScale);
    double gamma = 1.0;
    {
        const double r1 = st.residual;
        const double probe = std::min(gammaResidual(frames, st.pixels, 1.5, tab, binScale),
                                      gammaResidual(frames, st.pixels, 2.2, tab, binScale));
        if (probe < 0.75 * r1) {
            double bestR = r1;
            for (int g = 11; g <= 30; ++g) {
                const double r = gammaResidual(frames, st.pixels, g / 10.0, tab, binScale);
                if (r < bestR) bestR = r, gamma = g / 10.0;
            }
            if (!(bestR < 0.5 * r1)) gamma = 1.0;
        }
    }
    const bool linear = gamma == 1.0;
    const GammaModel& gm = gammaModel(gamma);
    const float kappa = linear ? 0.0f : gammaNoise(frames, st.pixels, gm, tab, binScale);
    // Rows are processed in chunks of 256 pixels, so that the passes' scratch (~25 kB) stays in
    // the L1 cache between them.
    constexpr int kChunk = 256;
    // A pixel that mixes two surfaces can match a wrong column whole periods away; such pixels
    // come in specks (kernels::IslandFilter), separated by half the shortest pitch.
    kernels::IslandFilter islands(out.coord, out.mask, 0.5f * kMinPitch, kernels::kMinIslandArea);
    kernels::forRows(size.height, [&](int r0, int r1) {
        RowScratchMicro s(kChunk);
        for (int y = r0; y < r1; ++y) {
            for (int x0 = 0; x0 < n; x0 += kChunk) {
                const int len = std::min(kChunk, n - x0);
                const uchar* I[12];
                for (int k = 0; k < 12; ++k) I[k] = frames[k].ptr<uchar>(y) + x0;
                float* u = out.coord.ptr<float>(y) + x0;
                uchar* m = out.mask.ptr<uchar>(y) + x0;
                microPassA(I, len, binScale, s.r, out.shading.ptr<uchar>(y) + x0);
                if (linear) {
                    microPassB(I, tab, len, s.r);
                    microPassC(len, p0, float(a.length), st.noise, s.r, u, m);
                    continue;
                }
                // Non-linear projector: per-pixel linearisation through the fitted γ (no
                // refinement: the twelve-frame model above is linear in the pattern).
                for (int x = 0; x < len; ++x) {
                    float theta = 0, d1 = 1e9f, d2 = 1e9f;
                    int best = 0;
                    GammaFit fit;
                    const bool ok = s.r.valid[x] &&
                                    gammaPixel(I, x, s.r.theta[x], gm, tab, binScale, theta, best, d1, d2, &fit);
                    // The three leading candidates of the linearised match are scored again in
                    // grey levels (forwardRssOf); the best must beat the others by the linear
                    // decoder's likelihood margin, τ·κ.
                    float margin = 0;
                    if (ok) {
                        int cand[3] = {best, fit.others[0], fit.others[1]};
                        for (int& c : cand) c = c < tab.K ? c : -1;  // padding is no candidate
                        float r[3];
                        forwardRssOf(I, x, theta, cand, 3, fit, gm, r);
                        int b = 0;
                        for (int c = 1; c < 3; ++c)
                            if (r[c] < r[b]) b = c;
                        float next = 1e30f;
                        for (int c = 0; c < 3; ++c)
                            if (c != b) next = std::min(next, r[c]);
                        best = cand[b];
                        margin = next - r[b];
                    }
                    const float coord = (theta / kernels::kTwoPi + best - 1) * p0;
                    const bool good = ok && d1 < 0.9f && margin > kMarginSigma2 * kappa &&
                                      coord < a.length - 0.5f && coord >= -0.5f;
                    u[x] = good ? coord : 0.0f;
                    m[x] = good ? 255 : 0;
                }
            }
            islands.addRow(r0, y);
        }
    });
    islands.finish();
    return out;
}

SL_REGISTER_CODEC("PhaseShiftMicro", "micro phase shifting, 10 pitches around 75 px (12 patterns)", 3,
                  false, PhaseShiftMicroEncoder, PhaseShiftMicroDecoder);

}  // namespace sl
