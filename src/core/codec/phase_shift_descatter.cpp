#include "core/codec/phase_shift_descatter.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "core/codec/phase_chain.h"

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

// acos on [-1, 1], branch-free (Abramowitz & Stegun 4.4.46, |error| < 2e-8 in exact arithmetic,
// ~1e-5 rad in float next to ±1, where the decoder masks anyway).
inline float acosp(float x) {
    const float ax = std::fabs(x);
    const float p = ((((((-0.0012624911f * ax + 0.0066700901f) * ax - 0.0170881256f) * ax + 0.0308918810f) * ax -
                        0.0501743046f) * ax + 0.0889789874f) * ax - 0.2145988016f) * ax + 1.5707963050f;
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
        resp_.resize(kRespBins + 1);
        for (int b = 0; b <= kRespBins; ++b)
            resp_[b] = static_cast<float>(std::pow(0.5 + 0.5 * std::cos(2 * CV_PI * b / kRespBins), gamma));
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
    static constexpr int kPhaseBins = 1024, kRespBins = 1024, kInvBins = 4096;
    bool linear_;
    std::vector<float> phase_, resp_, inv_;
};

// For a linear projector the fine amplitude is half the cue's at every pixel (blur or scatter
// may lower that ratio, but uniformly, not with the phase); a wrong response model makes it
// vary with the phases. Spread = mean absolute deviation of the ratio from its median over a
// sparse grid of about 4000 pixels (at least every 8th pixel of every 8th row).
double spreadFor(const cv::Mat* frames, int first, double gamma) {
    const GammaModel model(gamma);
    const int rows = frames[0].rows, cols = frames[0].cols;
    const int step = std::max(8, static_cast<int>(std::sqrt(double(rows) * cols / 4000.0)));
    std::vector<float> r;
    r.reserve(static_cast<size_t>(rows / step + 1) * (cols / step + 1));
    const uchar* I[6];
    for (int y = step / 4; y < rows; y += step) {
        for (int k = 0; k < 6; ++k) I[k] = frames[first + k].ptr<uchar>(y);
        for (int x = step / 8; x < cols; x += step) {
            float v[6];
            uchar peak = 0;
            for (int k = 0; k < 6; ++k) v[k] = I[k][x], peak = std::max(peak, I[k][x]);
            if (peak >= 255) continue;
            if (!model.linear()) model.linearise(v);
            const float S = kInvSqrt3 * (v[1] - v[2]), C = (2 * v[0] - v[1] - v[2]) / 3.0f;
            const float Sc = kInvSqrt3 * (v[4] - v[5]), Cc = (2 * v[3] - v[4] - v[5]) / 3.0f;
            const float Bc = std::sqrt(Sc * Sc + Cc * Cc);
            if (3 * Bc < 50.0f) continue;
            r.push_back(std::sqrt(S * S + C * C) / Bc);
        }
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
    const double r1 = spreadFor(frames, first, 1.0);
    const double r11 = spreadFor(frames, first, 1.1);
    if (!(r11 < r1)) return 1.0;
    double best = r11;
    int bestG = 11;
    auto tryG = [&](int g) {
        if (g < 11 || g > 30) return;
        const double r = spreadFor(frames, first, g / 10.0);
        if (r < best) best = r, bestG = g;
    };
    for (int g = 14; g <= 30; g += 3) tryG(g);
    const int c = bestG;
    for (int g : {c - 1, c + 1}) if (g != 11) tryG(g);
    return best < 0.5 * r1 ? bestG / 10.0 : 1.0;
}

// --- Row kernels (branch-free; compiled for AVX2 + FMA and for baseline x86-64) ---

// Single axis. z = cue coordinate in periods; P = −φ/2π (φ: standard 3-step phase of the fine
// frames, which measures −(a + b)); A = acos(cos(a − b))/2π. Candidates for a/2π are
// ½(P ± A) + m/2 (m integer): per sign the one nearest to z is z + δ, δ in [−¼, ¼], and the
// other sign's distance is the second best (the m ± 1 candidates are at least ¼ away).
template <typename T>
inline __attribute__((always_inline)) void singleRowBody(const T* __restrict f0, const T* __restrict f1,
                                                         const T* __restrict f2, const T* __restrict c0,
                                                         const T* __restrict c1, const T* __restrict c2,
                                                         const uchar* __restrict peak, int n, float p,
                                                         float* __restrict tP, float* __restrict tZ,
                                                         float* __restrict tX, float* __restrict tG,
                                                         float* __restrict u, uchar* __restrict m,
                                                         uchar* __restrict sh) {
    const float zScale = float(E::kPeriods) * kInvTwoPi;
    const float maxBest = 0.6f * kInvTwoPi, minGap = 0.25f * kInvTwoPi;
    // Pass 1: the two 3-step phases, amplitudes and cos(a − b) (two short loops keep the
    // register pressure low enough for the vectorised code not to spill).
    for (int x = 0; x < n; ++x) {
        const float F0 = f0[x], F1 = f1[x], F2 = f2[x], C0 = c0[x], C1 = c1[x], C2 = c2[x];
        float pk;
        if constexpr (std::is_same_v<T, uchar>) {
            pk = std::max(std::max(std::max(F0, F1), std::max(F2, C0)), std::max(C1, C2));
        } else {
            pk = peak[x];
        }
        const float S = kInvSqrt3 * (F1 - F2), C = (2 * F0 - F1 - F2) * (1.f / 3);
        const float Sc = kInvSqrt3 * (C1 - C2), Cc = (2 * C0 - C1 - C2) * (1.f / 3);
        const float Bc = std::sqrt(Sc * Sc + Cc * Cc);
        const float dm = ((F0 + F1 + F2) - (C0 + C1 + C2)) * (1.f / 3);
        tP[x] = -kernels::atan2p(S, C) * kInvTwoPi;
        tZ[x] = kernels::atan2p(Sc, Cc) * zScale;
        // A pixel without cue amplitude gets a huge |x| and is masked.
        tX[x] = 2.f * dm / std::max(Bc, 1e-20f);
        const float sv = 3.f * std::sqrt(S * S + C * C);
        sh[x] = static_cast<uchar>(sv > 255.f ? 255.f : sv + 0.5f);
        tG[x] = std::min(sv - 25.f, 255.f - pk);  // 3B > 25, no clipped sample
    }
    // Pass 2: candidates and tests.
    for (int x = 0; x < n; ++x) {
        const float P = tP[x], z = tZ[x], xr = tX[x];
        const float xc = xr < -1.f ? -1.f : (xr > 1.f ? 1.f : xr);
        const float A = acosp(xc) * kInvTwoPi;
        const float hm = 0.5f * (P - A) - z, hp = 0.5f * (P + A) - z;
        const float dMinus = hm - 0.5f * rnd(2.f * hm), dPlus = hp - 0.5f * rnd(2.f * hp);
        const float am = std::fabs(dMinus), ap = std::fabs(dPlus);
        // Ties go to the minus sign (the original's first candidate).
        const float best = std::min(am, ap), second = std::max(am, ap);
        const float coord = z + (am <= ap ? dMinus : dPlus);
        u[x] = coord * p;
        // Every test as a margin that must be positive; one comparison of their minimum keeps
        // the loop vectorisable: sin α > 0.15, best < 0.6 rad, second > best + 0.25 rad,
        // 0 <= coordinate < L, |x| < 1.2 (and pass 1's).
        const float g2 = std::min(0.9775f - xc * xc, maxBest - best);
        const float g3 = std::min(second - best - minGap, coord + 1e-6f);
        const float g4 = std::min(float(E::kPeriods) - coord, 1.2f - std::fabs(xr));
        const float g = std::min(std::min(tG[x], g2), std::min(g3, g4));
        m[x] = static_cast<uchar>(g > 0.f ? 255.f : 0.f);
    }
}

struct BothConsts {
    float W, H, ph, pv, a11, a12, a21, a22, i11, i12, i21, i22;
};

// Both directions: the two fine phases give nh = c/ph + r/Q and nv = c/Q + r/pv (periods);
// the periods are chosen with the cues, then the 2x2 system is solved exactly.
template <typename T>
inline __attribute__((always_inline)) void bothRowBody(const T* __restrict h0, const T* __restrict h1,
                                                       const T* __restrict h2, const T* __restrict h3,
                                                       const T* __restrict h4, const T* __restrict h5,
                                                       const T* __restrict v0, const T* __restrict v1,
                                                       const T* __restrict v2, const T* __restrict v3,
                                                       const T* __restrict v4, const T* __restrict v5,
                                                       const uchar* __restrict pkh, const uchar* __restrict pkv,
                                                       int n, const BothConsts& k, float* __restrict up,
                                                       float* __restrict vp, uchar* __restrict m,
                                                       uchar* __restrict sh) {
    const float W = k.W, H = k.H, qh = 0.25f * k.ph, qv = 0.25f * k.pv;
    const float a11 = k.a11, a12 = k.a12, a21 = k.a21, a22 = k.a22;
    const float i11 = k.i11, i12 = k.i12, i21 = k.i21, i22 = k.i22;
    for (int x = 0; x < n; ++x) {
        float peakH, peakV;
        if constexpr (std::is_same_v<T, uchar>) {
            const uchar a = h0[x] > h1[x] ? h0[x] : h1[x], b = h2[x] > h3[x] ? h2[x] : h3[x];
            const uchar c = h4[x] > h5[x] ? h4[x] : h5[x], ab = a > b ? a : b;
            peakH = ab > c ? ab : c;
            const uchar d = v0[x] > v1[x] ? v0[x] : v1[x], e = v2[x] > v3[x] ? v2[x] : v3[x];
            const uchar f = v4[x] > v5[x] ? v4[x] : v5[x], de = d > e ? d : e;
            peakV = de > f ? de : f;
        } else {
            peakH = pkh[x];
            peakV = pkv[x];
        }
        const float H0 = h0[x], H1 = h1[x], H2 = h2[x], H3 = h3[x], H4 = h4[x], H5 = h5[x];
        const float V0 = v0[x], V1 = v1[x], V2 = v2[x], V3 = v3[x], V4 = v4[x], V5 = v5[x];
        const float Sh = kInvSqrt3 * (H1 - H2), Ch = (2 * H0 - H1 - H2) * (1.f / 3);
        const float Sv = kInvSqrt3 * (V1 - V2), Cv = (2 * V0 - V1 - V2) * (1.f / 3);
        const float Bh2 = Sh * Sh + Ch * Ch, Bv2 = Sv * Sv + Cv * Cv;
        const float fh = -kernels::atan2p(Sh, Ch) * kInvTwoPi, fv = -kernels::atan2p(Sv, Cv) * kInvTwoPi;
        const float c0 = kernels::atan2p(kInvSqrt3 * (H4 - H5), (2 * H3 - H4 - H5) * (1.f / 3)) * (W * kInvTwoPi);
        const float r0 = kernels::atan2p(kInvSqrt3 * (V4 - V5), (2 * V3 - V4 - V5) * (1.f / 3)) * (H * kInvTwoPi);
        const float nh = fh + rnd(c0 * a11 + r0 * a12 - fh);
        const float nv = fv + rnd(r0 * a22 + c0 * a21 - fv);
        const float c = i11 * nh + i12 * nv, r = i21 * nh + i22 * nv;
        up[x] = c;
        vp[x] = r;
        const float sv = 3.f * std::sqrt(Bh2);
        sh[x] = static_cast<uchar>(sv > 255.f ? 255.f : sv + 0.5f);
        // 3B > 25 on both blocks, i.e. 9B² > 625.
        const bool ok = (9.f * Bh2 > 625.f) & (9.f * Bv2 > 625.f) & (peakH < 255.f) & (peakV < 255.f) &
                        (std::fabs(c - c0) < qh) & (std::fabs(r - r0) < qv) & (c > -0.5f) & (c < W) &
                        (r > -0.5f) & (r < H);
        m[x] = ok ? 255 : 0;
    }
}

#define SL_SINGLE_ARGS(T)                                                                          \
    const T *__restrict f0, const T *__restrict f1, const T *__restrict f2, const T *__restrict c0, \
        const T *__restrict c1, const T *__restrict c2, const uchar *__restrict peak, int n, float p,  \
        float *__restrict tP, float *__restrict tZ, float *__restrict tX, float *__restrict tG,         \
        float *__restrict u, uchar *__restrict m, uchar *__restrict sh
#define SL_SINGLE_CALL f0, f1, f2, c0, c1, c2, peak, n, p, tP, tZ, tX, tG, u, m, sh
#define SL_BOTH_ARGS(T)                                                                             \
    const T *__restrict h0, const T *__restrict h1, const T *__restrict h2, const T *__restrict h3,  \
        const T *__restrict h4, const T *__restrict h5, const T *__restrict v0, const T *__restrict v1, \
        const T *__restrict v2, const T *__restrict v3, const T *__restrict v4, const T *__restrict v5, \
        const uchar *__restrict pkh, const uchar *__restrict pkv, int n, const BothConsts &k,         \
        float *__restrict up, float *__restrict vp, uchar *__restrict m, uchar *__restrict sh
#define SL_BOTH_CALL h0, h1, h2, h3, h4, h5, v0, v1, v2, v3, v4, v5, pkh, pkv, n, k, up, vp, m, sh

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#pragma GCC push_options
#pragma GCC optimize("fp-contract=fast")
template <typename T>
__attribute__((target("avx2,fma"))) void singleRowAvx2(SL_SINGLE_ARGS(T)) {
    singleRowBody<T>(SL_SINGLE_CALL);
}
template <typename T>
__attribute__((target("avx2,fma"))) void bothRowAvx2(SL_BOTH_ARGS(T)) {
    bothRowBody<T>(SL_BOTH_CALL);
}
#pragma GCC pop_options
bool haveAvx2() {
    static const bool yes = [] {
        __builtin_cpu_init();
        return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    }();
    return yes;
}
template <typename T>
void singleRow(SL_SINGLE_ARGS(T)) {
    if (haveAvx2()) singleRowAvx2<T>(SL_SINGLE_CALL);
    else singleRowBody<T>(SL_SINGLE_CALL);
}
template <typename T>
void bothRow(SL_BOTH_ARGS(T)) {
    if (haveAvx2()) bothRowAvx2<T>(SL_BOTH_CALL);
    else bothRowBody<T>(SL_BOTH_CALL);
}
#else
template <typename T>
void singleRow(SL_SINGLE_ARGS(T)) { singleRowBody<T>(SL_SINGLE_CALL); }
template <typename T>
void bothRow(SL_BOTH_ARGS(T)) { bothRowBody<T>(SL_BOTH_CALL); }
#endif

// Linearised samples of one 6-frame block row (through a non-linear model) and their raw peak.
void lineariseRow(const uchar* const* I, int n, const GammaModel& model, float* const* out, uchar* peak) {
    for (int x = 0; x < n; ++x) {
        float v[6];
        uchar pk = 0;
        for (int k = 0; k < 6; ++k) v[k] = I[k][x], pk = std::max(pk, I[k][x]);
        model.linearise(v);
        for (int k = 0; k < 6; ++k) out[k][x] = v[k];
        peak[x] = pk;
    }
}
}  // namespace

