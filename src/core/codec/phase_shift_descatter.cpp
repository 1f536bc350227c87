#include "core/codec/phase_shift_descatter.h"

#include <cmath>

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
inline Fine measure(const uchar* const* I, int x, float L) {
    const float f0 = I[0][x], f1 = I[1][x], f2 = I[2][x];
    const float c0 = I[3][x], c1 = I[4][x], c2 = I[5][x];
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
    const float peak = std::max(std::max(std::max(f0, f1), std::max(f2, c0)), std::max(c1, c2));
    r.ok = 3 * r.B > 25.0f && peak < 255.0f;
    return r;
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
    kernels::forRows(size.height, [&](int r0, int r1) {
        for (int y = r0; y < r1; ++y) {
            const uchar* I[6];
            for (int k = 0; k < 6; ++k) I[k] = frames[k].ptr<uchar>(y);
            float* u = out.coord.ptr<float>(y);
            uchar *m = out.mask.ptr<uchar>(y), *sh = out.shading.ptr<uchar>(y);
            for (int x = 0; x < size.width; ++x) {
                const Fine f = measure(I, x, L);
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
    const double det = a11 * a22 - a12 * a21;
    kernels::forRows(size.height, [&](int r0, int r1) {
        for (int y = r0; y < r1; ++y) {
            const uchar *Ih[6], *Iv[6];
            for (int k = 0; k < 6; ++k) Ih[k] = frames[k].ptr<uchar>(y), Iv[k] = frames[6 + k].ptr<uchar>(y);
            float *up = out.up.ptr<float>(y), *vp = out.vp.ptr<float>(y);
            uchar *m = out.mask.ptr<uchar>(y), *sh = out.shading.ptr<uchar>(y);
            for (int x = 0; x < size.width; ++x) {
                const Fine h = measure(Ih, x, float(W)), v = measure(Iv, x, float(H));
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
