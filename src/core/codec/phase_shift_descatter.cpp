#include "core/codec/phase_shift_descatter.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/codec/avx2_math.h"
#include "core/codec/avx512_math.h"
#include "core/codec/islands.h"
#include "core/codec/phase_chain.h"
#include "core/codec/phase_tools.h"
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
    // The tables and their bin counts, for the vector builds of linearise (descatter_simd.inc).
    struct Tables {
        const float *phase, *resp, *inv;
        int phaseBins, respBins, invBins;
    };
    Tables tables() const {
        return {phase_.data(), resp_.data(), inv_.data(), kPhaseBins, kRespBins, kInvBins};
    }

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
// scaled by `cueScale` per radian, the fine and cue amplitudes, the mean difference of the
// fine and cue frames.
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
// 2·dm/Bc. Candidates for a/2π are ½(P + sA) + m/2 (s = ±1, m integer), and b/2π = P − a/2π
// is then ½(P − sA) modulo ½. The sign s is the real question: the two candidates are a and b
// themselves, the column phase and the phase of the other axis, swapped. The cue alone can
// tell them apart only where they lie far apart and the cue is bright, so the decoder learns
// the field of b, which is smooth over a surface (it follows the projector coordinate along the
// other axis), from the pixels the cue decides with a wide margin, and then lets that field
// pick s at every pixel (OtherPhasePrior); m is then the candidate nearest to the cue.
//
// The two candidates' b as unit phasors at twice its angle (b counts modulo half a turn):
// e^{i4πb} = e^{i2πP}·e^{−isα}, with e^{i2πP} = (C − iS)/B and cos α = xc, sin α = √(1 − xc²).
SL_AI void candidatePhasors(float S, float C, float B, float xc, float& pr, float& pi, float& mr, float& mi) {
    const float inv = 1.f / std::max(B, 1e-20f);
    const float cu = C * inv, su = -S * inv, sa = std::sqrt(std::max(0.f, 1.f - xc * xc));
    pr = cu * xc + su * sa, pi = su * xc - cu * sa;  // s = +1
    mr = cu * xc - su * sa, mi = su * xc + cu * sa;  // s = −1
}
// cos(a − b) from the mean difference and the cue amplitude (huge where the cue is dark).
SL_AI float cosDiff(float dm, float Bc) { return 2.f * dm / std::max(Bc, 1e-20f); }
// The pixel's own tests: 3B > 25, no clipped sample, |cos(a − b)| < 1.2 (as margins > 0).
SL_AI float ownMargin(float B, float peak, float xr) {
    return std::min(std::min(3.f * B - 25.f, 255.f - peak), 1.2f - std::fabs(xr));
}

// The sample for the field of b, first round: the cue's own choice of s where it is clear
// (the nearest candidate within 0.6 rad of the cue, sin α > 0.15, and the other sign's nearest
// candidate at least 0.12 periods further), as sgn = s or 0; and both candidates' phasors for
// the second round (zero where the pixel fails its own tests). From the block quantities and the
// six samples v (for the fine frames' sums S, C; B·e^{iφ} = C + iS).
SL_AI void cueSampleBody(const float* __restrict Pp, const float* __restrict zp, const float* __restrict Bp,
                         const float* __restrict Bcp, const float* __restrict dmp, const float* __restrict pk,
                         const float* __restrict v, int n, float* __restrict sgn, float* __restrict pr,
                         float* __restrict pi, float* __restrict mr, float* __restrict mi) {
    const float maxBest = 0.6f * kInvTwoPi;
    const float *f0 = v, *f1 = v + n, *f2 = v + 2 * n;
    for (int x = 0; x < n; ++x) {
        const float S = kInvSqrt3 * (f1[x] - f2[x]), C = (2 * f0[x] - f1[x] - f2[x]) * (1.f / 3);
        const float xr = cosDiff(dmp[x], Bcp[x]);
        const float xc = xr < -1.f ? -1.f : (xr > 1.f ? 1.f : xr);
        const float A = acosp(xc) * kInvTwoPi, P = Pp[x], z = zp[x];
        const float hm = 0.5f * (P - A) - z, hp = 0.5f * (P + A) - z;
        const float am = std::fabs(hm - 0.5f * rnd(2.f * hm)), ap = std::fabs(hp - 0.5f * rnd(2.f * hp));
        const float own = ownMargin(Bp[x], pk[x], xr);
        const float clear = std::min(std::min(own, 0.9775f - xc * xc),
                                     std::min(maxBest - std::min(am, ap), std::fabs(am - ap) - 0.12f));
        sgn[x] = clear > 0.f ? (ap < am ? 1.f : -1.f) : 0.f;
        float a, b, c, d;
        candidatePhasors(S, C, Bp[x], xc, a, b, c, d);
        const bool keep = own > 0.f;
        pr[x] = keep ? a : 0.f, pi[x] = keep ? b : 0.f, mr[x] = keep ? c : 0.f, mi[x] = keep ? d : 0.f;
    }
}

// The field of b along a row (see OtherPhaseField::segments): segment j covers the pixels
// [16j − 8, 16j + 8) within the row, where the field is F + (x − o)·D with o = 16j − 8 its
// origin (outside the row for the first segment); per segment (Fc, Fs, Fd, Dc, Ds, Dd): the
// summed phasor (c, s) and the summed weight d of the neighbouring blocks, whose ratio is the
// field's mean phasor.
constexpr int kFieldBlock = 16;
SL_AI int segmentOrigin(int j) { return kFieldBlock * j - kFieldBlock / 2; }
SL_AI void segmentRange(int j, int n, int& x0, int& x1) {
    x0 = std::max(0, segmentOrigin(j));
    x1 = std::min(n, segmentOrigin(j) + kFieldBlock);
}

