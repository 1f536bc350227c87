#include "core/codec/gray_code_phase_shift.h"

#include <cmath>

#include "core/codec/phase_chain.h"
#include "core/error.h"

namespace sl {

namespace {
void check(const GrayCodePhaseShiftOptions& o) {
    if (o.steps < 3 || o.periodBits < 1 || o.periodBits > 10)
        throw CodecError("GrayCodePhaseShift: need steps >= 3 and 1 <= periodBits <= 10");
}

// The half-period Gray code k2 (two code words per phase period) picks the period of the
// wrapped phase: near the period's start (φ ≤ π/2) the upper word's period, near its end
// (φ ≥ 3π/2) the lower one's, in between k2/2 — a code edge misplaced by up to a quarter period
// never changes the result.
//
// A bit is only as good as its plane's distance from the decision level. A pixel that sees one
// surface is a quarter period from every code edge but the one the rule ignores (the single
// Gray bit that flips at the nearest half-period border), so all its other planes differ from
// the mean A by about the amplitude B. A pixel on a depth edge mixes two surfaces' codes, and
// where their bits differ its planes lie near A. So at most one plane may lie within B/2 of A
// (`unsure`, minus the count of those).
SL_SIMD_INLINE void combineRowBody(const uint16_t* __restrict code, const float* __restrict phase,
                                   const float* __restrict B, const uchar* __restrict mx,
                                   const int16_t* __restrict unsure, float period,
                                   int periods, int n, float* __restrict u, uchar* __restrict m,
                                   uchar* __restrict sh) {
    // Float-only selects: with mixed integer/float conditions the AVX2 build stays scalar.
    const float fp = static_cast<float>(periods);
    for (int x = 0; x < n; ++x) {
        const int k2 = code[x];
        const float k1 = static_cast<float>(k2 >> 1), k2p = static_cast<float>((k2 + 1) >> 1);
        const float ph = phase[x];
        const bool low = ph <= 0.5f * kernels::kPi, high = ph >= 1.5f * kernels::kPi;
        const float kl = low ? k2p : k1;
        const float k = high ? k2p - 1.f : kl;
        u[x] = (ph / kernels::kTwoPi + k) * period;
        const float b = B[x], sat = mx[x];
        const bool ok = (b > 10.0f) & (sat < 255.f) & (k >= 0.f) & (k < fp) & (static_cast<float>(unsure[x]) > -1.5f);
        m[x] = static_cast<uchar>(ok ? 255.f : 0.f);
        const float sv = b + 0.5f;
        sh[x] = static_cast<uchar>(sv > 255.f ? 255.f : sv);
    }
}
SL_SIMD_DISPATCH(void, combineRow,
                 (const uint16_t* code, const float* phase, const float* B, const uchar* mx, const int16_t* unsure,
                  float period, int periods, int n, float* u, uchar* m, uchar* sh),
                 (code, phase, B, mx, unsure, period, periods, n, u, m, sh))

}  // namespace

GrayCodePhaseShiftEncoder::GrayCodePhaseShiftEncoder(const CodecParams& p, GrayCodePhaseShiftOptions o)
    : AxisEncoder(p), o_(o) {
    check(o_);
}
GrayCodePhaseShiftDecoder::GrayCodePhaseShiftDecoder(const CodecParams& p, GrayCodePhaseShiftOptions o)
    : AxisDecoder(p), o_(o) {
    check(o_);
}

cv::Mat GrayCodePhaseShiftEncoder::axisPattern(int k, const CodecAxis& a) const {
    const double period = double(a.length) / (1 << o_.periodBits);
    if (k < o_.steps) return phaseGroupPattern(k, o_.steps, period, a.length);
    const int planes = o_.periodBits + 1;
    const int bit = planes - 1 - (k - o_.steps);
    cv::Mat row(1, a.length, CV_8U);
    for (int c = 0; c < a.length; ++c) {
        const uint32_t half = static_cast<uint32_t>(std::floor(2.0 * c / period));
        row.at<uchar>(0, c) = ((kernels::grayEncode(half) >> bit) & 1u) ? 255 : 0;
    }
    return row;
}

AxisMaps GrayCodePhaseShiftDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const cv::Size size = frames[0].size();
    const int n = size.width, N = o_.steps, planes = o_.periodBits + 1;
    const float period = static_cast<float>(double(a.length) / (1 << o_.periodBits));
    const kernels::StepWeights w = kernels::StepWeights::uniform(N);
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const int periods = 1 << o_.periodBits;
    kernels::forRows(size.height, [&](int r0, int r1) {
        kernels::RowScratch s(3, n);
        float *A = s.row(0), *phase = s.row(1), *B = s.row(2);
        std::vector<int16_t> unsure(n);
        std::vector<uchar> mx(n);
        std::vector<uint16_t> code(n);
        std::vector<const uchar*> rows(N), planeRows(planes);
        for (int y = r0; y < r1; ++y) {
            for (int k = 0; k < N; ++k) rows[k] = frames[k].ptr<uchar>(y);
            std::fill(mx.begin(), mx.end(), uchar(0));
            kernels::phaseGroupRow(rows.data(), w, n, phase, B, A, mx.data());
            for (int p = 0; p < planes; ++p) planeRows[p] = frames[N + p].ptr<uchar>(y);
            kernels::grayCodeRow(planeRows.data(), planes, A, B, 0.5f, n, code.data(), unsure.data());
            combineRow(code.data(), phase, B, mx.data(), unsure.data(), period, periods, n, out.coord.ptr<float>(y),
                       out.mask.ptr<uchar>(y), out.shading.ptr<uchar>(y));
        }
    });
    return out;
}

SL_REGISTER_CODEC("GrayCodePhaseShift", "4-step phase shift, 32 periods, complementary Gray code", 3,
                  false, GrayCodePhaseShiftEncoder, GrayCodePhaseShiftDecoder);

}  // namespace sl
