// Robustness of every codec of this library (horizontal direction) against four disturbances,
// on synthetic frames made from the codec's own patterns: 5 % clipped highlights, a strong
// ambient offset, an uncompensated projector gamma of 2.2, and a depth discontinuity with mixed
// pixels. The requirement in each case: a pixel is either decoded correctly or masked. "Gross
// error" below means more than a quarter of the finest period (what an unwrapping or bit error
// causes; for one-period codecs 5 % of the axis).
#include <algorithm>
#include <cstdio>
#include <vector>

#include "codec_test_util.h"
#include "codec_tolerances.h"
#include "core/codec/phase_shift_3_unwrap.h"
#include "core/codec/phase_tools.h"

namespace sl::test {
namespace {

constexpr int kW = 912, kH = 570;

struct Outcome {
    CoordError err;
    cv::Mat up, mask;
};

// "Gross": more than a quarter of the finest period, and at least 4 times the ideal maximum error.
double grossError(const std::string& name) {
    return std::max(0.25 * finestPeriodFraction(name) * kW, 4 * tolerances().at(name).maxAbs);
}

Outcome run(const std::string& name, const SyntheticView& view, const Radiometry& rad) {
    const CodecParams p{kW, kH, CodecDir::Horizontal};
    auto enc = CodecRegistry::instance().createEncoder(name, p);
    auto dec = CodecRegistry::instance().createDecoder(name, p);
    // Spatial unwrapping is absolute only with a reference (see phase_shift_3_unwrap.h).
    if (auto* su = dynamic_cast<PhaseShift3UnwrapDecoder*>(dec.get()))
        su->setReference({100, 100}, view.u.at<double>(100, 100));
    const DecodedMaps m = dec->decode(renderFrames(*enc, view, rad));
    Outcome o;
    o.up = m.up;
    o.mask = m.mask;
    o.err = compareCoord(m.up, view.u, m.mask, grossError(name));
    return o;
}

// A vertical depth edge at column `edge`: from there on the view sees a far surface whose
// coordinates are shifted by (du, dv); the edge column mixes in the near surface (u2, v2, the
// unshifted view) with weight mix(y).
template <class Mix>
SyntheticView edgeView(int edge, double du, double dv, Mix mix) {
    SyntheticView view = planeView();
    view.u2 = view.u.clone();
    view.v2 = view.v.clone();
    view.mix = cv::Mat::zeros(view.u.size(), CV_64F);
    for (int y = 0; y < view.u.rows; ++y)
        for (int x = edge; x < view.u.cols; ++x) {
            view.u.at<double>(y, x) += du;
            view.v.at<double>(y, x) += dv;
            if (x == edge) view.mix.at<double>(y, x) = mix(y);
        }
    return view;
}

// The valid pixels of columns x0..x1 that decode more than `gross` outside the range between the
// near surface (u2) and the far one (u2 + du); the worst such distance into `worst`.
long offBothSurfaces(const Outcome& o, const SyntheticView& view, int x0, int x1, double du, double gross,
                     double& worst, long& valid) {
    long outside = 0;
    for (int y = 0; y < view.u.rows; ++y)
        for (int x = x0; x <= x1; ++x) {
            if (!o.mask.at<uchar>(y, x)) continue;
            ++valid;
            const double a = view.u2.at<double>(y, x), b = a + du, d = o.up.at<float>(y, x);
            const double off = std::max({0.0, std::min(a, b) - d, d - std::max(a, b)});
            if (off > gross) ++outside, worst = std::max(worst, off);
        }
    return outside;
}

class Robustness : public ::testing::TestWithParam<std::string> {};

// Guards against the original's habit of decoding clipped samples (biased phase) as valid.
TEST_P(Robustness, SaturatedHighlightsAreDecodedOrMasked) {
    const std::string name = GetParam();
    Radiometry rad;
    rad.saturatedFraction = 0.05;
    const Outcome o = run(name, planeView(), rad);
    std::printf("[ robustness ] %s saturation: rms %.3f px, valid %.1f %%, gross %ld\n", name.c_str(),
                o.err.rms, 100 * o.err.completeness(), o.err.bad);
    EXPECT_EQ(o.err.bad, 0) << name;
    // The 95 % unclipped pixels stay mostly valid (Descatter's single axis masks ~18 % anyway).
    EXPECT_GE(o.err.completeness(), name == "PhaseShiftDescatter" ? 0.7 : 0.8) << name;
}

TEST_P(Robustness, StrongAmbientLightDoesNotChangeTheResult) {
    const std::string name = GetParam();
    Radiometry rad;
    rad.ambient = 110;
    rad.gain = 0.5;
    const Outcome o = run(name, planeView(), rad);
    std::printf("[ robustness ] %s ambient: rms %.3f px, valid %.1f %%\n", name.c_str(), o.err.rms,
                100 * o.err.completeness());
    EXPECT_EQ(o.err.bad, 0) << name;
    EXPECT_GE(o.err.completeness(), name == "PhaseShiftDescatter" ? 0.7 : 0.95) << name;
    // Half the gain doubles the relative quantisation error of the camera, no more.
    EXPECT_LE(o.err.rms, 2.5 * tolerances().at(name).rms) << name;
}

TEST_P(Robustness, ProjectorGammaCausesNoGrossErrors) {
    const std::string name = GetParam();
    Radiometry rad;
    rad.gamma = 2.2;
    rad.noiseSigma = 1.0;  // the estimates of γ must not need noise-free frames
    const Outcome o = run(name, planeView(), rad);
    std::printf("[ robustness ] %s gamma 2.2: rms %.3f px, max %.3f px, valid %.1f %%, gross %ld\n",
                name.c_str(), o.err.rms, o.err.maxAbs, 100 * o.err.completeness(), o.err.bad);
    EXPECT_EQ(o.err.bad, 0) << name;
    if (name == "FastRatio") {
        // Three frames cannot identify a non-linear response, only detect it (negative implied
        // dark level, fast_ratio.h): the whole view is masked (0 % valid at gamma 2.2).
        EXPECT_LT(o.err.completeness(), 0.01) << name << ": uncompensated gamma not detected";
    } else {
        // With 1 DN of noise. PhaseShiftModulated, PhaseShiftN and PhaseShiftNStep measure gamma
        // by the consistency of their phase chain and undo the 3-step bend
        // (kernels::gammaFromChainConsistency): 100 % valid, 0.02–0.08 px rms (PhaseShiftN kept
        // 81 % and NStep 87 % before, masking the cue's period errors). PhaseShiftMicro fits
        // gamma by its match residual, linearises, and scores its three leading candidates again
        // in grey levels (phase_shift_micro.cpp): 100 % valid, 0.14 px rms (86 period errors when
        // it decided on the linearised match alone, 385 before that had a margin test). PhaseShiftDescatter
        // fits gamma by the constancy of its fine/cue amplitude ratio and linearises
        // (phase_shift_descatter.cpp): 76.2 % valid (82 % at gamma 1 without noise, its
        // single-axis ambiguity mask), 0.71 px rms. The one-period codecs measure gamma by the
        // ripple of their bend (CueGamma.OnePeriodCodecs…); the others are insensitive: 99.3–100 %
        // valid.
        EXPECT_GE(o.err.completeness(), name == "PhaseShiftDescatter" ? 0.7 : 0.97) << name;
    }
}

// A vertical step in the projector coordinate (a depth edge) with 50/50 mixed pixels on it.
TEST_P(Robustness, DepthDiscontinuityIsDecodedOrMasked) {
    const std::string name = GetParam();
    const int edge = 320;
    // Half of the edge column sees the near surface.
    const SyntheticView view = edgeView(edge, 137.3, 61.7, [](int) { return 0.5; });
    const Outcome o = run(name, view, Radiometry{});
    const double gross = grossError(name);
    cv::Mat away(view.u.size(), CV_8U, cv::Scalar(255));
    away.colRange(edge - 2, edge + 3).setTo(0);
    const CoordError e = compareCoord(o.up, view.u, o.mask, gross, away);
    std::printf("[ robustness ] %s discontinuity: rms %.3f px, valid %.1f %% (away from the edge)\n",
                name.c_str(), e.rms, 100 * e.completeness());
    EXPECT_EQ(e.bad, 0) << name;
    // Spatial unwrapping cannot cross a step of more than a quarter period; one side is masked.
    EXPECT_GE(e.completeness(), name == "PhaseShift3Unwrap" ? 0.3 : 0.7) << name;
    // On the edge: masked, or between the two surfaces.
    double worst = 0;
    long valid = 0;
    const long outside = offBothSurfaces(o, view, edge - 2, edge + 2, 137.3, gross, worst, valid);
    EXPECT_EQ(outside, 0) << name << ": edge pixels decoded off both surfaces";
}

// Depth edges whose mixed pixels see every proportion of the two surfaces (2 % to 98 % of the
// near one, varying along the edge) for steps of 23 to 378 px in the projector coordinate, with
// 0.5 DN of noise. A mixed pixel's phases fit neither surface, and temporal unwrapping can turn them
// into a coordinate far from both: such a pixel must be masked (or decode between the
// surfaces). Before this test: PhaseShiftHeterodyne passed its beat tests with 172 of 1095
// decoded mixed pixels up to 455 px off both surfaces (now it tests its phases against the
// decoded coordinate); PhaseShift3Unwrap's fill crossed a 0.6-period step along the ramp of
// mixed pixels by the short arc, a period wrong for the whole far side (now it masks their
// modulation dip); PhaseShiftMicro had 57 and GrayCodePhaseShift 2 mixed pixels off by 63–67 px
// (now: the match residual, the unsure Gray planes). Spatial unwrapping can only take
// the short arc across any step, so PhaseShift3Unwrap is given the steps where that arc is
// blocked: 0.43 and 0.6 of its 228 px period.
TEST_P(Robustness, MixedPixelsOnDepthEdgesAreMaskedOrBetweenTheSurfaces) {
    const std::string name = GetParam();
    const bool spatial = name == "PhaseShift3Unwrap";
    const std::vector<double> steps =
        spatial ? std::vector<double>{97.1, 137.3} : std::vector<double>{23.1, 97.1, 137.3, 301.9, 377.7};
    const double gross = grossError(name);
    const int edge = 320;
    long edgeValid = 0, outside = 0, bad = 0;
    double worst = 0;
    const int rows = planeView().u.rows;
    for (const double step : steps) {
        // The far side shifted down, so it stays on the screen (u ≥ 11).
        const SyntheticView view = edgeView(edge, -step, -0.1 * step, [&](int y) {
            return 0.02 + 0.96 * y / (rows - 1.0);
        });
        Radiometry rad;
        rad.noiseSigma = 0.5;
        const Outcome o = run(name, view, rad);
        cv::Mat away(view.u.size(), CV_8U, cv::Scalar(255));
        away.colRange(edge - 2, edge + 3).setTo(0);
        bad += compareCoord(o.up, view.u, o.mask, gross, away).bad;
        outside += offBothSurfaces(o, view, edge, edge, -step, gross, worst, edgeValid);
    }
    std::printf("[ robustness ] %s mixed edges: %ld edge pixels decoded, %ld off both surfaces (worst %.1f px), "
                "%ld gross away from the edge\n",
                name.c_str(), edgeValid, outside, worst, bad);
    EXPECT_EQ(outside, 0) << name << ": mixed pixels decoded off both surfaces";
    EXPECT_EQ(bad, 0) << name << ": gross errors away from the edges";
}

// The core's recommended codec through an uncompensated projector gamma. Its bend of the 3-step
// phase (±0.28 rad at γ = 2.2) is ±2.5 px on the 57 px fine period of this screen, and 16 times
// that on the cue, where it picks wrong periods that the consistency test cannot see. The
// decoder measures γ by the consistency of the two phases and undoes the bend: it must find γ
// to 0.05, keep the view and decode it to a small fraction of a pixel, along either axis.
TEST(CueGamma, PhaseShift2x3MeasuresAndUndoesProjectorGamma) {
    const SyntheticView view = planeView();
    for (CodecDir dir : {CodecDir::Horizontal, CodecDir::Vertical})
        for (double gamma : {1.0, 1.6, 2.2, 2.8}) {
            const CodecParams p{kW, kH, dir};
            auto enc = CodecRegistry::instance().createEncoder("PhaseShift2x3", p);
            auto dec = CodecRegistry::instance().createDecoder("PhaseShift2x3", p);
            Radiometry rad;
            rad.gamma = gamma;
            rad.noiseSigma = 1.0;
            const FrameSequence frames = renderFrames(*enc, view, rad);
            const double found = pstools::estimateCueGamma(frames.data(), 16, 55.f);
            const bool h = dir == CodecDir::Horizontal;
            const DecodedMaps m = dec->decode(frames);
            const double period = (h ? kW : kH) / 16.0;
            const CoordError e = compareCoord(h ? m.up : m.vp, h ? view.u : view.v, m.mask, period / 4);
            std::printf("[ cue gamma ] %s gamma %.1f: found %.2f, rms %.3f px, max %.3f px, valid %.1f %%, gross %ld\n",
                        toString(dir).c_str(), gamma, found, e.rms, e.maxAbs, 100 * e.completeness(), e.bad);
            const std::string what = toString(dir) + ", gamma " + std::to_string(gamma);
            if (gamma == 1.0)
                EXPECT_EQ(found, 1.0) << what << ": a linear projector must not be corrected";
            else
                EXPECT_NEAR(found, gamma, 0.05) << what;
            EXPECT_EQ(e.bad, 0) << what;
            EXPECT_GE(e.completeness(), 0.97) << what;
            // Uncorrected (horizontal): 1.0 px rms and 40 % valid at gamma 1.6; 24 px rms, 33 % valid and
            // 18 477 gross errors at 2.2. Corrected, the crushed dark half of the sinusoid raises the
            // noise: 0.07 px rms at gamma 1, 0.10 at 2.2, 0.16 at 2.8.
            EXPECT_LE(e.rms, 0.2) << what;
        }
}

// PhaseShift3Unwrap has no second group to measure a projector gamma against; its spatially
// unwrapped phase keeps the 3-step bend as a ripple of three cycles per fringe (7.5 px rms on
// this view at gamma 2.2). The decoder measures γ by that ripple and undoes it.
TEST(CueGamma, PhaseShift3UnwrapUndoesTheRipple) {
    const SyntheticView view = planeView();
    for (double gamma : {1.0, 1.6, 2.2, 2.8}) {
        Radiometry rad;
        rad.gamma = gamma;
        rad.noiseSigma = 1.0;
        const Outcome o = run("PhaseShift3Unwrap", view, rad);
        std::printf("[ cue gamma ] PhaseShift3Unwrap gamma %.1f: rms %.3f px, max %.3f px, valid %.1f %%\n", gamma,
                    o.err.rms, o.err.maxAbs, 100 * o.err.completeness());
        // Corrected: 0.27 px rms at 1, 0.30 at 1.6, 0.42 at 2.2, 0.64 at 2.8 (the crushed dark
        // part of the fringe is noisier); uncorrected it was 7.5 px at 2.2.
        EXPECT_LE(o.err.rms, 0.8) << "gamma " << gamma;
        EXPECT_EQ(o.err.bad, 0) << "gamma " << gamma;
        EXPECT_GE(o.err.completeness(), 0.97) << "gamma " << gamma;
    }
}

// The one-period codecs have no second phase either: through an uncompensated gamma their phase
// is bent by a known function of itself (kernels::phaseThroughGamma), which on this view was
// 29–30 px rms (PhaseShift3, PhaseShift3FastWrap, PhaseShift2p1) and 1.5 px (PhaseShift4) at
// gamma 2.2, under the Robustness test's bound of 5 % of the axis but far from decoded. The
// decoders measure γ by the ripple the bend leaves on the view and undo it
// (kernels::correctOnePeriodGamma): the error must stay within twice that at gamma 1 with the
// same noise (the crushed dark half of the sinusoid is noisier), and gamma 1 must be left alone.
TEST(CueGamma, OnePeriodCodecsMeasureAndUndoProjectorGamma) {
    const SyntheticView view = planeView();
    for (const char* name : {"PhaseShift3", "PhaseShift4", "PhaseShift3FastWrap", "PhaseShift2p1"}) {
        double linear = 0;
        for (double gamma : {1.0, 1.6, 2.2}) {
            Radiometry rad;
            rad.gamma = gamma;
            rad.noiseSigma = 1.0;
            const CodecParams p{kW, kH, CodecDir::Horizontal};
            auto enc = CodecRegistry::instance().createEncoder(name, p);
            auto dec = CodecRegistry::instance().createDecoder(name, p);
            const DecodedMaps m = dec->decode(renderFrames(*enc, view, rad));
            const CoordError e = compareCoord(m.up, view.u, m.mask, 0.05 * kW);
            std::printf("[ cue gamma ] %s gamma %.1f: rms %.3f px, max %.3f px, valid %.1f %%\n", name, gamma, e.rms,
                        e.maxAbs, 100 * e.completeness());
            if (gamma == 1.0) linear = e.rms;
            // Measured: at gamma 1 1.10 / 0.97 / 1.10 / 1.82 px rms (PhaseShift3 / 4 / FastWrap /
            // 2p1), at 2.2 1.67 / 0.99 / 1.67 / 3.09 px.
            EXPECT_LE(e.rms, 2.0 * linear) << name << ", gamma " << gamma;
            EXPECT_EQ(e.bad, 0) << name << ", gamma " << gamma;
            EXPECT_GE(e.completeness(), 0.97) << name << ", gamma " << gamma;
        }
    }
}

std::vector<std::string> names() {
    std::vector<std::string> n;
    for (const auto& [k, v] : tolerances()) n.push_back(k);
    return n;
}

INSTANTIATE_TEST_SUITE_P(Codecs, Robustness, ::testing::ValuesIn(names()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace sl::test
