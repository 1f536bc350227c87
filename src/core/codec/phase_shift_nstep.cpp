#include "core/codec/phase_shift_nstep.h"

#include <cmath>

namespace sl {

cv::Mat PhaseShiftNStepEncoder::axisPattern(int k, const CodecAxis& a) const {
    if (k < kSteps) return phaseGroupPattern(k, kSteps, double(a.length) / kPeriods, a.length);
    return phaseGroupPattern(k - kSteps, 3, a.length, a.length);
}

namespace {
// Maps the measured 3-step cue phase to the true one for a projector whose sinusoids carry a
// 2nd harmonic of relative amplitude r2 (in phase with the fundamental, as a gamma makes it).
// A 3-step group sees it as r2·e^{−2iφ}: measured = φ + arg(1 + r2·e^{−3iφ}). Tabulated over
// the measured phase and inverted by fixed-point iteration.
struct CueCorrection {
    static constexpr int kN = 4096;
    std::vector<float> delta;  // true − measured, over the measured phase (smooth, |δ| < 0.6)
    explicit CueCorrection(double r2) {
        if (r2 == 0.0) return;
        delta.resize(kN + 1);
        for (int j = 0; j <= kN; ++j) {
            const double m = 2 * CV_PI * (j + 0.5) / kN;
            double phi = m;
            for (int it = 0; it < 8; ++it)
                phi = m - std::atan2(-r2 * std::sin(3 * phi), 1 + r2 * std::cos(3 * phi));
            delta[j] = static_cast<float>(phi - m);
        }
    }
};

// coarse = wrap(m + δ(m)) · scale, nearest table entry (error < 1e-3 rad); branch-free.
SL_SIMD_INLINE void correctCueRowBody(const float* __restrict delta, const float* m, float scale, int n,
                                      float* out) {
    const float toIndex = CueCorrection::kN / kernels::kTwoPi;
    for (int i = 0; i < n; ++i) {
        int j = static_cast<int>(m[i] * toIndex);
        j = j < 0 ? 0 : (j > CueCorrection::kN - 1 ? CueCorrection::kN - 1 : j);
        float v = m[i] + delta[j];
        v = v < 0 ? v + kernels::kTwoPi : v;
        v = v >= kernels::kTwoPi ? v - kernels::kTwoPi : v;
        out[i] = v * scale;
    }
}
SL_SIMD_DISPATCH(void, correctCueRow, (const float* delta, const float* m, float scale, int n, float* out),
                 (delta, m, scale, n, out))

// Relative 2nd harmonic of the projector's sinusoids, measured on the 9-step group over every
// 64th row (a property of the projector, the same for every pixel; 21 rows of 1688 pixels leave
// its mean with a noise near 1e-4, fifty times below the correction threshold): mean of
// Re(z2·conj(z1)²)/|z1|³ over well-modulated, unclipped pixels.
double measureSecondHarmonic(const cv::Mat* frames, int N, const kernels::StepWeights& w1,
                             const kernels::StepWeights& w2) {
    const int n = frames[0].cols;
    kernels::RowScratch s(4, n);
    std::vector<uchar> mx(n);
    std::vector<const uchar*> rows(N);
    double sum = 0;
    long count = 0;
    for (int y = 0; y < frames[0].rows; y += 64) {
        for (int k = 0; k < N; ++k) rows[k] = frames[k].ptr<uchar>(y);
        kernels::accumulateRow(rows.data(), w1, n, s.row(0), s.row(1), nullptr, mx.data());
        kernels::accumulateRow(rows.data(), w2, n, s.row(2), s.row(3), nullptr, nullptr);
        for (int i = 0; i < n; ++i) {
            const float a = s.row(1)[i], b = s.row(0)[i];
            const float m2 = a * a + b * b;
            if (m2 < 400.0f || mx[i] == 255) continue;  // B > 20, no clipping
            const float q2r = a * a - b * b, q2i = -2 * a * b;
            const double r = (s.row(3)[i] * q2r - s.row(2)[i] * q2i) / (m2 * std::sqrt(m2));
            if (std::abs(r) < 0.5) sum += r, ++count;
        }
    }
    return count > 100 ? sum / count : 0.0;
}
}  // namespace

AxisMaps PhaseShiftNStepDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    using E = PhaseShiftNStepEncoder;
    constexpr int N = E::kSteps;
    std::vector<double> d1(N), d2(N);
    for (int k = 0; k < N; ++k) d1[k] = 2 * CV_PI * k / N, d2[k] = 2 * d1[k];
    const kernels::StepWeights w1 = kernels::StepWeights::fromShifts(d1),
                               w2 = kernels::StepWeights::fromShifts(d2),
                               w3 = kernels::StepWeights::uniform(3);
    // A 2nd harmonic r2 moves the cue phase by at most asin(r2) rad; the unwrapping tolerates a
    // quarter fine period, 2π/96 = 0.065 rad of cue phase. Below |r2| = 0.005 (< 8 % of that)
    // the correction is skipped.
    const double r2 = measureSecondHarmonic(frames, N, w1, w2);
    const bool corrected = std::abs(r2) >= 0.005;
    const CueCorrection correct(corrected ? r2 : 0.0);
    const cv::Size size = frames[0].size();
    const int n = size.width;
    const float L = static_cast<float>(a.length), period = L / E::kPeriods;
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    kernels::forRows(size.height, [&](int r0, int r1) {
        kernels::RowScratch s(3, n);
        float *B = s.row(0), *phase = s.row(1), *coarse = s.row(2);
        std::vector<uchar> mx(n);
        const uchar* fine[N];
        const uchar* cue[3];
        const float cs = L / kernels::kTwoPi;
        for (int y = r0; y < r1; ++y) {
            for (int k = 0; k < N; ++k) fine[k] = frames[k].ptr<uchar>(y);
            for (int k = 0; k < 3; ++k) cue[k] = frames[N + k].ptr<uchar>(y);
            std::fill(mx.begin(), mx.end(), uchar(0));
            kernels::phaseGroupRow(fine, w1, n, phase, B, nullptr, mx.data());
            kernels::cuePhaseGroupRow(cue, w3, n, coarse, mx.data());
            // Cue phase with the projector's 2nd harmonic removed: keeps the period choice
            // right under an uncompensated gamma.
            if (corrected) correctCueRow(correct.delta.data(), coarse, cs, n, coarse);
            else
                for (int i = 0; i < n; ++i) coarse[i] *= cs;
            uchar* mask = out.mask.ptr<uchar>(y);
            std::fill(mask, mask + n, uchar(255));
            kernels::unwrapFinishRow(phase, coarse, period, E::kPeriods - 1, B, 20.0f, 1.0f, mx.data(), L, n,
                                     out.coord.ptr<float>(y), mask, out.shading.ptr<uchar>(y));
        }
    });
    return out;
}

SL_REGISTER_CODEC("PhaseShiftNStep", "9-step phase shift, 24 periods, with a 3-step cue", 3, false,
                  PhaseShiftNStepEncoder, PhaseShiftNStepDecoder);

}  // namespace sl
