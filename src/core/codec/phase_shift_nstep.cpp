#include "core/codec/phase_shift_nstep.h"

namespace sl {

cv::Mat PhaseShiftNStepEncoder::axisPattern(int k, const CodecAxis& a) const {
    if (k < kSteps) return phaseGroupPattern(k, kSteps, double(a.length) / kPeriods, a.length);
    return phaseGroupPattern(k - kSteps, 3, a.length, a.length);
}

AxisMaps PhaseShiftNStepDecoder::decodeAxis(const cv::Mat* frames, const CodecAxis& a) const {
    using E = PhaseShiftNStepEncoder;
    constexpr int N = E::kSteps;
    std::vector<double> d1(N), d2(N), d4(N);
    for (int k = 0; k < N; ++k) d1[k] = 2 * CV_PI * k / N, d2[k] = 2 * d1[k], d4[k] = 4 * d1[k];
    const kernels::StepWeights w1 = kernels::StepWeights::fromShifts(d1),
                               w2 = kernels::StepWeights::fromShifts(d2),
                               w4 = kernels::StepWeights::fromShifts(d4),
                               w3 = kernels::StepWeights::uniform(3);
    const cv::Size size = frames[0].size();
    const int n = size.width;
    const float L = static_cast<float>(a.length), period = L / E::kPeriods;
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    kernels::forRows(size.height, [&](int r0, int r1) {
        kernels::RowScratch s(10, n);
        float *S1 = s.row(0), *C1 = s.row(1), *S2 = s.row(2), *C2 = s.row(3), *S4 = s.row(4),
              *C4 = s.row(5), *Sc = s.row(6), *Cc = s.row(7), *phase = s.row(8), *tmp = s.row(9);
        std::vector<uchar> mx(n), mxc(n);
        const uchar* fine[N];
        const uchar* cue[3];
        for (int y = r0; y < r1; ++y) {
            for (int k = 0; k < N; ++k) fine[k] = frames[k].ptr<uchar>(y);
            for (int k = 0; k < 3; ++k) cue[k] = frames[N + k].ptr<uchar>(y);
            kernels::accumulateRow(fine, w1, n, S1, C1, nullptr, mx.data());
            kernels::accumulateRow(fine, w2, n, S2, C2, nullptr, nullptr);
            kernels::accumulateRow(fine, w4, n, S4, C4, nullptr, nullptr);
            kernels::accumulateRow(cue, w3, n, Sc, Cc, nullptr, mxc.data());
            // Cue phase with the projector's harmonics (measured on the 9-step group) removed:
            // keeps the period choice right under an uncompensated gamma.
            kernels::harmonicCorrectedPhaseRow(Sc, Cc, S1, C1, S2, C2, S4, C4, n, tmp);
            const float cs = L / kernels::kTwoPi;
            for (int i = 0; i < n; ++i) tmp[i] *= cs;
            kernels::phaseRow(S1, C1, 1.0f, n, phase, S2);  // S2 reused for B
            float* coord = out.coord.ptr<float>(y);
            uchar* mask = out.mask.ptr<uchar>(y);
            std::fill(mask, mask + n, uchar(255));
            kernels::unwrapRow(phase, tmp, period, E::kPeriods - 1, n, coord, mask);
            kernels::thresholdMaskRow(S2, 20.0f, n, mask);
            kernels::toShadingRow(S2, 1.0f, n, out.shading.ptr<uchar>(y));
            for (int i = 0; i < n; ++i) mx[i] = std::max(mx[i], mxc[i]);
            kernels::saturationMaskRow(mx.data(), n, mask);
            kernels::maskEdgeRow(coord, L, n, mask);
        }
    });
    return out;
}

SL_REGISTER_CODEC("PhaseShiftNStep", "9-step phase shift, 24 periods, with a 3-step cue", 3, false,
                  PhaseShiftNStepEncoder, PhaseShiftNStepDecoder);

}  // namespace sl
