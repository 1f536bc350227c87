#include "core/codec/phase_shift_descatter.h"

#include <algorithm>
#include <cmath>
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
struct Fine {
    float psi;   // a + b, radians in [0, 2π)
    float x;     // cos(a − b) estimate
    float B;     // fine amplitude
    float cue;   // coarse coordinate, px
    bool ok;
};

// Per-pixel measurements of one axis block (6 frames starting at f).
// Samples of one pixel: the six frames (linearised when the projector response is not),
// and the raw peak for the clipping test.
struct Samples {
    float v[6];
    float peak;
};

// Projector response v^γ: the cue phase is corrected for the response's harmonics, offset A
// and gain G are fitted to the three cue frames through v^γ, and all six frames are mapped
// back to a linear response, A + G·((I − A)/G)^(1/γ), so the linear decoder applies.
inline Samples load(const uchar* const* I, int x, double gamma, const kernels::GammaPhaseCorrection& corr) {
    Samples s;
    s.peak = 0;
    for (int k = 0; k < 6; ++k) s.v[k] = I[k][x], s.peak = std::max(s.peak, s.v[k]);
    if (!corr.active()) return s;
    const float Sc = 0.5773503f * (s.v[4] - s.v[5]), Cc = (2 * s.v[3] - s.v[4] - s.v[5]) / 3.0f;
    float theta = kernels::atan2p(Sc, Cc);
    corr.apply(&theta, 1);
    double m[3], mm = 0, mi = 0;
    for (int k = 0; k < 3; ++k) {
        m[k] = std::pow(0.5 + 0.5 * std::cos(theta - 2 * CV_PI * k / 3), gamma);
        mm += m[k] / 3;
        mi += s.v[3 + k] / 3.0;
    }
    double sxx = 0, sxy = 0;
    for (int k = 0; k < 3; ++k) sxx += (m[k] - mm) * (m[k] - mm), sxy += (m[k] - mm) * (s.v[3 + k] - mi);
    const double G = sxx > 1e-6 ? sxy / sxx : 0.0, A = mi - G * mm;
    if (!(G > 1)) return s;  // too dark to linearise; the amplitude test masks it
    for (int k = 0; k < 6; ++k) {
        const double w = std::min(1.0, std::max(0.0, (s.v[k] - A) / G));
        s.v[k] = static_cast<float>(A + G * std::pow(w, 1.0 / gamma));
    }
    return s;
}

inline Fine measure(const Samples& sm, float L) {
    const float f0 = sm.v[0], f1 = sm.v[1], f2 = sm.v[2];
    const float c0 = sm.v[3], c1 = sm.v[4], c2 = sm.v[5];
    const float S = 0.5773503f * (f1 - f2) * 1.0f, C = (2 * f0 - f1 - f2) / 3.0f;
    const float Sc = 0.5773503f * (c1 - c2), Cc = (2 * c0 - c1 - c2) / 3.0f;
    Fine r;
    // Standard 3-step on the fine frames returns −(a + b).
    float phi = kernels::atan2p(S, C);
    r.psi = phi > 0 ? kernels::kTwoPi - phi : 0.0f;
    r.B = std::sqrt(S * S + C * C);
    const float Bc = std::sqrt(Sc * Sc + Cc * Cc);
    const float meanF = (f0 + f1 + f2) / 3.0f, meanC = (c0 + c1 + c2) / 3.0f;
    r.x = Bc > 0 ? (meanF - meanC) / (0.5f * Bc) : 0.0f;
    r.cue = kernels::atan2p(Sc, Cc) * L / kernels::kTwoPi;
    r.ok = 3 * r.B > 25.0f && sm.peak < 255.0f;
    return r;
}

