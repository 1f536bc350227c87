// Every kernel is built for several instruction sets (util/simd_dispatch.h); whichever the CPU
// picks, the decoded maps must be the same. Each codec decodes the same noisy frames at every
// level this CPU supports and the results are compared with the baseline build's.
#include <cmath>
#include <cstdio>
#include <tuple>

#include <gtest/gtest.h>

#include "codec_test_util.h"
#include "core/codec/codec.h"
#include "core/codec/phase_kernels.h"
#include "core/triangulation/triangulator.h"
#include "core/util/simd_dispatch.h"

namespace sl::test {
namespace {

// Restores the start-up level when a test ends.
struct LevelGuard {
    simd::Level saved = simd::maxLevel();
    ~LevelGuard() { simd::setMaxLevel(saved); }
};

std::vector<simd::Level> levels() {
    std::vector<simd::Level> l{simd::Level::Baseline};
    if (simd::cpuLevel() >= simd::Level::Avx2) l.push_back(simd::Level::Avx2);
    if (simd::cpuLevel() >= simd::Level::Avx512) l.push_back(simd::Level::Avx512);
    return l;
}

TEST(SimdLevels, SetMaxLevelIsClampedToTheCpu) {
    LevelGuard g;
    simd::setMaxLevel(simd::Level::Avx512);
    EXPECT_EQ(simd::maxLevel(), simd::cpuLevel());
    simd::setMaxLevel(simd::Level::Baseline);
    EXPECT_EQ(simd::maxLevel(), simd::Level::Baseline);
    std::printf("[ simd ] this CPU: %s\n", simd::levelName(simd::cpuLevel()));
}

// The fused group kernel against a double-precision reference, for the specialised sizes and
// for the generic path, at every level.
TEST(SimdLevels, FusedPhaseGroupMatchesTheReferenceAtEveryLevel) {
    LevelGuard g;
    const int n = 1001;  // not a multiple of any vector width: the loop tails run too
    for (int N : {3, 4, 5, 6, 7, 8, 9, 12, 16}) {
        const kernels::StepWeights w = kernels::StepWeights::uniform(N);
        std::vector<std::vector<uchar>> f(N, std::vector<uchar>(n));
        std::vector<double> truePhase(n);
        for (int i = 0; i < n; ++i) {
            truePhase[i] = 2 * CV_PI * i / n;
            for (int k = 0; k < N; ++k) {
                const double v = 120 + 100 * std::cos(truePhase[i] - 2 * CV_PI * k / N) + (i % 7 == 0 ? 34 : 0);
                f[k][i] = static_cast<uchar>(std::min(255.0, std::lround(v) * 1.0));
            }
        }
        std::vector<const uchar*> rows(N);
        for (int k = 0; k < N; ++k) rows[k] = f[k].data();
        // With and without the mean: the AVX2 build has its own kernels for each (4-step groups
        // in quadrature take a shorter one without the mean).
        for (simd::Level level : levels())
          for (bool withMean : {true, false}) {
            simd::setMaxLevel(level);
            std::vector<float> phase(n), amp(n), mean(n);
            std::vector<uchar> mx(n, 0);
            kernels::phaseGroupRow(rows.data(), w, n, phase.data(), amp.data(), withMean ? mean.data() : nullptr,
                                   mx.data());
            double worstPhase = 0, worstAmp = 0, worstMean = 0;
            int badMax = 0;
            for (int i = 0; i < n; ++i) {
                double S = 0, C = 0, M = 0;
                int peak = 0;
                for (int k = 0; k < N; ++k) {
                    const double d = 2 * CV_PI * k / N;
                    S += f[k][i] * std::sin(d) * 2.0 / N;
                    C += f[k][i] * std::cos(d) * 2.0 / N;
                    M += f[k][i] / double(N);
                    peak = std::max<int>(peak, f[k][i]);
                }
                double ref = std::atan2(S, C);
                if (ref < 0) ref += 2 * CV_PI;
                double dp = std::abs(phase[i] - ref);
                worstPhase = std::max(worstPhase, std::min(dp, 2 * CV_PI - dp));
                worstAmp = std::max(worstAmp, std::abs(amp[i] - std::hypot(S, C)));
                if (withMean) worstMean = std::max(worstMean, std::abs(mean[i] - M));
                badMax += mx[i] != peak;
            }
            EXPECT_LT(worstPhase, 3e-5) << N << " steps, " << simd::levelName(level);
            EXPECT_LT(worstAmp, 1e-3) << N << " steps, " << simd::levelName(level);
            EXPECT_LT(worstMean, 1e-3) << N << " steps, " << simd::levelName(level);
            EXPECT_EQ(badMax, 0) << N << " steps, " << simd::levelName(level);
        }
    }
}

// The atan2's edges through the group kernels: sums exactly zero (S = 0 with C of either sign,
// C = 0 with S of either sign, both zero on a flat pixel), in every group variant the vector
// builds take (3 steps, the 4-step quadrature form, 8-step opposed pairs, the coarse cue), with
// shifts of both senses: negative shifts negate the sin weights, so S = 0 arrives as −0, which
// the kernels' atan2 turns into 2π unless it keeps its range. The phase must lie in [0, 2π) at
// every level and be the quadrant angle: 0 (or the largest float below 2π, the same angle),
// π/2, π, 3π/2.
TEST(SimdLevels, PhaseGroupKeepsTheQuadrantAnglesAndItsRangeAtEveryLevel) {
    LevelGuard g;
    for (int sign : {1, -1})
    for (int N : {3, 4, 8}) {
        const kernels::StepWeights w = kernels::StepWeights::uniform(N, 0.0, sign);
        // Pixel i shows the phase (i % 5)·π/2 (the fifth: a flat pixel); 200 pixels, so every
        // vector loop and its tail see each case.
        const int n = 203;
        std::vector<std::vector<uchar>> f(N, std::vector<uchar>(n));
        for (int i = 0; i < n; ++i)
            for (int k = 0; k < N; ++k) {
                const int q = i % 5;
                const double v = q == 4 ? 128 : 128 + 100 * std::cos(q * CV_PI / 2 - sign * 2 * CV_PI * k / N);
                f[k][i] = static_cast<uchar>(std::lround(v));
            }
        std::vector<const uchar*> rows(N);
        for (int k = 0; k < N; ++k) rows[k] = f[k].data();
        for (simd::Level level : levels()) {
            simd::setMaxLevel(level);
            std::vector<float> fine(n), cue(n), amp(n);
            kernels::phaseGroupRow(rows.data(), w, n, fine.data(), amp.data(), nullptr, nullptr);
            kernels::cuePhaseGroupRow(rows.data(), w, n, cue.data(), nullptr);
            for (int i = 0; i < n; ++i) {
                const int q = i % 5;
                for (const auto& [name, phase, tol] : {std::tuple{"fine", fine[i], 1e-5f}, std::tuple{"cue", cue[i], 5e-3f}}) {
                    EXPECT_TRUE(phase >= 0.f && phase < kernels::kTwoPi)
                        << name << ", " << N << " steps, sign " << sign << ", " << simd::levelName(level) << ", pixel "
                        << i << ": " << phase;
                    if (q == 4) continue;  // flat: any angle in range
                    float d = std::abs(phase - static_cast<float>(q * CV_PI / 2));
                    d = std::min(d, kernels::kTwoPi - d);
                    // The frames are rounded to bytes, so 3 steps do not cancel exactly.
                    EXPECT_LT(d, N == 3 ? 0.01f : tol)
                        << name << ", " << N << " steps, sign " << sign << ", " << simd::levelName(level) << ", pixel " << i;
                }
            }
        }
    }
}

// The cue variant: the same frames, the phase within its documented 5e-3 rad at every level
// (the AVX2 build takes the coarse atan2), the same saturation record, and its optional squared
// amplitude equal to the square of phaseGroupRow's B (relative 1e-5), with or without it.
TEST(SimdLevels, CuePhaseGroupIsWithinItsBoundAtEveryLevel) {
    LevelGuard g;
    const int n = 1001;
    for (int N : {3, 4, 8, 9}) {
        const kernels::StepWeights w = kernels::StepWeights::uniform(N);
        std::vector<std::vector<uchar>> f(N, std::vector<uchar>(n));
        for (int i = 0; i < n; ++i)
            for (int k = 0; k < N; ++k)
                f[k][i] = static_cast<uchar>(std::lround(120 + 90 * std::cos(2 * CV_PI * (i / double(n) - k / double(N)))));
        std::vector<const uchar*> rows(N);
        for (int k = 0; k < N; ++k) rows[k] = f[k].data();
        for (simd::Level level : levels()) {
            simd::setMaxLevel(level);
            std::vector<float> fine(n), amp(n), cue(n), cue2(n), ampSq(n, -1.f);
            std::vector<uchar> mxFine(n, 0), mxCue(n, 0), mxCue2(n, 0);
            kernels::phaseGroupRow(rows.data(), w, n, fine.data(), amp.data(), nullptr, mxFine.data());
            kernels::cuePhaseGroupRow(rows.data(), w, n, cue.data(), mxCue.data());
            kernels::cuePhaseGroupRow(rows.data(), w, n, cue2.data(), mxCue2.data(), ampSq.data());
            double worst = 0, worstAmpSq = 0;
            for (int i = 0; i < n; ++i) {
                const double d = std::abs(double(cue[i]) - fine[i]);
                worst = std::max(worst, std::min(d, 2 * CV_PI - d));
                EXPECT_TRUE(cue[i] >= 0.f && cue[i] < kernels::kTwoPi) << i;
                const double b2 = double(amp[i]) * amp[i];
                worstAmpSq = std::max(worstAmpSq, std::abs(ampSq[i] - b2) / b2);
            }
            EXPECT_LT(worst, 5e-3) << N << " steps, " << simd::levelName(level);
            EXPECT_LT(worstAmpSq, 1e-5) << N << " steps, " << simd::levelName(level);
            EXPECT_EQ(cue2, cue) << N << " steps, " << simd::levelName(level);
            EXPECT_EQ(mxCue, mxFine) << N << " steps, " << simd::levelName(level);
            EXPECT_EQ(mxCue2, mxFine) << N << " steps, " << simd::levelName(level);
        }
    }
}

// The wrap guard's row at every level against its rule: masked where min(c, L − c) is below
// both L/4 and 4K/amp, on a row long enough for the vector loop (blocks of 16) and its tail, with
// coordinates over the whole axis and amplitudes from 0 to 255.
TEST(SimdLevels, WrapGuardRowFollowsItsRuleAtEveryLevel) {
    LevelGuard g;
    const int n = 1013;
    const float L = 1280.f;
    const double K = 300.0;
    cv::RNG rng(5);
    std::vector<float> c(n);
    std::vector<uchar> amp(n), in(n);
    for (int i = 0; i < n; ++i) {
        // Runs of 40 pixels near one wrap side or the middle, so some blocks are skipped whole.
        const int zone = (i / 40) % 3;
        c[i] = zone == 0 ? rng.uniform(0.f, 60.f) : zone == 1 ? rng.uniform(L - 60.f, L) : rng.uniform(0.f, L);
        amp[i] = static_cast<uchar>(rng.uniform(0, 256));
        in[i] = rng.uniform(0, 4) ? 255 : 0;
    }
    for (simd::Level level : levels()) {
        simd::setMaxLevel(level);
        std::vector<uchar> m = in;
        kernels::maskWrapRow(c.data(), amp.data(), L, K, n, m.data());
        long wrong = 0, masked = 0;
        for (int i = 0; i < n; ++i) {
            const float d = std::min(c[i], L - c[i]);
            const bool ambiguous = d < 0.25f * L && d * amp[i] < float(4 * K);
            wrong += m[i] != (ambiguous ? 0 : in[i]);
            masked += in[i] && !m[i];
        }
        EXPECT_EQ(wrong, 0) << simd::levelName(level);
        EXPECT_GT(masked, 50) << simd::levelName(level);
    }
}

// The unwrapping rows at every level against a scalar reference of their rule, on a row long
// enough for the vector loops and their tails, with coarse estimates on both sides of the
// quarter-period test and period indices below 0, at 0, at maxK and above it.
TEST(SimdLevels, UnwrappingRowsFollowTheirRuleAtEveryLevel) {
    LevelGuard g;
    const int n = 1003, maxK = 31;
    const float period = 57.0f;
    std::vector<float> phase(n), coarse(n), amp(n);
    std::vector<uchar> maxSample(n);
    for (int i = 0; i < n; ++i) {
        const float truth = -80.0f + 1900.0f * i / n;  // k from −2 to 33
        const float wrapped = truth - period * std::floor(truth / period);
        phase[i] = kernels::kTwoPi * wrapped / period;
        // Offsets of the coarse estimate from 0 to 0.4 periods, both signs.
        coarse[i] = truth + period * 0.4f * std::sin(0.37f * i);
        amp[i] = static_cast<float>(i % 40);
        maxSample[i] = static_cast<uchar>(i % 17 == 0 ? 255 : 200);
    }
    for (simd::Level level : levels()) {
        simd::setMaxLevel(level);
        std::vector<float> out(n), coord(n);
        std::vector<uchar> mask(n, 255), mask2(n, 255), shading(n);
        for (int i = 0; i < n; i += 7) mask[i] = mask2[i] = 0;  // cleared pixels stay cleared
        kernels::unwrapRow(phase.data(), coarse.data(), period, maxK, n, out.data(), mask.data());
        kernels::unwrapFinishRow(phase.data(), coarse.data(), period, maxK, amp.data(), 10.0f, 2.0f,
                                 maxSample.data(), 1824.0f, n, coord.data(), mask2.data(), shading.data());
        int wrong = 0;
        for (int i = 0; i < n; ++i) {
            const double f = phase[i] / (2 * CV_PI), kr = coarse[i] / period - f, k = std::floor(kr + 0.5);
            const double d = kr - k;
            if (std::abs(std::abs(d) - 0.25) < 1e-4) continue;  // on the test's edge: either way
            const bool ok = std::abs(d) < 0.25 && k >= 0 && k <= maxK && i % 7 != 0;
            const double c = (f + k) * period;
            wrong += (mask[i] != 0) != ok;
            if (ok) wrong += std::abs(out[i] - c) > 1e-3;
            const bool ok2 = ok && amp[i] > 10.0f && maxSample[i] < 255 && c < 1824.0 - 0.5;
            wrong += (mask2[i] != 0) != ok2;
            if (ok) wrong += std::abs(coord[i] - c) > 1e-3;
            wrong += shading[i] != std::min(255, static_cast<int>(2.0f * amp[i] + 0.5f));
        }
        EXPECT_EQ(wrong, 0) << simd::levelName(level);
    }
}

// Whole decoders: same frames, every level. Coordinates agree to 1e-3 projector px (FMA
// contraction changes the last bits of the sums), masks on all but a few threshold-edge
// pixels. Also through a projector gamma of 2.2, which sends the codecs that measure it down
// their corrected paths (γ tables, linearisation).
TEST(SimdLevels, EveryCodecDecodesTheSameAtEveryLevel) {
    if (levels().size() < 2) GTEST_SKIP() << "this CPU runs the baseline build only";
    LevelGuard g;
    const SyntheticView view = planeView(320, 240);
    for (double gamma : {1.0, 2.2})
    for (const std::string& name : CodecRegistry::instance().names()) {
        Radiometry rad;
        rad.noiseSigma = 1.5;
        rad.gamma = gamma;
        const CodecParams params{912, 570, CodecDir::Horizontal};
        if (!CodecRegistry::instance().find(name)->supports(CodecDir::Horizontal)) continue;
        auto enc = CodecRegistry::instance().createEncoder(name, params);
        auto dec = CodecRegistry::instance().createDecoder(name, params);
        const FrameSequence frames = renderFrames(*enc, view, rad);
        simd::setMaxLevel(simd::Level::Baseline);
        const DecodedMaps ref = dec->decode(frames);
        for (simd::Level level : levels()) {
            if (level == simd::Level::Baseline) continue;
            simd::setMaxLevel(level);
            const DecodedMaps got = dec->decode(frames);
            cv::Mat both = ref.mask & got.mask, differ;
            cv::bitwise_xor(ref.mask, got.mask, differ);
            const double total = double(view.u.total());
            const std::string what = name + ", gamma " + std::to_string(gamma) + ", " + simd::levelName(level);
            EXPECT_LE(cv::countNonZero(differ) / total, 1e-3) << what;
            cv::Mat d = cv::abs(ref.up - got.up);
            double worst = 0;
            cv::minMaxLoc(d, nullptr, &worst, nullptr, nullptr, both);
            EXPECT_LT(worst, 1e-3) << what << ": up differs by " << worst << " px";
        }
    }
}

// The triangulator's row kernels (including the AVX-512 path that streams the points): the same
// cloud at every level. Odd width, so rows start at every alignment and loops have tails.
// Without camera distortion the AVX2 kernel interpolates its rays between knots; with strong
// distortion it must fall back to the exact rays. Both must match the baseline build.
class SimdTriangulation : public ::testing::TestWithParam<double> {};

TEST_P(SimdTriangulation, TriangulationIsTheSameAtEveryLevel) {
    if (levels().size() < 2) GTEST_SKIP() << "this CPU runs the baseline build only";
    LevelGuard g;
    CalibrationData cal;
    cal.kc = {GetParam(), 0.4 * GetParam() * GetParam(), 0, 0, 0};
    cal.Kc = {1000, 0, 500, 0, 1000, 40, 0, 0, 1};
    cal.Kp = {1200, 0, 456, 0, 1200, 285, 0, 0, 1};
    cal.Rp = cv::Matx33d::eye();
    cal.Tp = {-150, 0, 0};
    cal.frameWidth = 1001;
    cal.frameHeight = 81;
    cal.screenResX = 912;
    cal.screenResY = 570;
    const Triangulator tri(cal);
    DecodedMaps maps;
    maps.up.create(cal.frameHeight, cal.frameWidth, CV_32F);
    maps.mask.create(cal.frameHeight, cal.frameWidth, CV_8U);
    for (int y = 0; y < maps.up.rows; ++y)
        for (int x = 0; x < maps.up.cols; ++x) {
            // A plane at about 500 mm: projector column of the point seen by pixel x.
            maps.up.at<float>(y, x) = static_cast<float>(456 + 1200 * ((x - 500) / 1000.0 * 500 - 150) / 500 +
                                                         0.3 * std::sin(0.05 * x + 0.1 * y));
            maps.mask.at<uchar>(y, x) = (x * 7 + y * 3) % 11 == 0 ? 0 : 255;
        }
    simd::setMaxLevel(simd::Level::Baseline);
    const PointCloud ref = tri.triangulate(maps);
    ASSERT_GT(ref.countValid(), maps.up.total() / 2);
    for (simd::Level level : levels()) {
        if (level == simd::Level::Baseline) continue;
        simd::setMaxLevel(level);
        const PointCloud got = tri.triangulate(maps);
        long differentValidity = 0;
        double worst = 0;
        for (int y = 0; y < maps.up.rows; ++y)
            for (int x = 0; x < maps.up.cols; ++x) {
                const cv::Vec3f a = ref.xyz.at<cv::Vec3f>(y, x), b = got.xyz.at<cv::Vec3f>(y, x);
                if (std::isfinite(a[2]) != std::isfinite(b[2])) {
                    ++differentValidity;
                    continue;
                }
                if (std::isfinite(a[2])) worst = std::max(worst, cv::norm(a - b));
            }
        EXPECT_EQ(differentValidity, 0) << simd::levelName(level);
        EXPECT_LT(worst, 1e-3) << simd::levelName(level) << ": points differ by " << worst << " mm";
    }
}
INSTANTIATE_TEST_SUITE_P(CameraDistortion, SimdTriangulation, ::testing::Values(0.0, -0.35));

}  // namespace
}  // namespace sl::test
