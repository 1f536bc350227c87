#include "core/codec/phase_shift_micro.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/codec/phase_kernels.h"
#include "core/error.h"

namespace sl {

const double PhaseShiftMicroEncoder::kPitches[10] = {75.02, 70.00, 71.32, 72.47, 73.72,
                                                     76.23, 77.35, 78.40, 79.22, 80.00};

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
};

MicroTables makeTables(int L) {
    const double* p = PhaseShiftMicroEncoder::kPitches;
    MicroTables t;
    t.K = static_cast<int>(std::ceil(L / p[0]));
    t.Kpad = (t.K + 7) / 8 * 8;
    if (t.Kpad > 32)
        throw CodecError("PhaseShiftMicro: axis of " + std::to_string(L) +
                         " px needs more than 32 period candidates (at most 2400 px supported)");
    t.T.assign(static_cast<size_t>(kBins) * 9 * t.Kpad, 0.0f);
    t.half.assign(static_cast<size_t>(kBins) * t.Kpad, 1e6f);
    for (int b = 0; b < kBins; ++b) {
        const double c0 = (b + 0.5) * p[0] / kBins;
        for (int k = 0; k < t.K; ++k) {
            const double c = c0 + k * p[0];
            if (c >= L + 0.5 * p[0] / kBins) continue;
            double h = 0;
            for (int i = 0; i < 9; ++i) {
                const float v = static_cast<float>(std::cos(2 * CV_PI * c / p[i + 1]));
                t.T[(static_cast<size_t>(b) * 9 + i) * t.Kpad + k] = v;
                h += v * v;
            }
            t.half[static_cast<size_t>(b) * t.Kpad + k] = static_cast<float>(0.5 * h);
        }
    }
    return t;
}
}  // namespace

