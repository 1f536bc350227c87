#include "core/codec/phase_chain.h"

#include <algorithm>
#include <cmath>

namespace sl {

cv::Mat phaseGroupPattern(int step, int steps, double period, int length) {
    return kernels::phaseRowPattern(length, 2.0 * CV_PI * step / steps, period);
}

namespace {

// Whether a group is a 3-step group of the shifts 0, 2π/3, 4π/3 (either sense), whose phase a
// projector γ bends by kernels::GammaPhaseCorrection's function.
bool isThreeStep(const kernels::StepWeights& w) {
    if (w.size() != 3) return false;
    for (int sign : {+1, -1}) {
        const kernels::StepWeights u = kernels::StepWeights::uniform(3, 0.0, sign);
        bool same = true;
        for (int k = 0; k < 3; ++k)
            same &= std::fabs(u.c[k] - w.c[k]) < 1e-5f && std::fabs(u.s[k] - w.s[k]) < 1e-5f;
        if (same) return true;
    }
    return false;
}

// Every group's phase at about 3000 pixels on a regular grid that are unclipped and whose last
// group's amplitude passes the mask threshold.
kernels::ChainSample sampleChain(const cv::Mat* frames, const std::vector<PhaseGroup>& groups,
                                 float minAmplitude) {
    const cv::Size size = frames[0].size();
    const int step = std::max(2, static_cast<int>(std::sqrt(size.area() / 3000.0)));
    kernels::ChainSample out(groups.size());
    std::vector<float> ph(groups.size());
    for (int y = step / 2; y < size.height; y += step)
        for (int x = step / 2; x < size.width; x += step) {
            bool ok = true;
            float amp = 0;
            for (size_t g = 0; g < groups.size() && ok; ++g) {
                const kernels::StepWeights& w = groups[g].weights;
                float S = 0, C = 0;
                for (int k = 0; k < w.size(); ++k) {
                    const uchar v = frames[groups[g].firstFrame + k].ptr<uchar>(y)[x];
                    ok &= v < 250;
                    S += w.s[k] * v;
                    C += w.c[k] * v;
                }
                ph[g] = kernels::atan2p(S, C);
                amp = w.ampScale * std::hypot(S, C);
            }
            if (!ok || !(amp > std::max(minAmplitude, 10.0f))) continue;
            for (size_t g = 0; g < groups.size(); ++g) out[g].push_back(ph[g]);
        }
    return out;
}

}  // namespace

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
    // An uncompensated projector γ, measured by the chain's consistency, is undone on its 3-step
    // groups before they unwrap the next one (kernels::gammaFromChainConsistency).
    std::vector<bool> bent(G);
    std::vector<double> period(G);
    bool anyBent = false;
    for (int g = 0; g < G; ++g) {
        bent[g] = isThreeStep(groups[g].weights);
        anyBent = anyBent || bent[g];
        period[g] = groups[g].period / axis.length;
    }
    const double gamma = opt.correctGamma && G >= 2 && anyBent
                             ? kernels::gammaFromChainConsistency(sampleChain(frames, groups, opt.minAmplitude),
                                                                  period, bent)
                             : 1.0;
    const kernels::GammaPhaseCorrection& corr = kernels::GammaPhaseCorrection::shared(gamma);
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
                if (bent[g] && corr.active()) corr.apply(phase, n);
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
