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
    const float L = static_cast<float>(axis.length);
    kernels::forRows(size.height, [&](int r0, int r1) {
        kernels::RowScratch s(4, n);
        float *phase = s.row(0), *amp = s.row(1), *coord = s.row(2), *tmp = s.row(3);
        // Without the saturation test the record stays 0 and never masks.
        std::vector<uchar> maxAll(n, 0);
        std::vector<const uchar*> rows;
        for (int y = r0; y < r1; ++y) {
            uchar* mask = out.mask.ptr<uchar>(y);
            std::fill(mask, mask + n, uchar(255));
            if (opt.maskSaturated) std::fill(maxAll.begin(), maxAll.end(), uchar(0));
            for (int g = 0; g < G; ++g) {
                const PhaseGroup& grp = groups[g];
                rows.resize(grp.weights.size());
                for (int k = 0; k < grp.weights.size(); ++k)
                    rows[k] = frames[grp.firstFrame + k].ptr<uchar>(y);
                uchar* mx = opt.maskSaturated ? maxAll.data() : nullptr;
                if (g < G - 1 && g != shadingGroup)  // a cue: its phase only picks the next period
                    kernels::cuePhaseGroupRow(rows.data(), grp.weights, n, phase, mx);
                else
                    kernels::phaseGroupRow(rows.data(), grp.weights, n, phase, g == shadingGroup ? amp : nullptr,
                                           nullptr, mx);
                const float p = static_cast<float>(grp.period);
                const int maxK = static_cast<int>(std::ceil(axis.length / grp.period)) - 1;
                if (g == G - 1) {
                    // Unwrap (unless the chain is a single group), mask and shade in one pass.
                    kernels::unwrapFinishRow(phase, g > 0 ? coord : nullptr, p, maxK, amp, opt.minAmplitude,
                                             opt.shadingScale, maxAll.data(), L, n, out.coord.ptr<float>(y),
                                             mask, out.shading.ptr<uchar>(y));
                } else if (g == 0) {
                    const float scale = p / kernels::kTwoPi;
                    for (int i = 0; i < n; ++i) coord[i] = phase[i] * scale;
                } else {
                    kernels::unwrapRow(phase, coord, p, maxK, n, tmp, mask);
                    std::swap(coord, tmp);
                }
            }
        }
    });
    return out;
}

}  // namespace sl