// The second round: s from the first round's field (R: the length of its summed phasor, d its
// weight) where the nearer candidate is within 0.03 turns of the field (b's half turn) and the
// other one at least 0.075 away; sgn = s or 0.
SL_AI void fieldSampleBody(const float* __restrict pr, const float* __restrict pi, const float* __restrict mr,
                           const float* __restrict mi, const float* __restrict seg, int nseg, int n,
                           float* __restrict sgn) {
    const float nearCos = 0.92978f, farCos = 0.58779f;  // cos(4π·0.03), cos(4π·0.075)
    for (int j = 0; j < nseg; ++j) {
        int x0, x1;
        segmentRange(j, n, x0, x1);
        const float* f = seg + 6 * j;
        const float Fc = f[0], Fs = f[1], Fd = f[2], Dc = f[3], Ds = f[4], Dd = f[5];
        const int o = segmentOrigin(j);
        for (int x = x0; x < x1; ++x) {
            const float t = float(x - o), pc = Fc + t * Dc, ps = Fs + t * Ds, pd = Fd + t * Dd;
            const float R = std::sqrt(pc * pc + ps * ps);
            const float dp = pr[x] * pc + pi[x] * ps, dn = mr[x] * pc + mi[x] * ps;
            const float best = std::max(dp, dn), other = std::min(dp, dn);
            const float ok = std::min(R - 0.5f * pd, std::min(best - nearCos * R, farCos * R - other));
            sgn[x] = ok > 0.f ? (dp >= dn ? 1.f : -1.f) : 0.f;
        }
    }
}

// A row's samples for the field, summed per block (see OtherPhaseField::add): out gets
// (Σ cos, Σ sin, count) of the chosen candidates' phasors per block of 16 pixels, each sum
// taken as a fixed tree (so that it vectorises without reassociation).
SL_AI void blockSumsBody(const float* __restrict sgn, const float* __restrict pr, const float* __restrict pi,
                         const float* __restrict mr, const float* __restrict mi, int n, float* __restrict out) {
    for (int x0 = 0, b = 0; x0 < n; x0 += kFieldBlock, ++b) {
        const int m = std::min(kFieldBlock, n - x0);
        float c[kFieldBlock] = {}, s[kFieldBlock] = {}, w[kFieldBlock] = {};
        for (int t = 0; t < m; ++t) {
            const float v = sgn[x0 + t], plus = v > 0.f ? 1.f : 0.f, minus = v < 0.f ? 1.f : 0.f;
            c[t] = plus * pr[x0 + t] + minus * mr[x0 + t];
            s[t] = plus * pi[x0 + t] + minus * mi[x0 + t];
            w[t] = plus + minus;
        }
        for (int h = kFieldBlock / 2; h >= 1; h /= 2)
            for (int t = 0; t < h; ++t) c[t] += c[t + h], s[t] += s[t + h], w[t] += w[t + h];
        out[3 * b] = c[0], out[3 * b + 1] = s[0], out[3 * b + 2] = w[0];
    }
}

// The field of b along a row as three rows (summed phasor fc + i·fs, weight fd) from its
// segments (see fieldSampleBody); the inner segments are a full block wide.
SL_AI void expandFieldBody(const float* __restrict seg, int nseg, int n, float* __restrict fc,
                           float* __restrict fs, float* __restrict fd) {
    for (int j = 0; j < nseg; ++j) {
        int x0, x1;
        segmentRange(j, n, x0, x1);
        const float* f = seg + 6 * j;
        const float Fc = f[0], Fs = f[1], Fd = f[2], Dc = f[3], Ds = f[4], Dd = f[5];
        if (x1 - x0 == kFieldBlock) {
            for (int t = 0; t < kFieldBlock; ++t) {
                fc[x0 + t] = Fc + float(t) * Dc, fs[x0 + t] = Fs + float(t) * Ds, fd[x0 + t] = Fd + float(t) * Dd;
            }
        } else {
            for (int x = x0; x < x1; ++x) {
                const float t = float(x - segmentOrigin(j));
                fc[x] = Fc + t * Dc, fs[x] = Fs + t * Ds, fd[x] = Fd + t * Dd;
            }
        }
    }
}

