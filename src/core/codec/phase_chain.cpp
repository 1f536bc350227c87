#include "core/codec/phase_chain.h"

#include "core/codec/phase_ripple.h"

#include <algorithm>
#include <cmath>

namespace sl {

cv::Mat phaseGroupPattern(int step, int steps, double period, int length) {
    return kernels::phaseRowPattern(length, 2.0 * CV_PI * step / steps, period);
}

namespace {

// Whether w is the uniform n-step group from phase 0 (either sense).
bool isUniform(const kernels::StepWeights& w, int n) {
    if (w.size() != n) return false;
    for (int sign : {+1, -1}) {
        const kernels::StepWeights u = kernels::StepWeights::uniform(n, 0.0, sign);
        bool same = true;
        for (int k = 0; k < n; ++k)
            same &= std::fabs(u.c[k] - w.c[k]) < 1e-5f && std::fabs(u.s[k] - w.s[k]) < 1e-5f;
        if (same) return true;
    }
    return false;
}
// Whether a group is a 3-step group of the shifts 0, 2π/3, 4π/3 (either sense), whose phase a
// projector γ bends by kernels::GammaPhaseCorrection's function.
bool isThreeStep(const kernels::StepWeights& w) { return isUniform(w, 3); }

// The γ sample of row y: every group's phase at every step-th pixel that is unclipped and whose
// shading group's amplitude passes the mask threshold. Recomputed by one scalar rule rather
// than copied from the row kernels, so that every instruction-set build measures the same γ
// (their last bits can move the estimate by a hundredth).
void sampleChainRow(const cv::Mat* frames, const std::vector<PhaseGroup>& groups, int shadingGroup,
                    float minAmplitude, int y, int step, int n, kernels::ChainSample& slot) {
    const int G = static_cast<int>(groups.size());
    slot.assign(G, {});
    for (auto& v : slot) v.reserve(static_cast<size_t>(n / step + 1));
    std::vector<const uchar*> rows;  // the row of every frame of the chain, group by group
    for (const PhaseGroup& grp : groups)
        for (int k = 0; k < grp.weights.size(); ++k) rows.push_back(frames[grp.firstFrame + k].ptr<uchar>(y));
    std::vector<float> ph(G);
    for (int x = step / 2; x < n; x += step) {
        int hi = 0;
        float amp = 0;
        const uchar* const* f = rows.data();
        for (int g = 0; g < G; ++g) {
            const kernels::StepWeights& w = groups[g].weights;
            float S = 0, C = 0;
            for (int k = 0; k < w.size(); ++k) {
                const uchar v = (*f++)[x];
                hi = std::max(hi, static_cast<int>(v));
                S += w.s[k] * v;
                C += w.c[k] * v;
            }
            ph[g] = kernels::atan2p(S, C);
            if (g == shadingGroup) amp = w.ampScale * std::sqrt(S * S + C * C);
        }
        if (hi >= 250 || !(amp > std::max(minAmplitude, 10.0f))) continue;
        for (int g = 0; g < G; ++g) slot[g].push_back(ph[g]);
    }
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
    // groups before they unwrap the next one (kernels::gammaFromChainConsistency). The sample
    // (every group's phase at about 1500 pixels on a regular grid that are unclipped and pass
    // the amplitude threshold) is taken by the decode itself on its rows while they are in the
    // cache, so a linear projector costs no extra pass over the frames; only a γ ≠ 1 decodes the
    // sequence a second time, corrected.
    std::vector<bool> bent(G);
    std::vector<double> period(G);
    bool anyBent = false;
    for (int g = 0; g < G; ++g) {
        bent[g] = isThreeStep(groups[g].weights);
        anyBent = anyBent || bent[g];
        period[g] = groups[g].period / axis.length;
    }
    const bool measure = opt.correctGamma && G >= 2 && anyBent;
    const int step = std::max(2, static_cast<int>(std::sqrt(size.area() / 1500.0)));
    const int slots = (size.height + step - 1) / step;
    std::vector<kernels::ChainSample> sampled(measure ? slots : 0);  // per sampled row
    // One row of the chain into coordOut, mask and shadingOut (scratch: four rows, the
    // saturation record, the frame row pointers).
    struct RowState {
        kernels::RowScratch s;
        std::vector<uchar> maxAll;  // without the saturation test it stays 0 and never masks
        std::vector<const uchar*> rows;
        explicit RowState(int n) : s(4, n), maxAll(n, 0) {}
    };
    auto decodeRow = [&](int y, const kernels::GammaPhaseCorrection* corr, RowState& st, float* coordOut,
                         uchar* mask, uchar* shadingOut) {
        float *phase = st.s.row(0), *amp = st.s.row(1), *coord = st.s.row(2), *tmp = st.s.row(3);
        std::vector<uchar>& maxAll = st.maxAll;
        std::vector<const uchar*>& rows = st.rows;
        std::fill(mask, mask + n, uchar(255));
        if (opt.maskSaturated) std::fill(maxAll.begin(), maxAll.end(), uchar(0));
        for (int g = 0; g < G; ++g) {
            const PhaseGroup& grp = groups[g];
            rows.resize(grp.weights.size());
            for (int k = 0; k < grp.weights.size(); ++k)
                rows[k] = frames[grp.firstFrame + k].ptr<uchar>(y);
            uchar* mx = opt.maskSaturated ? maxAll.data() : nullptr;
            // A cue's phase only picks the next period: the cheaper atan2 is enough,
            // except where the γ table bends it (and would stretch its error).
            if (g < G - 1 && g != shadingGroup && !(corr && bent[g]))
                kernels::cuePhaseGroupRow(rows.data(), grp.weights, n, phase, mx);
            else
                kernels::phaseGroupRow(rows.data(), grp.weights, n, phase,
                                       g == shadingGroup ? amp : nullptr, nullptr, mx);
            if (corr && bent[g]) corr->apply(phase, n);
            const float p = static_cast<float>(grp.period);
            const int maxK = static_cast<int>(std::ceil(axis.length / grp.period)) - 1;
            if (g == G - 1) {
                // Unwrap (unless the chain is a single group), mask and shade in one pass.
                kernels::unwrapFinishRow(phase, g > 0 ? coord : nullptr, p, maxK, amp, opt.minAmplitude,
                                         opt.shadingScale, maxAll.data(), L, n, coordOut, mask, shadingOut);
            } else if (g == 0) {
                const float scale = p / kernels::kTwoPi;
                for (int i = 0; i < n; ++i) coord[i] = phase[i] * scale;
            } else {
                kernels::unwrapRow(phase, coord, p, maxK, n, tmp, mask);
                std::swap(coord, tmp);
            }
        }
    };
    // A one-period chain's wrap guard: the noise constant from every 16th row decoded ahead,
    // then each row's test while it is in the cache (kernels::measureWrapNoise).
    const bool guard = opt.wrapGuard && G == 1 && std::abs(groups[0].period - axis.length) < 1e-6 * axis.length;
    double wrapK = 0;
    if (guard) {
        RowState st(n);
        wrapK = kernels::measureWrapNoise(size.height, n, L, [&](int y, float* c, uchar* m, uchar* sh) {
            decodeRow(y, nullptr, st, c, m, sh);
        });
    }
    auto run = [&](const kernels::GammaPhaseCorrection* corr) {
        kernels::forRows(size.height, [&](int r0, int r1) {
            RowState st(n);
            for (int y = r0; y < r1; ++y) {
                const bool sampleRow = !corr && measure && y % step == step / 2;
                float* c = out.coord.ptr<float>(y);
                uchar *m = out.mask.ptr<uchar>(y), *sh = out.shading.ptr<uchar>(y);
                decodeRow(y, corr, st, c, m, sh);
                if (guard) kernels::maskWrapRow(c, sh, L, wrapK, n, m);
                if (sampleRow)
                    sampleChainRow(frames, groups, shadingGroup, opt.minAmplitude, y, step, n, sampled[y / step]);
            }
        });
    };
    run(nullptr);
    // A one-period group has no second phase to check it against: the ripple of its bend on
    // the scene's surfaces measures γ instead (kernels::correctOnePeriodGamma).
    const bool onePeriod = G == 1 && std::abs(groups[0].period - axis.length) < 1e-6 * axis.length;
    if (opt.correctGamma && onePeriod && (bent[0] || isUniform(groups[0].weights, 4)))
        kernels::correctOnePeriodGamma(out.coord, out.mask, axis.length,
                                       bent[0] ? kernels::PhaseFormula::ThreeStep : kernels::PhaseFormula::FourStep);
    if (!measure) return out;
    kernels::ChainSample sample(G);  // in row order, whatever the threads' schedule
    for (const kernels::ChainSample& slot : sampled)
        for (int g = 0; g < G && g < static_cast<int>(slot.size()); ++g)
            sample[g].insert(sample[g].end(), slot[g].begin(), slot[g].end());
    const kernels::GammaPhaseCorrection& corr =
        kernels::GammaPhaseCorrection::shared(kernels::gammaFromChainConsistency(sample, period, bent));
    if (corr.active()) run(&corr);
    return out;
}

}  // namespace sl