AxisMaps PhaseShiftDescatterDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const cv::Size size = frames[0].size();
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const float p = static_cast<float>(a.length) / E::kPeriods;
    const GammaModel model(estimateGamma(frames, 0));
    const int n = size.width;
    kernels::forRows(size.height, [&](int r0, int r1) {
        std::vector<float> buf(model.linear() ? 0 : 6 * static_cast<size_t>(n)), tmp(4 * static_cast<size_t>(n));
        std::vector<uchar> peak(model.linear() ? 0 : n);
        float *tP = tmp.data(), *tZ = tP + n, *tX = tZ + n, *tG = tX + n;
        float* lin[6];
        for (int k = 0; k < 6 && !model.linear(); ++k) lin[k] = buf.data() + static_cast<size_t>(k) * n;
        for (int y = r0; y < r1; ++y) {
            const uchar* I[6];
            for (int k = 0; k < 6; ++k) I[k] = frames[k].ptr<uchar>(y);
            float* u = out.coord.ptr<float>(y);
            uchar *m = out.mask.ptr<uchar>(y), *sh = out.shading.ptr<uchar>(y);
            if (model.linear()) {
                singleRow<uchar>(I[0], I[1], I[2], I[3], I[4], I[5], nullptr, n, p, tP, tZ, tX, tG, u, m, sh);
            } else {
                lineariseRow(I, n, model, lin, peak.data());
                singleRow<float>(lin[0], lin[1], lin[2], lin[3], lin[4], lin[5], peak.data(), n, p, tP, tZ, tX, tG, u,
                                 m, sh);
            }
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
    const GammaModel model(estimateGamma(&frames[0], 0));
    const int n = size.width;
    kernels::forRows(size.height, [&](int r0, int r1) {
        std::vector<float> buf(model.linear() ? 0 : 12 * static_cast<size_t>(n));
        std::vector<uchar> peak(model.linear() ? 0 : 2 * static_cast<size_t>(n));
        float* lin[12];
        for (int j = 0; j < 12 && !model.linear(); ++j) lin[j] = buf.data() + static_cast<size_t>(j) * n;
        for (int y = r0; y < r1; ++y) {
            const uchar* I[12];
            for (int j = 0; j < 12; ++j) I[j] = frames[j].ptr<uchar>(y);
            float *up = out.up.ptr<float>(y), *vp = out.vp.ptr<float>(y);
            uchar *m = out.mask.ptr<uchar>(y), *sh = out.shading.ptr<uchar>(y);
            if (model.linear()) {
                bothRow<uchar>(I[0], I[1], I[2], I[3], I[4], I[5], I[6], I[7], I[8], I[9], I[10], I[11], nullptr,
                               nullptr, n, k, up, vp, m, sh);
            } else {
                lineariseRow(I, n, model, lin, peak.data());
                lineariseRow(I + 6, n, model, lin + 6, peak.data() + n);
                bothRow<float>(lin[0], lin[1], lin[2], lin[3], lin[4], lin[5], lin[6], lin[7], lin[8], lin[9],
                               lin[10], lin[11], peak.data(), peak.data() + n, n, k, up, vp, m, sh);
            }
        }
    });
    return out;
}

SL_REGISTER_CODEC("PhaseShiftDescatter", "2-D modulated 3-step phase shift, 16 periods, with a cue", 3,
                  false, PhaseShiftDescatterEncoder, PhaseShiftDescatterDecoder);

}  // namespace sl
