#include "core/codec/phase_chain.h"

#include <cmath>

namespace sl {

cv::Mat phaseGroupPattern(int step, int steps, double period, int length) {
    return kernels::phaseRowPattern(length, 2.0 * CV_PI * step / steps, period);
}

AxisMaps decodePhaseChain(const cv::Mat* frames, const std::vector<PhaseGroup>& groups,
                          const CodecAxis& axis, const PhaseChainOptions& opt) {
    const cv::Size size = frames[0].size();
    AxisMaps out;
    out.coord.create(size, CV_32F);
    out.mask.create(size, CV_8U);
    out.shading.create(size, CV_8U);
    const int G = static_cast<int>(groups.size());
    const int shadingGroup = opt.shadingGroup < 0 ? G - 1 : opt.shadingGroup;
    const int n = size.width;
    kernels::forRows(size.height, [&](int r0, int r1) {
        kernels::RowScratch s(5, n);
        float *S = s.row(0), *C = s.row(1), *phase = s.row(2), *amp = s.row(3), *tmp = s.row(4);
        std::vector<uchar> maxAll(n), maxG(n);
        std::vector<const uchar*> rows;
        for (int y = r0; y < r1; ++y) {
            float* coord = out.coord.ptr<float>(y);
            uchar* mask = out.mask.ptr<uchar>(y);
            std::fill(mask, mask + n, uchar(255));
            for (int g = 0; g < G; ++g) {
                const PhaseGroup& grp = groups[g];
                rows.resize(grp.weights.size());
                for (int k = 0; k < grp.weights.size(); ++k)
                    rows[k] = frames[grp.firstFrame + k].ptr<uchar>(y);
                kernels::accumulateRow(rows.data(), grp.weights, n, S, C, nullptr,
                                       g == 0 ? maxAll.data() : maxG.data());
                if (g > 0)
                    for (int i = 0; i < n; ++i) maxAll[i] = std::max(maxAll[i], maxG[i]);
                const bool wantAmp = g == shadingGroup;
                kernels::phaseRow(S, C, grp.weights.ampScale, n, phase, wantAmp ? amp : nullptr);
                const float p = static_cast<float>(grp.period);
                if (g == 0) {
                    const float scale = p / kernels::kTwoPi;
                    for (int i = 0; i < n; ++i) coord[i] = phase[i] * scale;
                } else {
                    const int maxK = static_cast<int>(std::ceil(axis.length / grp.period)) - 1;
                    std::copy(coord, coord + n, tmp);
                    kernels::unwrapRow(phase, tmp, p, maxK, n, coord, mask);
                }
                if (wantAmp) {
                    kernels::thresholdMaskRow(amp, opt.minAmplitude, n, mask);
                    kernels::toShadingRow(amp, opt.shadingScale, n, out.shading.ptr<uchar>(y));
                }
            }
            kernels::maskEdgeRow(coord, static_cast<float>(axis.length), n, mask);
            if (opt.maskSaturated) kernels::saturationMaskRow(maxAll.data(), n, mask);
        }
    });
    return out;
}

}  // namespace sl