// The decode of one row, from the six samples (v: six rows of n) and the field of b at every
// pixel (fc, fs, fd: its summed phasor and weight, see OtherPhaseField::expand): s from the
// field (the nearer candidate within 0.05 turns of it, R >= 0.5), m from the cue (the
// candidate within 0.15 periods of it). Writes the coordinate, the mask margins g (> 0: valid)
// and gc (the pixel's own tests only; see finishAxisBody) and the fine amplitude B.
// Also masked: sin α < 0.3, where acos turns a small bias of cos(a − b) (the pattern's 8-bit
// truncation, blur of its difference term) into a large one of α, and the two signs'
// candidates come too close for the field to part them reliably; and the 2 px either side of
// the cue's wrap at the screen's edge (coordinates −0.5 ≡ L − 0.5), where the fine phase's
// noise can put a pixel at the wrong end. One pass, so the block quantities stay in registers.
SL_AI void decodeRowKernelBody(const float* __restrict v, const float* __restrict pk, const float* __restrict fc,
                      const float* __restrict fs, const float* __restrict fd, int n, float cueScale, float p,
                      float L, float* __restrict u, float* __restrict g, float* __restrict gc,
                      float* __restrict Bo) {
    const float fieldCos2 = 0.65451f;  // cos²(4π·0.05)
    const float *f0 = v, *f1 = v + n, *f2 = v + 2 * n, *c0 = v + 3 * n, *c1 = v + 4 * n, *c2 = v + 5 * n;
    for (int x = 0; x < n; ++x) {
        const float F0 = f0[x], F1 = f1[x], F2 = f2[x], C0 = c0[x], C1 = c1[x], C2 = c2[x];
        const float S = kInvSqrt3 * (F1 - F2), C = (2 * F0 - F1 - F2) * (1.f / 3);
        const float Sc = kInvSqrt3 * (C1 - C2), Cc = (2 * C0 - C1 - C2) * (1.f / 3);
        // The cue only picks the half period: the coarse atan2 (error < 0.013 periods here).
        const float P = -kernels::atan2p(S, C) * kInvTwoPi, z = pstools::atan2pCoarse(Sc, Cc) * cueScale;
        const float B2 = S * S + C * C, B = std::sqrt(B2), Bc = std::sqrt(Sc * Sc + Cc * Cc);
        const float dm = ((F0 + F1 + F2) - (C0 + C1 + C2)) * (1.f / 3);
        const float pc = fc[x], ps = fs[x], pd = fd[x];
        const float xr = cosDiff(dm, Bc);
        const float xc = xr < -1.f ? -1.f : (xr > 1.f ? 1.f : xr);
        const float A = acosp(xc) * kInvTwoPi;
        // The candidates' phasors as in candidatePhasors, times B (no division): the choice and
        // the tests below depend on their directions only. dp − dn = 2·sin α·q.
        const float sa = std::sqrt(std::max(0.f, 1.f - xc * xc));
        const float r = C * pc - S * ps, q = -S * pc - C * ps;
        const float dp = xc * r + sa * q, dn = xc * r - sa * q;
        const float best = std::max(dp, dn), R2 = pc * pc + ps * ps;
        const float a = 0.5f * (P + (dp >= dn ? A : -A));
        const float h = a - z, dz = h - 0.5f * rnd(2.f * h);
        const float coord = (z + dz) * p;
        u[x] = coord;
        Bo[x] = B;
        // Margins, positive where a test passes (only their signs are used). gc: the pixel's
        // own tests, a field there (R ≥ ½·pd) and a coordinate on the screen; g: also sin α ≥
        // 0.3, the field within 0.05 turns of the chosen candidate (best ≥ cos(0.2π)·B·R), the
        // cue within 0.15 periods, 2 px from the wrap.
        const float m0 = std::min(std::min(ownMargin(B, pk[x], xr), R2 - 0.25f * pd * pd),
                                  std::min(coord + 0.5f, L - 0.5f - coord));
        const float g1 = std::min(0.91f - xc * xc, std::min(best, best * best - fieldCos2 * B2 * R2));
        const float g2 = std::min(0.15f - std::fabs(dz), std::min(coord - 1.5f, L - 2.5f - coord));
        gc[x] = m0;
        g[x] = std::min(m0, std::min(g1, g2));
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

// The single axis: keep = 255 where g > 0, conn = 255 where gc > 0 (the island filter's
// connectivity), shading = sat8(3B).
SL_AI void finishAxisBody(const float* __restrict g, const float* __restrict gc, const float* __restrict B, int n,
                          uchar* __restrict keep, uchar* __restrict conn, uchar* __restrict sh) {
    for (int x = 0; x < n; ++x) {
        keep[x] = static_cast<uchar>(g[x] > 0.f ? 255.f : 0.f);
        conn[x] = static_cast<uchar>(gc[x] > 0.f ? 255.f : 0.f);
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
#define SL_EXPAND_ARGS \
    (const float* __restrict seg, int nseg, int n, float* __restrict fc, float* __restrict fs, float* __restrict fd)
#define SL_EXPAND_CALL (seg, nseg, n, fc, fs, fd)
#define SL_DECODE_ARGS                                                                             \
    (const float* __restrict v, const float* __restrict pk, const float* __restrict fc,               \
     const float* __restrict fs, const float* __restrict fd, int n, float cueScale, float p, float L, \
     float* __restrict u, float* __restrict g, float* __restrict gc, float* __restrict Bo)
#define SL_DECODE_CALL (v, pk, fc, fs, fd, n, cueScale, p, L, u, g, gc, Bo)
#define SL_CUE_SAMPLE_ARGS                                                                             \
    (const float* __restrict Pp, const float* __restrict zp, const float* __restrict Bp,               \
     const float* __restrict Bcp, const float* __restrict dmp, const float* __restrict pk,             \
     const float* __restrict v, int n, float* __restrict sgn,                                          \
     float* __restrict pr, float* __restrict pi, float* __restrict mr, float* __restrict mi)
#define SL_CUE_SAMPLE_CALL (Pp, zp, Bp, Bcp, dmp, pk, v, n, sgn, pr, pi, mr, mi)
#define SL_FIELD_SAMPLE_ARGS                                                                           \
    (const float* __restrict pr, const float* __restrict pi, const float* __restrict mr,               \
     const float* __restrict mi, const float* __restrict seg, int nseg, int n, float* __restrict sgn)
#define SL_FIELD_SAMPLE_CALL (pr, pi, mr, mi, seg, nseg, n, sgn)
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
SL_SIMD_DISPATCH(void, decodeRowKernel, SL_DECODE_ARGS, SL_DECODE_CALL)
SL_SIMD_DISPATCH(void, expandField, SL_EXPAND_ARGS, SL_EXPAND_CALL)
#if defined(SL_HAVE_AVX2_KERNELS)
// blockSums by hand: the compilers' builds reduce each block through the stack.
__attribute__((target("avx2,fma"))) void blockSumsAvx2(const float* __restrict sgn, const float* __restrict pr,
                                                       const float* __restrict pi, const float* __restrict mr,
                                                       const float* __restrict mi, int n, float* __restrict out) {
    const int full = n / kFieldBlock;
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.f);
    auto hsum = [](__m256 v) __attribute__((target("avx2,fma"))) {
        __m128 a = _mm_add_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1));
        a = _mm_add_ps(a, _mm_movehl_ps(a, a));
        return _mm_cvtss_f32(_mm_add_ss(a, _mm_shuffle_ps(a, a, 1)));
    };
    for (int b = 0; b < full; ++b) {
        __m256 c = zero, s = zero, w = zero;
        for (int h = 0; h < 2; ++h) {
            const int x = kFieldBlock * b + 8 * h;
            const __m256 v = _mm256_loadu_ps(sgn + x);
            const __m256 plus = _mm256_cmp_ps(v, zero, _CMP_GT_OQ), minus = _mm256_cmp_ps(v, zero, _CMP_LT_OQ);
            c = _mm256_add_ps(c, _mm256_blendv_ps(_mm256_and_ps(minus, _mm256_loadu_ps(mr + x)), _mm256_loadu_ps(pr + x), plus));
            s = _mm256_add_ps(s, _mm256_blendv_ps(_mm256_and_ps(minus, _mm256_loadu_ps(mi + x)), _mm256_loadu_ps(pi + x), plus));
            w = _mm256_add_ps(w, _mm256_and_ps(_mm256_or_ps(plus, minus), one));
        }
        out[3 * b] = hsum(c), out[3 * b + 1] = hsum(s), out[3 * b + 2] = hsum(w);
    }
    const int x0 = full * kFieldBlock;
    if (x0 < n) blockSumsBody(sgn + x0, pr + x0, pi + x0, mr + x0, mi + x0, n - x0, out + 3 * full);
}
SL_AVX512_BEGIN
void blockSumsAvx512(const float* __restrict sgn, const float* __restrict pr, const float* __restrict pi,
                     const float* __restrict mr, const float* __restrict mi, int n, float* __restrict out) {
    const int full = n / kFieldBlock;
    const __m512 zero = _mm512_setzero_ps(), one = _mm512_set1_ps(1.f);
    for (int b = 0; b < full; ++b) {
        const int x = kFieldBlock * b;
        const __m512 v = _mm512_loadu_ps(sgn + x);
        const __mmask16 plus = _mm512_cmp_ps_mask(v, zero, _CMP_GT_OQ), minus = _mm512_cmp_ps_mask(v, zero, _CMP_LT_OQ);
        const __m512 c = _mm512_mask_loadu_ps(_mm512_maskz_loadu_ps(minus, mr + x), plus, pr + x);
        const __m512 s = _mm512_mask_loadu_ps(_mm512_maskz_loadu_ps(minus, mi + x), plus, pi + x);
        out[3 * b] = _mm512_reduce_add_ps(c), out[3 * b + 1] = _mm512_reduce_add_ps(s);
        out[3 * b + 2] = _mm512_reduce_add_ps(_mm512_maskz_mov_ps(plus | minus, one));
    }
    const int x0 = full * kFieldBlock;
    if (x0 < n) blockSumsBody(sgn + x0, pr + x0, pi + x0, mr + x0, mi + x0, n - x0, out + 3 * full);
}
SL_AVX512_END
#endif
SL_SIMD_DISPATCH_HAND(void, blockSums,
                      (const float* __restrict sgn, const float* __restrict pr, const float* __restrict pi,
                       const float* __restrict mr, const float* __restrict mi, int n, float* __restrict out),
                      (sgn, pr, pi, mr, mi, n, out))
SL_SIMD_DISPATCH(void, cueSample, SL_CUE_SAMPLE_ARGS, SL_CUE_SAMPLE_CALL)
SL_SIMD_DISPATCH(void, fieldSample, SL_FIELD_SAMPLE_ARGS, SL_FIELD_SAMPLE_CALL)
SL_SIMD_DISPATCH(void, solve, SL_SOLVE_ARGS, SL_SOLVE_CALL)
SL_SIMD_DISPATCH(void, finish, SL_FINISH_ARGS, SL_FINISH_CALL)
SL_SIMD_DISPATCH(void, finishAxis,
                 (const float* __restrict g, const float* __restrict gc, const float* __restrict B, int n,
                  uchar* __restrict keep, uchar* __restrict conn, uchar* __restrict sh),
                 (g, gc, B, n, keep, conn, sh))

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

// The single-axis row decoder for a linear projector: decodeRowKernel and finishAxis in one pass
// over the frames' bytes, hand-written for both vector widths from one source
// (descatter_simd.inc); the compilers' builds of the two bodies keep a dozen rows of
// intermediates in memory and, with the field's segments, take twice as long.
// Baseline: the bodies, through the rows in `s` (13 rows of scratch).
void decodeLinearRowBase(const uchar* const* I, const float* seg, int nseg, int n, float cueScale, float p,
                         float L, kernels::RowScratch& s, float* u, uchar* keep, uchar* conn, uchar* sh) {
    float *v = s.row(0), *peak = s.row(6), *fc = s.row(7), *fs = s.row(8), *fd = s.row(9), *B = s.row(10),
          *g = s.row(11), *gc = s.row(12);
    toFloat6(I[0], I[1], I[2], I[3], I[4], I[5], n, v, v + n, v + 2 * n, v + 3 * n, v + 4 * n, v + 5 * n, peak);
    expandField(seg, nseg, n, fc, fs, fd);
    decodeRowKernel(v, peak, fc, fs, fd, n, cueScale, p, L, u, g, gc, B);
    finishAxis(g, gc, B, n, keep, conn, sh);
}
#if defined(SL_HAVE_AVX2_KERNELS)
#pragma GCC push_options
#pragma GCC target("avx2,fma")
#pragma GCC optimize("fp-contract=fast")
namespace avx2d {
using kernels::kPi;
#include "core/codec/simd_lanes_avx2.inc"
constexpr int kDescatterInterleave = 2;
// Eight pixels lie in one segment, (x + 8)/16, from offset (x + 8) mod 16.
inline __attribute__((always_inline)) void fieldAt(const float* seg, int x, VF& pc, VF& ps, VF& pd) {
    const float* f = seg + 6 * ((x + kFieldBlock / 2) / kFieldBlock);
    const VF t = (VF){0, 1, 2, 3, 4, 5, 6, 7} + float((x + kFieldBlock / 2) % kFieldBlock);
    pc = (VF{} + f[0]) + t * f[3], ps = (VF{} + f[1]) + t * f[4], pd = (VF{} + f[2]) + t * f[5];
}
#include "core/codec/simd_vec_math.inc"
#include "core/codec/descatter_simd.inc"
}  // namespace avx2d
void decodeLinearRowAvx2(const uchar* const* I, const float* seg, int n, float cueScale, float p,
                         float L, float* u, uchar* keep, uchar* conn, uchar* sh) {
    avx2d::descatterRowV(I, seg, n, cueScale, p, L, u, keep, conn, sh);
}
void sampleLinearRowAvx2(const uchar* const* I, int n, float cueScale, float* sgn, float* pr, float* pi, float* mr,
                         float* mi) {
    avx2d::descatterSampleRowV(I, n, cueScale, sgn, pr, pi, mr, mi);
}
int lineariseRowAvx2(float* v, int n, const float* phase, int phaseBins, const float* resp, int respBins,
                     const float* inv, int invBins) {
    return avx2d::lineariseRowV(v, n, phase, phaseBins, resp, respBins, inv, invBins);
}
#pragma GCC pop_options

SL_AVX512_BEGIN
namespace avx512d {
using kernels::kPi;
#include "core/codec/simd_lanes_avx512.inc"
constexpr int kDescatterInterleave = 1;
// Sixteen pixels from x = 16c: the upper half of segment c (offsets 8 … 15), then the lower half
// of segment c + 1 (0 … 7); the two segments' twelve floats are contiguous.
inline __attribute__((always_inline)) void fieldAt(const float* seg, int x, VF& pc, VF& ps, VF& pd) {
    VF f;
    __builtin_memcpy(&f, seg + 6 * (x / kFieldBlock), sizeof f);
    const VF t = (VF){8, 9, 10, 11, 12, 13, 14, 15, 0, 1, 2, 3, 4, 5, 6, 7};
    auto pick = [&](int k) {
        return __builtin_shuffle(f, (VI){k, k, k, k, k, k, k, k, k + 6, k + 6, k + 6, k + 6, k + 6, k + 6, k + 6, k + 6});
    };
    pc = pick(0) + t * pick(3), ps = pick(1) + t * pick(4), pd = pick(2) + t * pick(5);
}
#include "core/codec/simd_vec_math.inc"
#include "core/codec/descatter_simd.inc"
}  // namespace avx512d
void decodeLinearRowAvx512(const uchar* const* I, const float* seg, int n, float cueScale, float p,
                           float L, float* u, uchar* keep, uchar* conn, uchar* sh) {
    avx512d::descatterRowV(I, seg, n, cueScale, p, L, u, keep, conn, sh);
}
void sampleLinearRowAvx512(const uchar* const* I, int n, float cueScale, float* sgn, float* pr, float* pi,
                           float* mr, float* mi) {
    avx512d::descatterSampleRowV(I, n, cueScale, sgn, pr, pi, mr, mi);
}
int lineariseRowAvx512(float* v, int n, const float* phase, int phaseBins, const float* resp, int respBins,
                       const float* inv, int invBins) {
    return avx512d::lineariseRowV(v, n, phase, phaseBins, resp, respBins, inv, invBins);
}
void decodeBothLinearRowAvx512(const uchar* const* Ih, const uchar* const* Iv, int n, const BothConsts& k,
                               float* up, float* vp, uchar* mask, uchar* sh) {
    avx512d::descatterBothRowV(Ih, Iv, n, k, up, vp, mask, sh);
}
SL_AVX512_END
#endif

void decodeLinearRow(const uchar* const* I, const float* seg, int nseg, int n, float cueScale, float p, float L,
                     kernels::RowScratch& s, float* u, uchar* keep, uchar* conn, uchar* sh) {
#if defined(SL_HAVE_AVX2_KERNELS)
    const int level = simd::activeLevel();
    if (level >= 2) return decodeLinearRowAvx512(I, seg, n, cueScale, p, L, u, keep, conn, sh);
    if (level == 1) return decodeLinearRowAvx2(I, seg, n, cueScale, p, L, u, keep, conn, sh);
#endif
    decodeLinearRowBase(I, seg, nseg, n, cueScale, p, L, s, u, keep, conn, sh);
}

// cueSample from the frames' bytes for a linear projector, in one pass; false where the CPU has
// no vector build (the caller takes blockFrames + cueSample).
bool sampleLinearRow(const uchar* const* I, int n, float cueScale, float* sgn, float* pr, float* pi, float* mr,
                     float* mi) {
#if defined(SL_HAVE_AVX2_KERNELS)
    const int level = simd::activeLevel();
    if (level >= 2) return sampleLinearRowAvx512(I, n, cueScale, sgn, pr, pi, mr, mi), true;
    if (level == 1) return sampleLinearRowAvx2(I, n, cueScale, sgn, pr, pi, mr, mi), true;
#endif
    return false;
}

// Both directions for a linear projector: blockRow, solve and finish in one hand-written pass
// over the two blocks' bytes (descatter_simd.inc), at the AVX-512 level (decode −18 % on the
// Zen 5 VM); false elsewhere, where blockRow's own builds are used (at the AVX2 level its
// hand-written one, four interleaved blocks, is 4 % faster than this pass's 8-lane build).
bool decodeBothLinearRow([[maybe_unused]] const uchar* const* Ih, [[maybe_unused]] const uchar* const* Iv,
                         [[maybe_unused]] int n, [[maybe_unused]] const BothConsts& k, [[maybe_unused]] float* up,
                         [[maybe_unused]] float* vp, [[maybe_unused]] uchar* mask, [[maybe_unused]] uchar* sh) {
#if defined(SL_HAVE_AVX2_KERNELS)
    if (simd::activeLevel() >= 2) return decodeBothLinearRowAvx512(Ih, Iv, n, k, up, vp, mask, sh), true;
#endif
    return false;
}

// One 6-frame block row as float samples (linearised through a non-linear model) and the
// raw per-pixel peak.
void loadBlockRow(const uchar* const* I, int n, const GammaModel& model, float* v, float* peak) {
    toFloat6(I[0], I[1], I[2], I[3], I[4], I[5], n, v, v + n, v + 2 * n, v + 3 * n, v + 4 * n, v + 5 * n, peak);
    if (model.linear()) return;
    int x = 0;
#if defined(SL_HAVE_AVX2_KERNELS)
    const GammaModel::Tables t = model.tables();
    const int level = simd::activeLevel();
    if (level >= 2)
        x = lineariseRowAvx512(v, n, t.phase, t.phaseBins, t.resp, t.respBins, t.inv, t.invBins);
    else if (level == 1)
        x = lineariseRowAvx2(v, n, t.phase, t.phaseBins, t.resp, t.respBins, t.inv, t.invBins);
#endif
    for (; x < n; ++x) {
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

// The field of b (see chooseBody) on a grid of 16 x 16 pixel blocks: per block the mean of its
// samples' phasors, read back at a pixel by bilinear interpolation between the block centres,
// over the blocks that have samples (none: the phasor is zero, and the pixel is masked).
class OtherPhaseField {
public:
    static constexpr int kBlock = kFieldBlock;
    OtherPhaseField(int w, int h)
        : w_(w), gw_((w + kBlock - 1) / kBlock), gh_((h + kBlock - 1) / kBlock), sum_(3 * size_t(gw_) * gh_) {}
    // Row y's samples, as blockSums gave them.
    void add(int y, const float* sums) {
        double* g = &sum_[3 * size_t(y / kBlock) * gw_];
        for (size_t k = 0; k < 3 * size_t(gw_); ++k) g[k] += sums[k];
    }
    // Block means (cos, sin, 1) where the block has samples, else zeros; and each block row's
    // inner segments.
    void finish() {
        mean_.assign(sum_.size(), 0.f);
        for (size_t b = 0; b < sum_.size(); b += 3)
            if (sum_[b + 2] > 0)
                mean_[b] = float(sum_[b] / sum_[b + 2]), mean_[b + 1] = float(sum_[b + 1] / sum_[b + 2]),
                mean_[b + 2] = 1.f;
        const size_t segSize = 6 * size_t(segmentCount());
        rowSegs_.assign(segSize * gh_, 0.f);
        for (int j = 0; j < gh_; ++j) innerSegments(&mean_[3 * size_t(j) * gw_], &rowSegs_[segSize * j]);
    }
    int segmentCount() const { return gw_ + 1; }
    // Row y's segments (see segmentRange): the field at each segment's origin and its step per
    // pixel. Between two block centres the sums are interpolated; beyond the outermost
    // centres (half a block at each border) the two outermost blocks' mean phasors are
    // extrapolated linearly where both have samples, since b keeps turning there.
    void segments(int y, std::vector<float>& seg, std::vector<float>& col) const {
        const float fy = (y + 0.5f) / kBlock - 0.5f;
        const int j = gh_ > 1 ? std::clamp(static_cast<int>(std::floor(fy)), 0, gh_ - 2) : 0;
        const float wy = gh_ > 1 ? fy - float(j) : 0.f;
        const float* r0 = &mean_[3 * size_t(j) * gw_];
        const float* r1 = &mean_[3 * size_t(std::min(j + 1, gh_ - 1)) * gw_];
        const size_t segSize = 6 * size_t(segmentCount());
        seg.resize(segSize + kSegPad);
        col.resize(3 * size_t(gw_));
        if (wy >= 0.f && wy <= 1.f) {
            // Between two block rows the inner segments are linear in the rows' sums: blend the
            // two rows' segments (finish() made them), and only the border blocks' columns.
            const float* a = &rowSegs_[segSize * j];
            const float* d = &rowSegs_[segSize * std::min(j + 1, gh_ - 1)];
            for (size_t k = 6; k + 6 < segSize; ++k) seg[k] = a[k] + wy * (d[k] - a[k]);
            for (const int i : {0, 1, gw_ - 2, gw_ - 1})
                if (i >= 0 && i < gw_) blend(r0 + 3 * i, r1 + 3 * i, wy, &col[3 * size_t(i)]);
        } else {
            for (int i = 0; i < gw_; ++i) blend(r0 + 3 * i, r1 + 3 * i, wy, &col[3 * size_t(i)]);
            innerSegments(col.data(), seg.data());
        }
        for (const int k : {0, gw_}) {
            const int x0 = segmentOrigin(k);
            const int i0 = std::clamp(k - 1, 0, std::max(0, gw_ - 2)), i1 = std::min(i0 + 1, gw_ - 1);
            const float base = kBlock * i0 + kBlock / 2 - 0.5f;
            const float w0 = gw_ > 1 ? (float(x0) - base) / kBlock : 0.f, w1 = gw_ > 1 ? w0 + 1.f / kBlock : 0.f;
            float v0[3], v1[3];
            blend(&col[3 * size_t(i0)], &col[3 * size_t(i1)], w0, v0);
            blend(&col[3 * size_t(i0)], &col[3 * size_t(i1)], w1, v1);
            float* f = &seg[6 * size_t(k)];
            for (int c = 0; c < 3; ++c) f[c] = v0[c], f[3 + c] = v1[c] - v0[c];
        }
    }
    // Floats after a row's segments that its readers may load (the 16-lane fieldAt reads 16).
    static constexpr size_t kSegPad = 16;

private:
    // The inner segments 1 … gw − 1 of a row of block sums: segment k lies between the centres
    // of blocks k − 1 and k (at 16i + 7.5), so its origin is 1/32 of the way from one to the
    // next.
    void innerSegments(const float* col, float* seg) const {
        for (int k = 1; k < gw_; ++k)
            for (int c = 0; c < 3; ++c) {
                const float a = col[3 * size_t(k - 1) + c], d = col[3 * size_t(k) + c] - a;
                seg[6 * size_t(k) + c] = a + d * (0.5f / kBlock), seg[6 * size_t(k) + 3 + c] = d * (1.f / kBlock);
            }
    }
    // (c, s, d) sums of two neighbours at weight w of the second: interpolated within [0, 1];
    // beyond it the mean phasors extrapolated where both have samples, else the one that has.
    static void blend(const float* a, const float* b, float w, float* out) {
        if (w >= 0.f && w <= 1.f) {
            for (int k = 0; k < 3; ++k) out[k] = a[k] + w * (b[k] - a[k]);
        } else if (a[2] > 0.f && b[2] > 0.f) {
            for (int k = 0; k < 2; ++k) out[k] = a[k] / a[2] + w * (b[k] / b[2] - a[k] / a[2]);
            out[2] = 1.f;
        } else {
            const float* c = a[2] > 0.f ? a : b;
            for (int k = 0; k < 3; ++k) out[k] = c[k];
        }
    }
    int w_, gw_, gh_;
    std::vector<double> sum_;
    std::vector<float> mean_, rowSegs_;  // rowSegs_: per block row, segmentCount() × 6
};
}  // namespace

AxisMaps PhaseShiftDescatterDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const cv::Size size = frames[0].size();
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const float p = static_cast<float>(a.length) / E::kPeriods, L = static_cast<float>(a.length);
    const float cueScale = float(E::kPeriods) * kInvTwoPi;
    const GammaModel& model = gammaModel(estimateGamma(frames, 0));
    const int n = size.width, h = size.height;
    // The field of b, from every 8th row (rows 4, 12, ...; the middle row of a shorter frame) in
    // two rounds: the cue's clear choices, then the choices that field makes with a margin.
    std::vector<int> rows;
    for (int y = 4; y < h; y += 8) rows.push_back(y);
    if (rows.empty()) rows.push_back(h / 2);
    const int ns = static_cast<int>(rows.size());
    // Per sampled row: sgn, then pr, pi, mr, mi (cueSample writes them all).
    const std::unique_ptr<float[]> cand(new float[5 * size_t(ns) * n]);
    auto sampleRow = [&](int i, int k) { return cand.get() + (5 * size_t(i) + k) * n; };
    // Each sampled row's block sums (see OtherPhaseField::add), summed into the field in row
    // order once a round is done, so that the rounds run in parallel stripes.
    const size_t sumsPerRow = 3 * size_t((n + kFieldBlock - 1) / kFieldBlock);
    std::vector<float> sums(sumsPerRow * ns);
    kernels::forRows(ns, [&](int i0, int i1) {
        kernels::RowScratch s(12, n);
        float *v = s.row(0), *peak = s.row(6), *P = s.row(7), *z = s.row(8), *B = s.row(9), *Bc = s.row(10),
              *dm = s.row(11);
        for (int i = i0; i < i1; ++i) {
            const uchar* I[6];
            for (int k = 0; k < 6; ++k) I[k] = frames[k].ptr<uchar>(rows[i]);
            float *sgn = sampleRow(i, 0), *pr = sampleRow(i, 1), *pi = sampleRow(i, 2), *mr = sampleRow(i, 3),
                  *mi = sampleRow(i, 4);
            if (!(model.linear() && sampleLinearRow(I, n, cueScale, sgn, pr, pi, mr, mi))) {
                blockFrames(I, n, model, cueScale, v, peak, P, z, B, Bc, dm);
                cueSample(P, z, B, Bc, dm, peak, v, n, sgn, pr, pi, mr, mi);
            }
            blockSums(sgn, pr, pi, mr, mi, n, &sums[sumsPerRow * i]);
        }
    });
    OtherPhaseField first(n, h), field(n, h);
    for (int i = 0; i < ns; ++i) first.add(rows[i], &sums[sumsPerRow * i]);
    first.finish();
    kernels::forRows(ns, [&](int i0, int i1) {
        std::vector<float> seg, col;
        for (int i = i0; i < i1; ++i) {
            first.segments(rows[i], seg, col);
            fieldSample(sampleRow(i, 1), sampleRow(i, 2), sampleRow(i, 3), sampleRow(i, 4), seg.data(),
                        first.segmentCount(), n, sampleRow(i, 0));
            blockSums(sampleRow(i, 0), sampleRow(i, 1), sampleRow(i, 2), sampleRow(i, 3), sampleRow(i, 4), n,
                      &sums[sumsPerRow * i]);
        }
    });
    for (int i = 0; i < ns; ++i) field.add(rows[i], &sums[sumsPerRow * i]);
    field.finish();
    // Per stripe: the six samples, peak, the field's three rows, B and the two margins (13 rows,
    // ~90 KB; the hand-written vector rows of a linear projector need none of them).
    auto decodeRow = [&](kernels::RowScratch& s, std::vector<float>& seg, std::vector<float>& col, int y,
                         float* coord, uchar* keep, uchar* conn, uchar* shading) {
        float *v = s.row(0), *peak = s.row(6), *fc = s.row(7), *fs = s.row(8), *fd = s.row(9), *B = s.row(10),
              *g = s.row(11), *gc = s.row(12);
        const uchar* I[6];
        for (int k = 0; k < 6; ++k) I[k] = frames[k].ptr<uchar>(y);
        field.segments(y, seg, col);
        if (model.linear())
            return decodeLinearRow(I, seg.data(), field.segmentCount(), n, cueScale, p, L, s, coord, keep, conn,
                                   shading);
        loadBlockRow(I, n, model, v, peak);
        expandField(seg.data(), field.segmentCount(), n, fc, fs, fd);
        decodeRowKernel(v, peak, fc, fs, fd, n, cueScale, p, L, coord, g, gc, B);
        finishAxis(g, gc, B, n, keep, conn, shading);
    };
    // The cue wraps at the screen's edge, so the fine phase's noise can carry a pixel seeing one
    // end of the screen to the other (a whole axis off): the wrap guard of the one-period codes.
    // The rows it samples are decoded into the outputs, and not again below.
    cv::Mat keep(size, CV_8U);
    std::vector<uchar> decoded(h, 0);
    kernels::RowScratch sampleScratch(13, n);
    std::vector<float> sampleSeg, sampleCol;
    const double K = kernels::measureWrapNoise(h, n, L, [&](int y, float* c, uchar* m, uchar* sh) {
        decodeRow(sampleScratch, sampleSeg, sampleCol, y, out.coord.ptr<float>(y), keep.ptr<uchar>(y),
                  out.mask.ptr<uchar>(y), out.shading.ptr<uchar>(y));
        decoded[y] = 1;
        std::copy_n(out.coord.ptr<float>(y), n, c);
        std::copy_n(keep.ptr<uchar>(y), n, m);
        std::copy_n(out.shading.ptr<uchar>(y), n, sh);
    });
    // Wrong m (a dim cue) or a pixel mixing two surfaces at a blurred depth edge decodes half a
    // period or more off its neighbours, alone or in specks: kernels::IslandFilter, a quarter
    // period apart. Its regions are those of the pixels that pass their own tests (`conn`), so
    // the bands the finer tests mask (sin α < 0.3 runs across every period) do not cut a
    // surface into pieces; the finer tests apply afterwards.
    kernels::IslandFilter islands(out.coord, out.mask, 0.25f * p, kernels::kMinIslandArea);
    kernels::forRows(h, [&](int r0, int r1) {
        kernels::RowScratch s(13, n);
        std::vector<float> seg, col;
        for (int y = r0; y < r1; ++y) {
            if (!decoded[y])
                decodeRow(s, seg, col, y, out.coord.ptr<float>(y), keep.ptr<uchar>(y), out.mask.ptr<uchar>(y),
                          out.shading.ptr<uchar>(y));
            kernels::maskWrapRow(out.coord.ptr<float>(y), out.shading.ptr<uchar>(y), L, K, n, keep.ptr<uchar>(y));
            islands.addRow(r0, y);
        }
    });
    islands.finish();
    cv::bitwise_and(out.mask, keep, out.mask);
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
        if (model.linear() && decodeBothLinearRow(Ih, Iv, n, k, up, vp, mask, shading)) return;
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