namespace {
// Scores all candidates of one pixel; returns the best index and its squared distance / 9.
// KP is the padded candidate count (compile-time, so the loops vectorise fully).
template <int KP>
inline int bestCandidate(const float* v, const float* T, const float* H, int K, float& dist) {
    float sc[KP];
    for (int k = 0; k < KP; ++k) sc[k] = -H[k];
    for (int i = 0; i < 9; ++i) {
        const float vi = v[i];
        const float* Ti = T + i * KP;
        for (int k = 0; k < KP; ++k) sc[k] += vi * Ti[k];
    }
    // Arg-max in lanes of 8 (element-wise selects vectorise; a scalar reduction does not).
    float m8[8];
    int i8[8];
    for (int j = 0; j < 8; ++j) m8[j] = sc[j], i8[j] = j;
    for (int b = 8; b < KP; b += 8)
        for (int j = 0; j < 8; ++j) {
            const bool g = sc[b + j] > m8[j];
            m8[j] = g ? sc[b + j] : m8[j];
            i8[j] = g ? b + j : i8[j];
        }
    float m = m8[0];
    int best = i8[0];
    for (int j = 1; j < 8; ++j)
        if (m8[j] > m) m = m8[j], best = i8[j];
    (void)K;
    float vv = 0;
    for (int i = 0; i < 9; ++i) vv += v[i] * v[i];
    dist = (vv - 2.0f * m) / 9.0f;
    return best;
}

// Projector response v^γ (γ ≠ 1): the 3-step phase is corrected for the response's harmonics,
// offset A0 and gain G are fitted to the three shifted frames through v^γ, and each single
// frame is linearised, cos = 2·((I − A0)/G)^(1/γ) − 1, before the same candidate search.
// Returns false where the pixel cannot be evaluated.
bool gammaPixel(const uchar* const* I, int x, float measured, double gamma,
                const kernels::GammaPhaseCorrection& corr, const MicroTables& tab, float binScale,
                float& theta, int& best, float& dist) {
    theta = measured;
    corr.apply(&theta, 1);
    // Model values of the three shifted frames (phase shifts +2πk/3, see the encoder).
    double s[3], ms = 0, mi = 0;
    for (int k = 0; k < 3; ++k) {
        s[k] = std::pow(0.5 + 0.5 * std::cos(theta + 2 * CV_PI * k / 3), gamma);
        ms += s[k] / 3;
        mi += I[k][x] / 3.0;
    }
    double sxx = 0, sxy = 0;
    for (int k = 0; k < 3; ++k) sxx += (s[k] - ms) * (s[k] - ms), sxy += (s[k] - ms) * (I[k][x] - mi);
    if (!(sxx > 1e-6)) return false;
    const double G = sxy / sxx, A0 = mi - G * ms;
    if (!(G > 10)) return false;
    static const float sign[9] = {-1, 1, -1, 1, -1, 1, -1, 1, -1};
    float v[9];
    const double invG = 1.0 / G, invGamma = 1.0 / gamma;
    for (int i = 0; i < 9; ++i) {
        const double w = std::min(1.0, std::max(0.0, (I[3 + i][x] - A0) * invG));
        v[i] = sign[i] * static_cast<float>(2 * std::pow(w, invGamma) - 1);
    }
    int bin = static_cast<int>(theta * binScale);
    bin = bin < 0 ? 0 : (bin >= kBins ? kBins - 1 : bin);
    const float* T = tab.T.data() + static_cast<size_t>(bin) * 9 * tab.Kpad;
    const float* H = tab.half.data() + static_cast<size_t>(bin) * tab.Kpad;
    best = tab.Kpad == 32 ? bestCandidate<32>(v, T, H, tab.K, dist)
           : tab.Kpad == 24 ? bestCandidate<24>(v, T, H, tab.K, dist)
           : tab.Kpad == 16 ? bestCandidate<16>(v, T, H, tab.K, dist)
                            : bestCandidate<8>(v, T, H, tab.K, dist);
    return true;
}

// Mean match residual (capped, so that wrong matches weigh alike) over a sparse sample of
// well-lit pixels for a trial γ.
double sampleResidual(const cv::Mat* frames, double gamma, const MicroTables& tab,
                      const kernels::StepWeights& w, float binScale) {
    const kernels::GammaPhaseCorrection corr(gamma);
    const int n = frames[0].cols;
    std::vector<float> S(n), C(n), A(n), ph(n), B(n);
    std::vector<uchar> mx(n);
    double sum = 0;
    long count = 0;
    for (int y = 4; y < frames[0].rows; y += 16) {
        const uchar* I[12];
        for (int k = 0; k < 12; ++k) I[k] = frames[k].ptr<uchar>(y);
        kernels::accumulateRow(I, w, n, S.data(), C.data(), A.data(), mx.data());
        kernels::phaseRow(S.data(), C.data(), 1.0f, n, ph.data(), B.data());
        for (int x = 2; x < n; x += 8) {
            uchar peak = mx[x];
            for (int k = 3; k < 12; ++k) peak = std::max(peak, I[k][x]);
            if (!(2 * B[x] > 20.0f) || peak == 255) continue;
            float theta, dist;
            int best;
            if (!gammaPixel(I, x, ph[x], gamma, corr, tab, binScale, theta, best, dist)) continue;
            sum += std::min(dist, 0.2f);
            ++count;
        }
    }
    return count > 50 ? sum / count : 1e9;
}

struct MicroRowArgs {
    const uchar* const* I;
    const float *A, *B, *phase;
    const MicroTables* tab;
    float binScale, p0, length;
    float* u;
    uchar* m;
    const uchar* mx;
    double gamma;
    const kernels::GammaPhaseCorrection* corr;
};

SL_KERNEL_CLONES
void microRow(const MicroRowArgs& a, int n) {
    static const float sign[9] = {-1, 1, -1, 1, -1, 1, -1, 1, -1};
    const MicroTables& tab = *a.tab;
    for (int x = 0; x < n; ++x) {
        uchar peak = a.mx[x];
        for (int k = 3; k < 12; ++k) peak = std::max(peak, a.I[k][x]);
        const float b = a.B[x];
        if (!(2 * b > 20.0f) || peak == 255) {
            a.m[x] = 0;
            a.u[x] = 0;
            continue;
        }
        if (a.corr->active()) {
            float theta, dist;
            int best;
            const bool ok = gammaPixel(a.I, x, a.phase[x], a.gamma, *a.corr, tab, a.binScale, theta, best, dist);
            const float coord = (theta / kernels::kTwoPi + best) * a.p0;
            a.u[x] = ok ? coord : 0;
            a.m[x] = (ok && dist < 0.1f && coord < a.length) ? 255 : 0;
            continue;
        }
        float v[9];
        const float inv = 1.0f / b;
        for (int i = 0; i < 9; ++i) v[i] = sign[i] * (a.I[3 + i][x] - a.A[x]) * inv;
        int bin = static_cast<int>(a.phase[x] * a.binScale);
        bin = bin < 0 ? 0 : (bin >= kBins ? kBins - 1 : bin);
        const float* T = tab.T.data() + static_cast<size_t>(bin) * 9 * tab.Kpad;
        const float* H = tab.half.data() + static_cast<size_t>(bin) * tab.Kpad;
        float dist;
        const int best = tab.Kpad == 32 ? bestCandidate<32>(v, T, H, tab.K, dist)
                         : tab.Kpad == 24 ? bestCandidate<24>(v, T, H, tab.K, dist)
                         : tab.Kpad == 16 ? bestCandidate<16>(v, T, H, tab.K, dist)
                                          : bestCandidate<8>(v, T, H, tab.K, dist);
        const float coord = (a.phase[x] / kernels::kTwoPi + best) * a.p0;
        a.u[x] = coord;
        a.m[x] = (dist < 0.1f && coord < a.length) ? 255 : 0;
    }
}
}  // namespace

