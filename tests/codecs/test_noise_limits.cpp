// Noise-limited precision of PhaseShiftModulated and PhaseShiftMicro: on synthetic frames with
// additive Gaussian noise of known σ, the decoded coordinate's RMS error must come close to the
// Cramér–Rao bound of the pattern set (docs/codecs.md, "Noise limits"), and well below what the
// estimators that use only part of the frames can reach (Modulated: the carrier-removal
// statistic alone; Micro: the three shifted frames alone). Micro must also make no period error.
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "codec_test_util.h"
#include "core/codec/codec.h"
#include "core/codec/phase_shift_micro.h"

namespace sl::test {
namespace {

constexpr double kSigma = 2.0;                    // added noise, grey levels
constexpr double kAmbient = 10.0, kGain = 0.9;    // Radiometry defaults of renderFrames
constexpr int kW = 912, kH = 570;                 // test screen

// Frame intensities (without noise) as a function of the parameters p; p[0] is the coordinate u.
using Model = std::function<std::vector<double>(const std::vector<double>&)>;

// Cramér–Rao bound of u (variance) for Gaussian noise of variance σ² per frame: (J⁻¹)_00 with
// J = Σ_k ∇μ_k ∇μ_kᵀ / σ². The noise includes the 8-bit rounding of the frames and of the
// patterns (each ~1/12 grey level², the latter scaled by the gain).
double crbVariance(const Model& m, const std::vector<double>& p) {
    const double var = kSigma * kSigma + 1.0 / 12 + kGain * kGain / 12;
    const int np = static_cast<int>(p.size());
    std::vector<std::vector<double>> d(np);
    for (int j = 0; j < np; ++j) {
        std::vector<double> a = p, b = p;
        const double h = 1e-4;
        a[j] += h, b[j] -= h;
        const auto fa = m(a), fb = m(b);
        for (size_t k = 0; k < fa.size(); ++k) d[j].push_back((fa[k] - fb[k]) / (2 * h));
    }
    cv::Mat J(np, np, CV_64F, cv::Scalar(0));
    for (int i = 0; i < np; ++i)
        for (int j = 0; j < np; ++j)
            for (size_t k = 0; k < d[i].size(); ++k) J.at<double>(i, j) += d[i][k] * d[j][k] / var;
    return cv::Mat(J.inv(cv::DECOMP_SVD)).at<double>(0, 0);
}

// RMS of the bound over the decoded pixels of the view (every 5th pixel).
double crbRms(const Model& m, const SyntheticView& view, const cv::Mat& mask,
              const std::function<std::vector<double>(double u, double v)>& params) {
    double s = 0;
    long n = 0;
    for (int y = 0; y < view.u.rows; y += 5)
        for (int x = 0; x < view.u.cols; x += 5) {
            if (!mask.at<uchar>(y, x)) continue;
            s += crbVariance(m, params(view.u.at<double>(y, x), view.v.at<double>(y, x)));
            ++n;
        }
    return std::sqrt(s / std::max(n, 1L));
}

double level(double pattern01, double offset, double gain) {
    return kAmbient + offset + kGain * gain * 255.0 * pattern01;
}

// The codec's own patterns on `view` with Gaussian noise of kSigma grey levels, decoded (h).
DecodedMaps decodeNoisy(const std::string& codec, const SyntheticView& view) {
    const CodecParams params{kW, kH, CodecDir::Horizontal};
    auto enc = CodecRegistry::instance().createEncoder(codec, params);
    auto dec = CodecRegistry::instance().createDecoder(codec, params);
    Radiometry rad;
    rad.noiseSigma = kSigma;
    return dec->decode(renderFrames(*enc, view, rad));
}

TEST(NoiseLimits, PhaseShiftModulatedReachesItsCramerRaoBound) {
    const SyntheticView view = planeView();
    const DecodedMaps maps = decodeNoisy("PhaseShiftModulated", view);
    const CoordError e = compareCoord(maps.up, view.u, maps.mask, kW / 24.0 / 4);
    // Nine carrier frames ½(1 + cos(2πu/(W/24) − 2πx/3))·½(1 + cos(2πv/(H/16) − 2πy/3)), then the
    // three cue frames; unknowns u, v, offset, gain.
    const Model m = [](const std::vector<double>& p) {
        std::vector<double> f;
        for (int x = 0; x < 3; ++x)
            for (int y = 0; y < 3; ++y)
                f.push_back(level((0.5 + 0.5 * std::cos(2 * CV_PI * p[0] / (kW / 24.0) - 2 * CV_PI * x / 3)) *
                                      (0.5 + 0.5 * std::cos(2 * CV_PI * p[1] / (kH / 16.0) - 2 * CV_PI * y / 3)),
                                  p[2], p[3]));
        for (int k = 0; k < 3; ++k)
            f.push_back(level(0.5 + 0.5 * std::cos(2 * CV_PI * p[0] / kW - 2 * CV_PI * k / 3), p[2], p[3]));
        return f;
    };
    const double bound = crbRms(m, view, maps.mask, [](double u, double v) {
        return std::vector<double>{u, v, 0.0, 1.0};
    });
    std::printf("[ noise limits ] PhaseShiftModulated: rms %.4f px, bound %.4f px, valid %.1f %%\n", e.rms,
                bound, 100 * e.completeness());
    EXPECT_EQ(e.bad, 0);
    EXPECT_GE(e.completeness(), 0.99);
    // The carrier-removal statistic alone carries a third of the information (√3 × the bound).
    EXPECT_LE(e.rms, 1.2 * bound);
    EXPECT_GE(e.rms, 0.9 * bound);  // a bound cannot be beaten: this checks the test itself
}

TEST(NoiseLimits, PhaseShiftMicroReachesItsCramerRaoBoundWithoutPeriodErrors) {
    const SyntheticView view = planeView();
    const DecodedMaps maps = decodeNoisy("PhaseShiftMicro", view);
    const double* P = PhaseShiftMicroEncoder::kPitches;
    const CoordError e = compareCoord(maps.up, view.u, maps.mask, P[0] / 4);
    auto frames = [P](const std::vector<double>& p, bool all) {
        std::vector<double> f;
        for (int k = 0; k < 3; ++k)
            f.push_back(level(0.5 + 0.5 * std::cos(2 * CV_PI * p[0] / P[0] + 2 * CV_PI * k / 3), p[1], p[2]));
        if (all)
            for (int i = 1; i < 10; ++i)
                f.push_back(level(0.5 + 0.5 * std::cos(2 * CV_PI * p[0] / P[i] - (i % 2 ? CV_PI : 0.0)), p[1], p[2]));
        return f;
    };
    const auto params3 = [](double u, double) { return std::vector<double>{u, 0.0, 1.0}; };
    const double bound = crbRms([&](const std::vector<double>& p) { return frames(p, true); }, view, maps.mask, params3);
    const double bound3 = crbRms([&](const std::vector<double>& p) { return frames(p, false); }, view, maps.mask, params3);
    std::printf("[ noise limits ] PhaseShiftMicro: rms %.4f px, bound %.4f px (three frames alone %.4f px), "
                "valid %.1f %%, period errors %ld\n",
                e.rms, bound, bound3, 100 * e.completeness(), e.bad);
    EXPECT_EQ(e.bad, 0) << "wrong period candidates";
    EXPECT_GE(e.completeness(), 0.98);
    EXPECT_LE(e.rms, 1.2 * bound);
    EXPECT_LT(e.rms, 0.7 * bound3);  // the refinement uses all twelve frames
    EXPECT_GE(e.rms, 0.9 * bound);
}

}  // namespace
}  // namespace sl::test