// For a linear projector the fine amplitude is half the cue's at every pixel (blur or scatter
// may lower that ratio, but uniformly, not with the phase); a wrong response model makes it
// vary with the phases. The γ (1 to 3 in steps of 0.1) with the least spread of the ratio
// over a sparse sample is taken, γ = 1 unless another one at least halves the spread.
double spreadFor(const cv::Mat* frames, int first, double gamma) {
    const kernels::GammaPhaseCorrection corr(gamma);
    std::vector<float> r;
    const uchar* I[6];
    for (int y = 4; y < frames[0].rows; y += 16) {
        for (int k = 0; k < 6; ++k) I[k] = frames[first + k].ptr<uchar>(y);
        for (int x = 2; x < frames[0].cols; x += 8) {
            const Samples s = load(I, x, gamma, corr);
            const float S = 0.5773503f * (s.v[1] - s.v[2]), C = (2 * s.v[0] - s.v[1] - s.v[2]) / 3.0f;
            const float Sc = 0.5773503f * (s.v[4] - s.v[5]), Cc = (2 * s.v[3] - s.v[4] - s.v[5]) / 3.0f;
            const float Bc = std::sqrt(Sc * Sc + Cc * Cc);
            if (s.peak >= 255.0f || 3 * Bc < 50.0f) continue;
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

double estimateGamma(const cv::Mat* frames, int first) {
    const double r1 = spreadFor(frames, first, 1.0);
    double best = r1, gamma = 1.0;
    for (int g = 11; g <= 30; ++g) {
        const double r = spreadFor(frames, first, g / 10.0);
        if (r < best) best = r, gamma = g / 10.0;
    }
    return best < 0.5 * r1 ? gamma : 1.0;
}

inline float circDist(float a, float b) {
    float d = std::fmod(std::abs(a - b), kernels::kTwoPi);
    return d > kernels::kPi ? kernels::kTwoPi - d : d;
}
}  // namespace

AxisMaps PhaseShiftDescatterDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const cv::Size size = frames[0].size();
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const float L = static_cast<float>(a.length);
    const float p = L / E::kPeriods;
    const double gamma = estimateGamma(frames, 0);
    const kernels::GammaPhaseCorrection corr(gamma);
    kernels::forRows(size.height, [&](int r0, int r1) {
        for (int y = r0; y < r1; ++y) {
            const uchar* I[6];
            for (int k = 0; k < 6; ++k) I[k] = frames[k].ptr<uchar>(y);
            float* u = out.coord.ptr<float>(y);
            uchar *m = out.mask.ptr<uchar>(y), *sh = out.shading.ptr<uchar>(y);
            for (int x = 0; x < size.width; ++x) {
                const Fine f = measure(load(I, x, gamma, corr), L);
                sh[x] = cv::saturate_cast<uchar>(3 * f.B);
                const float xc = std::min(1.0f, std::max(-1.0f, f.x));
                const float alpha = std::acos(xc);
                const float a0 = std::fmod(kernels::kTwoPi * f.cue / p, kernels::kTwoPi);
                float best = 1e9f, second = 1e9f, bestA = 0;
                for (int sgn = -1; sgn <= 1; sgn += 2)
                    for (int mm = 0; mm < 2; ++mm) {
                        const float cand = std::fmod(0.5f * (f.psi + sgn * alpha) + mm * kernels::kPi +
                                                         2 * kernels::kTwoPi, kernels::kTwoPi);
                        const float d = circDist(cand, a0);
                        if (d < best) second = best, best = d, bestA = cand;
                        else if (d < second) second = d;
                    }
                const float frac = bestA / kernels::kTwoPi;
                const float k = kernels::roundNearest(f.cue / p - frac);
                u[x] = (frac + k) * p;
                const bool ok = f.ok && std::sin(alpha) > 0.15f && best < 0.6f && second > best + 0.25f &&
                                k >= 0 && k < E::kPeriods && std::abs(f.x) < 1.2f;
                m[x] = ok ? 255 : 0;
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
    const double gamma = estimateGamma(&frames[0], 0);
    const kernels::GammaPhaseCorrection corr(gamma);
    const double det = a11 * a22 - a12 * a21;
    kernels::forRows(size.height, [&](int r0, int r1) {
        for (int y = r0; y < r1; ++y) {
            const uchar *Ih[6], *Iv[6];
            for (int k = 0; k < 6; ++k) Ih[k] = frames[k].ptr<uchar>(y), Iv[k] = frames[6 + k].ptr<uchar>(y);
            float *up = out.up.ptr<float>(y), *vp = out.vp.ptr<float>(y);
            uchar *m = out.mask.ptr<uchar>(y), *sh = out.shading.ptr<uchar>(y);
            for (int x = 0; x < size.width; ++x) {
                const Fine h = measure(load(Ih, x, gamma, corr), float(W)), v = measure(load(Iv, x, gamma, corr), float(H));
                const double c0 = h.cue, r0c = v.cue;
                const double fh = h.psi / (2 * CV_PI), fv = v.psi / (2 * CV_PI);
                const double kh = std::round(c0 * a11 + r0c * a12 - fh);
                const double kv = std::round(r0c * a22 + c0 * a21 - fv);
                const double nh = fh + kh, nv = fv + kv;
                const double c = (nh * a22 - a12 * nv) / det, r = (a11 * nv - a21 * nh) / det;
                up[x] = static_cast<float>(c);
                vp[x] = static_cast<float>(r);
                sh[x] = cv::saturate_cast<uchar>(3 * h.B);
                const bool ok = h.ok && v.ok && std::abs(c - c0) < 0.25 * ph && std::abs(r - r0c) < 0.25 * pv &&
                                c > -0.5 && c < W && r > -0.5 && r < H;
                m[x] = ok ? 255 : 0;
            }
        }
    });
    return out;
}

SL_REGISTER_CODEC("PhaseShiftDescatter", "2-D modulated 3-step phase shift, 16 periods, with a cue", 3,
                  false, PhaseShiftDescatterEncoder, PhaseShiftDescatterDecoder);

}  // namespace sl
