// Unit tests of the projector-γ estimate of one-period and spatially unwrapped decoders
// (core/codec/phase_ripple.h) and of the phase formulas' bends it inverts
// (kernels::phaseThroughGamma, GammaPhaseCorrection).
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/codec/phase_ripple.h"

namespace sl::kernels {
namespace {

const PhaseFormula kFormulas[] = {PhaseFormula::ThreeStep, PhaseFormula::FourStep, PhaseFormula::SectorRatio,
                                  PhaseFormula::TwoPlusOne};
const char* name(PhaseFormula f) {
    switch (f) {
    case PhaseFormula::ThreeStep: return "3-step";
    case PhaseFormula::FourStep: return "4-step";
    case PhaseFormula::SectorRatio: return "sector ratio";
    case PhaseFormula::TwoPlusOne: return "2+1";
    }
    return "?";
}

double angleBetween(double a, double b) { return std::abs(std::remainder(a - b, 2 * CV_PI)); }

// Every formula measures the true phase through a linear projector; through v^γ it bends it
// (by at least 0.01 rad somewhere, or there would be nothing to test), and the table of
// GammaPhaseCorrection takes the bent phase back to the true one.
TEST(PhaseRipple, EveryFormulaIsExactWhenLinearAndItsTableUndoesTheBend) {
    for (PhaseFormula f : kFormulas) {
        double linear = 0;
        for (int i = 0; i < 3600; ++i) {
            const double t = 2 * CV_PI * (i + 0.37) / 3600;
            linear = std::max(linear, angleBetween(phaseThroughGamma(f, t, 1.0), t));
        }
        EXPECT_LT(linear, 2e-4) << name(f);
        for (double gamma : {1.6, 2.2, 2.8}) {
            const GammaPhaseCorrection corr(gamma, f);
            double bend = 0, left = 0;
            for (int i = 0; i < 3600; ++i) {
                const double t = 2 * CV_PI * (i + 0.37) / 3600;
                float measured = static_cast<float>(phaseThroughGamma(f, t, gamma));
                bend = std::max(bend, angleBetween(measured, t));
                corr.apply(&measured, 1);
                left = std::max(left, angleBetween(measured, t));
            }
            std::printf("[ ripple ] %-12s gamma %.1f: bend up to %.3f rad, %.1e rad after the table\n", name(f),
                        gamma, bend, left);
            EXPECT_GT(bend, 0.01) << name(f) << ", gamma " << gamma;
            EXPECT_LT(left, 2e-3) << name(f) << ", gamma " << gamma;
        }
    }
}

// A coordinate map of one period (L = 1000 px) on a 960 x 720 camera: a tilted plane spanning
// 0.9 of the axis, and optionally a convex bump (a sphere's cap, 150 px of extra coordinate at
// its centre) over a third of the view, measured through v^γ by `f`, with 0.001 cycles (1 px)
// of Gaussian noise. The truth is kept for comparison.
struct OnePeriodView {
    cv::Mat truth, coord, mask;
};
OnePeriodView onePeriodView(PhaseFormula f, double gamma, bool bump, unsigned seed = 3) {
    const int w = 960, h = 720;
    const double L = 1000;
    OnePeriodView v;
    v.truth.create(h, w, CV_32F);
    v.coord.create(h, w, CV_32F);
    v.mask = cv::Mat(h, w, CV_8U, cv::Scalar(255));
    cv::Mat noise(h, w, CV_32F);
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::NORMAL, 0, 1.0);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double u = 40 + 0.9 * x + 0.08 * y + 5e-5 * x * y;
            if (bump) {
                const double r2 = (std::pow(x - 420.0, 2) + std::pow(y - 360.0, 2)) / (230.0 * 230.0);
                if (r2 < 1) u += 150 * std::sqrt(1 - r2);
            }
            u = std::fmod(u, L);
            v.truth.at<float>(y, x) = static_cast<float>(u);
            double m = phaseThroughGamma(f, 2 * CV_PI * u / L, gamma) * L / (2 * CV_PI);
            m = std::fmod(m + noise.at<float>(y, x) + L, L);
            v.coord.at<float>(y, x) = static_cast<float>(m);
        }
    return v;
}