AxisMaps PhaseShiftMicroDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const MicroTables tab = makeTables(a.length);
    const double p0 = PhaseShiftMicroEncoder::kPitches[0];
    const kernels::StepWeights w =
        kernels::StepWeights::fromShifts({0.0, -2 * CV_PI / 3, -4 * CV_PI / 3});
    const cv::Size size = frames[0].size();
    const int n = size.width;
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const float binScale = kBins / kernels::kTwoPi;
    // Projector response: the γ (1 to 3 in steps of 0.1) whose model leaves the smallest match
    // residual on a sparse sample; γ = 1 unless another one fits clearly better.
    // Linear projectors are the common case: two probes (γ 1.5 and 2.2) decide whether the
    // full search is needed at all, which keeps its cost off ordinary decodes.
    double gamma = 1.0;
    {
        const double r1 = sampleResidual(frames, 1.0, tab, w, binScale);
        const double probe = std::min(sampleResidual(frames, 1.5, tab, w, binScale),
                                      sampleResidual(frames, 2.2, tab, w, binScale));
        if (probe < 0.75 * r1) {
            double bestR = r1;
            for (int g = 11; g <= 30; ++g) {
                const double r = sampleResidual(frames, g / 10.0, tab, w, binScale);
                if (r < bestR) bestR = r, gamma = g / 10.0;
            }
            if (!(bestR < 0.5 * r1)) gamma = 1.0;
        }
    }
    const kernels::GammaPhaseCorrection corr(gamma);
    kernels::forRows(size.height, [&](int r0, int r1) {
        kernels::RowScratch s(5, n);
        float *S = s.row(0), *C = s.row(1), *A = s.row(2), *phase = s.row(3), *B = s.row(4);
        std::vector<uchar> mx(n);
        for (int y = r0; y < r1; ++y) {
            const uchar* I[12];
            for (int k = 0; k < 12; ++k) I[k] = frames[k].ptr<uchar>(y);
            kernels::accumulateRow(I, w, n, S, C, A, mx.data());
            kernels::phaseRow(S, C, 1.0f, n, phase, B);
            float* u = out.coord.ptr<float>(y);
            uchar* m = out.mask.ptr<uchar>(y);
            uchar* sh = out.shading.ptr<uchar>(y);
            kernels::toShadingRow(B, 2.0f, n, sh);
            MicroRowArgs args{I, A, B, phase, &tab, binScale, float(p0), float(a.length), u, m, mx.data(), gamma, &corr};
            microRow(args, n);
            kernels::maskEdgeRow(u, float(a.length), n, m);
        }
    });
    return out;
}

SL_REGISTER_CODEC("PhaseShiftMicro", "micro phase shifting, 10 pitches around 75 px (12 patterns)", 3,
                  false, PhaseShiftMicroEncoder, PhaseShiftMicroDecoder);

}  // namespace sl
