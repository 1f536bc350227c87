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
// Phase of the beat of two wrapped phases: (x − z) mod 2π.
void beatRow(const float* x, const float* z, int n, float* o) {
    for (int i = 0; i < n; ++i) {
        const float d = x[i] - z[i];
        o[i] = d < 0 ? d + kernels::kTwoPi : d;
    }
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
    const int beat12 = per[0] - per[1];
    const float L = static_cast<float>(a.length);
    kernels::forRows(size.height, [&](int r0, int r1) {
        kernels::RowScratch s(8, n);
        float *B = s.row(0), *tmp = s.row(1);
        float* ph[3] = {s.row(2), s.row(3), s.row(4)};
        float *b12 = s.row(5), *b23 = s.row(6), *coord = s.row(7);
        std::vector<uchar> mxAll(n);
        std::vector<const uchar*> rows(N);
        for (int y = r0; y < r1; ++y) {
            uchar* m = out.mask.ptr<uchar>(y);
            std::fill(m, m + n, uchar(255));
            std::fill(mxAll.begin(), mxAll.end(), uchar(0));
            for (int g = 2; g >= 0; --g) {
                for (int k = 0; k < N; ++k) rows[k] = frames[g * N + k].ptr<uchar>(y);
                kernels::phaseGroupRow(rows.data(), w, n, ph[g], B, nullptr, mxAll.data());
                if (g > 0) kernels::thresholdMaskRow(B, 10.0f, n, m);  // group 0: in the final pass
            }
            beatRow(ph[0], ph[1], n, b12);
            beatRow(ph[1], ph[2], n, b23);
            beatRow(b12, b23, n, tmp);  // one period: absolute
            const float s1 = L / kernels::kTwoPi;
            for (int i = 0; i < n; ++i) coord[i] = tmp[i] * s1;
            kernels::unwrapRow(b12, coord, L / beat12, beat12 - 1, n, tmp, m);
            // Finest group, with its amplitude B for mask and shading.
            kernels::unwrapFinishRow(ph[0], tmp, L / per[0], per[0] - 1, B, 10.0f, 1.0f, mxAll.data(), L, n,
                                     out.coord.ptr<float>(y), m, out.shading.ptr<uchar>(y));
        }
    });
    return out;
}

SL_REGISTER_CODEC("PhaseShiftHeterodyne", "3-frequency heterodyne phase shift (70/64/59 periods, 4 steps)",
                  3, false, PhaseShiftHeterodyneEncoder, PhaseShiftHeterodyneDecoder);

}  // namespace sl