double rmsError(const OnePeriodView& v) {
    double sq = 0;
    long n = 0;
    for (int y = 0; y < v.truth.rows; ++y)
        for (int x = 0; x < v.truth.cols; ++x) {
            const double d = std::remainder(v.coord.at<float>(y, x) - v.truth.at<float>(y, x), 1000.0);
            sq += d * d, ++n;
        }
    return std::sqrt(sq / n);
}

// On a plane the estimate finds γ (to 0.05), and the corrected map is as good as one corrected
// with the true γ (the table's slope stretches the noise where the bend crushes the sinusoid:
// 1.1–2.6 px rms from 1 px, against 19–51 px bent). The 4-step bend is not monotone in γ (it
// vanishes at γ = 2, where the response is a quadratic that four samples resolve), so at 1.6
// the estimate may land on the γ below with the same bend; its map is as good. With a convex
// object in front, whose curvature (all of one sign) covers a part of the phase only, the
// estimate is biased low (1.55 for 1.6, 2.11 for 2.2, 2.61 for 2.8 with the 3-step formula;
// 1.43, 1.96 and 2.48 before the fit weighed blocks by their residual variance), but the error
// still drops at least fivefold (to 1.9–7.2 px) or to within 25 % of the true γ's map; the
// 4-step bend, under 2 px there, may be left as it is. For a linear projector it finds 1 and
// leaves the map as it was, plane or object.
TEST(PhaseRipple, OnePeriodMapsGetTheirGammaMeasuredAndUndone) {
    for (PhaseFormula f : kFormulas)
        for (bool bump : {false, true}) {
            const std::string what = std::string(name(f)) + (bump ? ", with bump" : ", plane");
            OnePeriodView linear = onePeriodView(f, 1.0, bump);
            const cv::Mat before = linear.coord.clone();
            EXPECT_EQ(correctOnePeriodGamma(linear.coord, linear.mask, 1000, f), 1.0) << what;
            EXPECT_EQ(cv::norm(before, linear.coord, cv::NORM_INF), 0.0) << what << ": a linear map was changed";
            for (double gamma : {1.6, 2.2, 2.8}) {
                OnePeriodView v = onePeriodView(f, gamma, bump);
                const double bent = rmsError(v);
                OnePeriodView oracle = v;
                oracle.coord = v.coord.clone();
                const GammaPhaseCorrection& corr = GammaPhaseCorrection::shared(gamma, f);
                for (int y = 0; y < oracle.coord.rows; ++y) {
                    float* c = oracle.coord.ptr<float>(y);
                    for (int x = 0; x < oracle.coord.cols; ++x) c[x] *= static_cast<float>(2 * CV_PI / 1000);
                    corr.apply(c, oracle.coord.cols);
                    for (int x = 0; x < oracle.coord.cols; ++x) c[x] *= static_cast<float>(1000 / (2 * CV_PI));
                }
                const double best = rmsError(oracle);
                const double found = correctOnePeriodGamma(v.coord, v.mask, 1000, f);
                const double rms = rmsError(v);
                std::printf("[ ripple ] %-24s gamma %.1f: found %.2f, rms %.2f px (true gamma %.2f px, bent %.2f px)\n",
                            what.c_str(), gamma, found, rms, best, bent);
                if (!bump) {
                    if (!(f == PhaseFormula::FourStep && gamma < 2)) {
                        EXPECT_NEAR(found, gamma, 0.05) << what;
                    }
                    EXPECT_LE(rms, 1.1 * best + 0.05) << what << ", gamma " << gamma;
                } else if (bent > 2.0) {
                    EXPECT_LE(rms, std::max(bent / 5, 1.25 * best + 0.05)) << what << ", gamma " << gamma;
                } else {
                    EXPECT_LE(rms, bent + 1e-6) << what << ", gamma " << gamma;  // a small bend may be left
                }
            }
        }
}

// Too little to measure by: a map with under 1000 usable samples (a 60-pixel-wide strip) is
// left alone whatever its bend.
TEST(PhaseRipple, ASmallViewIsNotCorrected) {
    OnePeriodView v = onePeriodView(PhaseFormula::ThreeStep, 2.2, false);
    v.mask.setTo(0);
    v.mask.colRange(400, 460).setTo(255);
    EXPECT_EQ(correctOnePeriodGamma(v.coord, v.mask, 1000, PhaseFormula::ThreeStep), 1.0);
}

}  // namespace
}  // namespace sl::kernels
