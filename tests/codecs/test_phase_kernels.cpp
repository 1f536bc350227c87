// Unit tests of the shared per-pixel kernels (core/codec/phase_kernels.h).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "core/codec/avx2_math.h"
#include "core/codec/phase_kernels.h"
#include "core/util/simd_dispatch.h"

namespace sl::kernels {
namespace {

TEST(PhaseKernels, Atan2pMatchesStdAtan2OverTheCircle) {
    double worst = 0;
    for (int i = 0; i < 200000; ++i) {
        const double a = 2 * CV_PI * i / 200000.0;
        for (double r : {1e-3, 1.0, 300.0}) {
            const float y = static_cast<float>(r * std::sin(a)), x = static_cast<float>(r * std::cos(a));
            double ref = std::atan2(double(y), double(x));
            if (ref < 0) ref += 2 * CV_PI;
            double d = std::abs(atan2p(y, x) - ref);
            d = std::min(d, 2 * CV_PI - d);
            worst = std::max(worst, d);
        }
    }
    EXPECT_LT(worst, 2e-5);  // the polynomial's documented accuracy (plus float rounding)
    std::printf("[ kernels ] atan2p max error %.2e rad\n", worst);
}

#if defined(SL_HAVE_AVX2_KERNELS)
// Worst error of avx2::atan2p8 against std::atan2 over the circle at several radii and on the
// axes; `outside` counts results outside [0, 2π).
template <bool kCoarse>
__attribute__((target("avx2,fma"))) double worstAvx2Atan2(int& outside) {
    std::vector<float> ys, xs;
    for (int i = 0; i < 200000; ++i) {
        const double a = 2 * CV_PI * i / 200000.0;
        for (double r : {1e-3, 1.0, 300.0}) {
            ys.push_back(static_cast<float>(r * std::sin(a)));
            xs.push_back(static_cast<float>(r * std::cos(a)));
        }
    }
    for (float v : {1.f, -1.f, 0.f, -0.f}) {  // axes and signed zeros
        ys.push_back(v), xs.push_back(0.f);
        ys.push_back(0.f), xs.push_back(v);
        ys.push_back(-0.f), xs.push_back(v);
    }
    while (ys.size() % 8) ys.push_back(1.f), xs.push_back(1.f);
    double worst = 0;
    outside = 0;
    for (size_t i = 0; i < ys.size(); i += 8) {
        float out[8];
        _mm256_storeu_ps(out, avx2::atan2p8<kCoarse>(_mm256_loadu_ps(&ys[i]), _mm256_loadu_ps(&xs[i])));
        for (int j = 0; j < 8; ++j) {
            outside += !(out[j] >= 0.f && out[j] < kTwoPi);
            if (ys[i + j] == 0.f && xs[i + j] == 0.f) continue;  // undefined; only the range counts
            double ref = std::atan2(double(ys[i + j]), double(xs[i + j]));
            if (ref < 0) ref += 2 * CV_PI;
            double d = std::abs(out[j] - ref);
            worst = std::max(worst, std::min(d, 2 * CV_PI - d));
        }
    }
    return worst;
}

TEST(PhaseKernels, Avx2Atan2MatchesStdAtan2OverTheCircle) {
    if (simd::cpuLevel() < simd::Level::Avx2) GTEST_SKIP() << "this CPU has no AVX2";
    int outside = 0;
    const double fine = worstAvx2Atan2<false>(outside);
    EXPECT_LT(fine, 2e-5);  // as the scalar atan2p
    EXPECT_EQ(outside, 0);
    const double coarse = worstAvx2Atan2<true>(outside);
    EXPECT_LT(coarse, 5e-3);  // as pstools::atan2pCoarse
    EXPECT_EQ(outside, 0);
    std::printf("[ kernels ] avx2 atan2p8 max error %.2e rad, coarse %.2e rad\n", fine, coarse);
}
#endif

TEST(PhaseKernels, StepWeightsRecoverPhaseAmplitudeAndMeanForAnyShifts) {
    for (const auto& deltas : {std::vector<double>{0, 2 * CV_PI / 3, 4 * CV_PI / 3},
                               std::vector<double>{0, -2 * CV_PI / 3, -4 * CV_PI / 3},
                               std::vector<double>{0, 0.5 * CV_PI, CV_PI, 1.5 * CV_PI, 0.3}}) {
        const StepWeights w = StepWeights::fromShifts(deltas);
        const double A = 97.0, B = 61.0, phi = 2.1;
        float S = 0, C = 0, M = 0;
        for (int k = 0; k < w.size(); ++k) {
            const double I = A + B * std::cos(phi - deltas[k]);
            S += w.s[k] * I;
            C += w.c[k] * I;
            M += w.a[k] * I;
        }
        EXPECT_NEAR(atan2p(S, C), phi, 1e-4);
        EXPECT_NEAR(std::hypot(S, C), B, 1e-3);
        EXPECT_NEAR(M, A, 1e-3);
    }
    EXPECT_THROW(StepWeights::fromShifts({0, 1}), std::exception);
}

// Guards against the original's unwrapWithCue, which clamped instead of testing consistency.
TEST(PhaseKernels, UnwrapMasksInconsistentCoarseEstimates) {
    const float period = 57.0f;
    const float truth[4] = {100.3f, 400.9f, 1000.1f, 10.0f};
    const float coarse[4] = {103.0f, 390.0f, 1000.1f + 0.3f * period, -30.0f};
    float phase[4], out[4];
    uchar mask[4] = {255, 255, 255, 255};
    for (int i = 0; i < 4; ++i) phase[i] = kTwoPi * std::fmod(truth[i], period) / period;
    unwrapRow(phase, coarse, period, 31, 4, out, mask);
    EXPECT_NEAR(out[0], truth[0], 1e-3);
    EXPECT_EQ(mask[0], 255);
    EXPECT_NEAR(out[1], truth[1], 1e-3);  // 11 px off: within a quarter period
    EXPECT_EQ(mask[1], 255);
    EXPECT_EQ(mask[2], 0);  // 0.3 periods off: inconsistent
    EXPECT_EQ(mask[3], 0);  // period index -1: outside the screen
}

TEST(PhaseKernels, GrayCodeRoundTripsEveryValue) {
    for (uint32_t c = 0; c < 4096; ++c) EXPECT_EQ(grayDecode(grayEncode(c)), c);
}

// grayCodeRow: 11 Gray planes of every code 0..2047 on a row of 2051 pixels (the last three
// repeat codes 0..2; not a multiple of the 16-pixel step, so the scalar tail runs too). A bit is set only when the frame is strictly above the reference; the
// references include values equal to the frame and below zero. With a half range it also counts
// the planes within it of the reference.
TEST(PhaseKernels, GrayCodeRowDecodesEveryCodeAgainstItsReference) {
    constexpr int kBits = 11, kN = 2051;
    std::vector<std::vector<uchar>> planes(kBits, std::vector<uchar>(kN));
    std::vector<float> reference(kN);
    for (int c = 0; c < kN; ++c) {
        const uint32_t g = grayEncode(static_cast<uint32_t>(c % 2048));
        const int kind = c % 4;
        // reference 100.5, 100 (frames of 0-bits are exactly 100), 99.99, or −3 with 0-bits of 0
        reference[c] = kind == 0 ? 100.5f : kind == 1 ? 100.f : kind == 2 ? 99.99f : -3.f;
        const uchar zero = kind == 1 ? 100 : kind == 3 ? 0 : 10, one = kind == 3 ? 1 : 200;
        for (int p = 0; p < kBits; ++p) planes[p][c] = ((g >> (kBits - 1 - p)) & 1u) ? one : zero;
    }
    std::vector<const uchar*> rows;
    for (auto& pl : planes) rows.push_back(pl.data());
    std::vector<uint16_t> code(kN), plain(kN);
    std::vector<int16_t> unsure(kN);
    // halfRange 95.5 around 100.5 covers (5, 196]: the 0-bits (10) are unsure, the 1-bits (200)
    // not; 100.4 around 100 covers (−1, 200], both; 0 around −3 (lower bound clamped to −1)
    // covers nothing.
    std::vector<float> amp(kN);  // the half range is amp / 2
    for (int c = 0; c < kN; ++c) amp[c] = c % 4 == 0 ? 191.f : c % 4 == 1 ? 200.8f : c % 4 == 2 ? 10.f : 0.f;
    grayCodeRow(rows.data(), kBits, reference.data(), nullptr, 0.f, kN, plain.data(), nullptr);
    grayCodeRow(rows.data(), kBits, reference.data(), amp.data(), 0.5f, kN, code.data(), unsure.data());
    for (int c = 0; c < kN; ++c) {
        // kind 2: 0-bits of 10 lie below 99.99, kind 3: 0-bits of 0 lie above −3 (every bit set)
        const int kind = c % 4;
        const uint32_t expect = kind == 3 ? grayDecode((1u << kBits) - 1) : static_cast<uint32_t>(c % 2048);
        ASSERT_EQ(code[c], expect) << "code " << c;
        ASSERT_EQ(plain[c], expect) << "code " << c;
        const int ones = __builtin_popcount(grayEncode(static_cast<uint32_t>(c % 2048)));
        // kind 2: (94, 104] holds neither 10 nor 200.
        const int want = kind == 0 ? kBits - ones : kind == 1 ? kBits : 0;
        ASSERT_EQ(-unsure[c], want) << "unsure count of code " << c << " (kind " << kind << ")";
    }
}

TEST(PhaseKernels, PhaseVectorFollowsTheSpec) {
    const cv::Mat r = phaseRowPattern(1824, 2 * CV_PI / 3, 1824 / 16.0);
    ASSERT_EQ(r.size(), cv::Size(1824, 1));
    for (int i : {0, 17, 500, 1823}) {
        const double v = 255 * 0.5 * (1 + std::cos(2 * CV_PI * i / 114.0 - 2 * CV_PI / 3));
        EXPECT_NEAR(r.at<uchar>(0, i), std::floor(v), 1.0);
        EXPECT_LE(r.at<uchar>(0, i), v + 1e-3);  // truncation, never rounding up
    }
}

// The chain-consistency γ estimate on synthetic samples: a three-level chain (1, 6 and 32
// periods, the two 3-step cues bent by v^γ, the 8-step fine phase not) over a uniformly spread
// coordinate with 0.01 rad of phase noise. It must find γ to 0.02, return exactly 1 for a
// linear projector, and refuse samples that cannot show a bend (all pixels at one coordinate,
// or too few pixels) instead of fitting one.
TEST(PhaseKernels, ChainConsistencyMeasuresProjectorGamma) {
    const std::vector<double> period{1.0, 1.0 / 6, 1.0 / 32};
    const std::vector<bool> bent{true, true, false};
    auto sample = [&](double gamma, int n, bool constant) {
        ChainSample s(3);
        unsigned state = 12345;
        auto noise = [&] {  // uniform in ±0.017 rad: σ ≈ 0.01 rad
            state = state * 1664525u + 1013904223u;
            return 0.035 * (double(state >> 8) / double(1u << 24) - 0.5);
        };
        for (int i = 0; i < n; ++i) {
            const double u = constant ? 0.3137 : (i + 0.5) / n;  // axis fraction
            for (int g = 0; g < 3; ++g) {
                double theta = 2 * CV_PI * std::fmod(u / period[g], 1.0), measured = theta, depth;
                if (bent[g]) threeStepThroughGamma(theta, gamma, measured, depth);
                measured = std::fmod(measured + noise() + 4 * CV_PI, 2 * CV_PI);
                s[g].push_back(static_cast<float>(measured));
            }
        }
        return s;
    };
    EXPECT_EQ(gammaFromChainConsistency(sample(1.0, 3000, false), period, bent), 1.0);
    for (double gamma : {1.3, 1.8, 2.2, 2.7})
        EXPECT_NEAR(gammaFromChainConsistency(sample(gamma, 3000, false), period, bent), gamma, 0.02)
            << "gamma " << gamma;
    // A bend of 2.2 that no sample can show: constant frames, and a sample of 150 pixels.
    EXPECT_EQ(gammaFromChainConsistency(sample(2.2, 3000, true), period, bent), 1.0);
    EXPECT_EQ(gammaFromChainConsistency(sample(2.2, 150, false), period, bent), 1.0);
}

// The wrap guard of one-period codes on a synthetic sequence: every row sees the whole axis
// (L = 1000 px) as a ramp, with an amplitude B that varies from 8 to 200 across the rows and a
// coordinate noise of K/B px (K = 300, i.e. 1.5 px at B = 200 and 37.5 px at B = 8), taken
// modulo L like a decoded phase. The guard must measure K from the data, mask every pixel that
// noise carried across the wrap, and keep the pixels farther than 4σ_c + 3σ_c from it.
TEST(PhaseKernels, WrapGuardMeasuresTheNoiseAndMasksAcrossTheWrap) {
    const int w = 1000, h = 400;
    const float L = 1000.f, K = 300.f;
    cv::Mat coord(h, w, CV_32F), truth(h, w, CV_32F), B(h, w, CV_32F), amp(h, w, CV_8U),
        mask(h, w, CV_8U, cv::Scalar(255));
    cv::RNG rng(11);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            // B on whole grey levels, as the 8-bit amplitude map holds it.
            const float b = std::round(8.f + 192.f * y / (h - 1)), t = x + 0.5f;
            amp.at<uchar>(y, x) = static_cast<uchar>(b);
            float c = t + static_cast<float>(rng.gaussian(K / b));
            c -= L * std::floor(c / L);
            coord.at<float>(y, x) = c, truth.at<float>(y, x) = t, B.at<float>(y, x) = b;
        }
    const double k = measureWrapNoise(h, w, L, [&](int y, float* c, uchar* m, uchar* a) {
        std::copy_n(coord.ptr<float>(y), w, c);
        std::copy_n(mask.ptr<uchar>(y), w, m);
        std::copy_n(amp.ptr<uchar>(y), w, a);
    });
    for (int y = 0; y < h; ++y) maskWrapRow(coord.ptr<float>(y), amp.ptr<uchar>(y), L, k, w, mask.ptr<uchar>(y));
    EXPECT_NEAR(k, K, 0.1 * K);
    long flipped = 0, flippedKept = 0, far = 0, farMasked = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float t = truth.at<float>(y, x), c = coord.at<float>(y, x), sigma = K / B.at<float>(y, x);
            const bool kept = mask.at<uchar>(y, x) != 0;
            if (std::fabs(c - t) > L / 2) flipped += 1, flippedKept += kept;
            if (std::min(t, L - t) > 7 * sigma && std::min(t, L - t) < L / 4) far += 1, farMasked += !kept;
        }
    std::printf("[ wrap guard ] K %.1f (true %.1f), %ld pixels across the wrap, %ld kept; %ld of %ld far ones masked\n",
                k, double(K), flipped, flippedKept, farMasked, far);
    EXPECT_GT(flipped, 1000);
    EXPECT_EQ(flippedKept, 0);
    EXPECT_LT(farMasked, far / 1000 + 1);
}

}  // namespace
}  // namespace sl::kernels
