#include "core/codec/phase_shift_heterodyne.h"

#include "core/codec/phase_chain.h"
#include "core/error.h"

namespace sl {

namespace {
void check(const PhaseShiftHeterodyneOptions& o) {
    const int* p = o.periods;
    if (o.steps < 3 || !(p[0] > p[1] && p[1] > p[2] && p[2] > 0) || (p[0] - p[1]) - (p[1] - p[2]) != 1)
        throw CodecError("PhaseShiftHeterodyne: need steps >= 3 and periods p1 > p2 > p3 with "
                         "(p1 - p2) - (p2 - p3) = 1");
}
}  // namespace

PhaseShiftHeterodyneEncoder::PhaseShiftHeterodyneEncoder(const CodecParams& p, PhaseShiftHeterodyneOptions o)
    : AxisEncoder(p), o_(o) {
    check(o_);
}
PhaseShiftHeterodyneDecoder::PhaseShiftHeterodyneDecoder(const CodecParams& p, PhaseShiftHeterodyneOptions o)
    : AxisDecoder(p), o_(o) {
    check(o_);
}

cv::Mat PhaseShiftHeterodyneEncoder::axisPattern(int k, const CodecAxis& a) const {
    const int g = k / o_.steps;
    return phaseGroupPattern(k % o_.steps, o_.steps, double(a.length) / o_.periods[g], a.length);
}

AxisMaps PhaseShiftHeterodyneDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    const cv::Size size = frames[0].size();
    const int n = size.width, N = o_.steps;
    const kernels::StepWeights w = kernels::StepWeights::uniform(N);
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const int* per = o_.periods;
    const int beat12 = per[0] - per[1], beat23 = per[1] - per[2];
    const float L = static_cast<float>(a.length);
    kernels::forRows(size.height, [&](int r0, int r1) {
        kernels::RowScratch s(10, n);
        float *S = s.row(0), *C = s.row(1), *B = s.row(2), *tmp = s.row(3);
        float* ph[3] = {s.row(4), s.row(5), s.row(6)};
        float *b12 = s.row(7), *b23 = s.row(8), *coord = s.row(9);
        std::vector<uchar> mx(n), mxAll(n, 0);
        std::vector<const uchar*> rows(N);
        for (int y = r0; y < r1; ++y) {
            uchar* m = out.mask.ptr<uchar>(y);
            std::fill(m, m + n, uchar(255));
            std::fill(mxAll.begin(), mxAll.end(), uchar(0));
            for (int g = 2; g >= 0; --g) {
                for (int k = 0; k < N; ++k) rows[k] = frames[g * N + k].ptr<uchar>(y);
                kernels::accumulateRow(rows.data(), w, n, S, C, nullptr, mx.data());
                kernels::phaseRow(S, C, 1.0f, n, ph[g], B);
                kernels::thresholdMaskRow(B, 10.0f, n, m);
                for (int i = 0; i < n; ++i) mxAll[i] = std::max(mxAll[i], mx[i]);
            }
            kernels::toShadingRow(B, 1.0f, n, out.shading.ptr<uchar>(y));  // B of group 0
            auto beat = [&](const float* x, const float* z, float* o) {
                for (int i = 0; i < n; ++i) {
                    const float d = x[i] - z[i];
                    o[i] = d < 0 ? d + kernels::kTwoPi : d;
                }
            };
            beat(ph[0], ph[1], b12);
            beat(ph[1], ph[2], b23);
            beat(b12, b23, tmp);  // one period: absolute
            const float s1 = L / kernels::kTwoPi;
            for (int i = 0; i < n; ++i) coord[i] = tmp[i] * s1;
            float* u = out.coord.ptr<float>(y);
            kernels::unwrapRow(b12, coord, L / beat12, beat12 - 1, n, tmp, m);
            kernels::unwrapRow(ph[0], tmp, L / per[0], per[0] - 1, n, u, m);
            kernels::maskEdgeRow(u, L, n, m);
            (void)beat23;
            kernels::saturationMaskRow(mxAll.data(), n, m);
        }
    });
    return out;
}

SL_REGISTER_CODEC("PhaseShiftHeterodyne", "3-frequency heterodyne phase shift (70/64/59 periods, 4 steps)",
                  3, false, PhaseShiftHeterodyneEncoder, PhaseShiftHeterodyneDecoder);

}  // namespace sl
