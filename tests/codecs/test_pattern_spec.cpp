// Every pattern of every codec of spec §1 against the spec's own formulas, pixel by pixel at the
// LightCrafter's 1824 x 1140 screen: real captures made with the original's patterns must decode
// with these codecs, so the projected images have to be the same. The references below are
// written from spec §1.2-§1.16 in double precision and share no code with the encoders; the
// original computes in single precision, which may move a value by one grey level where the
// exact value lies next to an integer, so a difference of 1 is allowed on a small share of the
// pixels and any larger difference fails.
#include <cmath>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "core/codec/codec.h"

namespace sl {
namespace {

constexpr int W = 1824, H = 1140;
const double kPi = 3.14159265358979323846;

using Ref = std::function<double(int r, int c)>;  // the pattern's exact value before 8-bit conversion

double trunc8(double v) { return std::floor(std::min(255.0, std::max(0.0, v))); }
double round8(double v) { return std::floor(std::min(255.0, std::max(0.0, v)) + 0.5); }

// pstools::phaseVector(L, φ0, p) along the columns (spec §1.2).
Ref phaseVectorH(double phi0, double p) {
    return [=](int, int c) { return trunc8(255.0 * 0.5 * (1.0 + std::cos(2 * kPi * c / p - phi0))); };
}
// The same along the rows (vertical patterns).
Ref phaseVectorV(double phi0, double p) {
    return [=](int r, int) { return trunc8(255.0 * 0.5 * (1.0 + std::cos(2 * kPi * r / p - phi0))); };
}
Ref flat(double v) {
    return [=](int, int) { return v; };
}

// Compares the full-screen pattern k with the reference: no pixel off by more than one grey
// level, and at most 0.5 % off by one.
void expectPattern(const Encoder& enc, int k, const Ref& ref, const std::string& what) {
    const cv::Mat p = enc.fullPattern(k);
    ASSERT_EQ(p.type(), CV_8UC1) << what;
    ASSERT_EQ(p.size(), cv::Size(W, H)) << what;
    long off1 = 0, worse = 0;
    int firstR = -1, firstC = -1, firstGot = 0;
    double firstWant = 0;
    for (int r = 0; r < H; ++r)
        for (int c = 0; c < W; ++c) {
            const double want = ref(r, c);
            const int got = p.at<uchar>(r, c);
            const double d = std::abs(got - want);
            if (d > 1.0) {
                if (worse++ == 0) firstR = r, firstC = c, firstGot = got, firstWant = want;
            } else if (d > 0.0) {
                ++off1;
            }
        }
    EXPECT_EQ(worse, 0) << what << ": first at (row " << firstR << ", col " << firstC << ") got " << firstGot
                        << ", spec " << firstWant;
    EXPECT_LE(off1, long(W) * H / 200) << what << ": " << off1 << " pixels one grey level off";
}

std::unique_ptr<Encoder> encoder(const char* name, CodecDir dir, int expectedCount) {
    auto enc = CodecRegistry::instance().createEncoder(name, {W, H, dir});
    EXPECT_EQ(enc->numPatterns(), expectedCount) << name << " " << toString(dir);
    return enc;
}

TEST(PatternSpec, PhaseShift3RoundsOnePeriodFullScreen) {  // §1.5
    auto enc = encoder("PhaseShift3", CodecDir::Horizontal, 3);
    for (int k = 0; k < 3; ++k)
        expectPattern(*enc, k, [k](int, int c) {
            return round8(255.0 * 0.5 * (1.0 + std::cos(2 * kPi * c / W - 2 * kPi * k / 3)));
        }, "PhaseShift3 k=" + std::to_string(k));
}

TEST(PatternSpec, PhaseShift4IsFourQuarterShiftsOfOnePeriod) {  // §1.6
    auto enc = encoder("PhaseShift4", CodecDir::Horizontal, 4);
    for (int k = 0; k < 4; ++k)
        expectPattern(*enc, k, phaseVectorH(k * kPi / 2, W), "PhaseShift4 k=" + std::to_string(k));
}

TEST(PatternSpec, PhaseShift3UnwrapHasFourPeriods) {  // §1.7
    auto enc = encoder("PhaseShift3Unwrap", CodecDir::Horizontal, 3);
    for (int k = 0; k < 3; ++k)
        expectPattern(*enc, k, phaseVectorH(2 * kPi * k / 3, W / 4.0), "PhaseShift3Unwrap k=" + std::to_string(k));
}

TEST(PatternSpec, PhaseShift3FastWrapTruncatesOnePeriod) {  // §1.8
    auto enc = encoder("PhaseShift3FastWrap", CodecDir::Horizontal, 3);
    for (int k = 0; k < 3; ++k)
        expectPattern(*enc, k, phaseVectorH(2 * kPi * k / 3, W), "PhaseShift3FastWrap k=" + std::to_string(k));
}

TEST(PatternSpec, PhaseShiftNStepIsNineFineThenThreeCuePerDirection) {  // §1.10
    auto enc = encoder("PhaseShiftNStep", CodecDir::Both, 24);
    encoder("PhaseShiftNStep", CodecDir::Horizontal, 12);  // checks the count per direction
    encoder("PhaseShiftNStep", CodecDir::Vertical, 12);
    for (int k = 0; k < 9; ++k) {
        expectPattern(*enc, k, phaseVectorH(2 * kPi * k / 9, W / 24.0), "NStep H fine k=" + std::to_string(k));
        expectPattern(*enc, 12 + k, phaseVectorV(2 * kPi * k / 9, H / 24.0), "NStep V fine k=" + std::to_string(k));
    }
    for (int k = 0; k < 3; ++k) {
        expectPattern(*enc, 9 + k, phaseVectorH(2 * kPi * k / 3, W), "NStep H cue k=" + std::to_string(k));
        expectPattern(*enc, 21 + k, phaseVectorV(2 * kPi * k / 3, H), "NStep V cue k=" + std::to_string(k));
    }
}

TEST(PatternSpec, PhaseShiftDescatterIsThreeTwoDimensionalFineThenThreeCue) {  // §1.11
    auto enc = encoder("PhaseShiftDescatter", CodecDir::Horizontal, 6);
    for (int k = 0; k < 3; ++k) {
        const double phk = 2 * kPi * k / 3, p = W / 16.0;
        expectPattern(*enc, k, [=](int r, int c) {
            return trunc8(255.0 * (0.5 + 0.5 * std::cos(2 * kPi * c / p - phk) * std::cos(2 * kPi * r / 200.0 - phk)));
        }, "Descatter fine k=" + std::to_string(k));
        expectPattern(*enc, 3 + k, phaseVectorH(phk, W), "Descatter cue k=" + std::to_string(k));
    }
}

TEST(PatternSpec, PhaseShiftModulatedIsNineProductsThenThreeCue) {  // §1.12
    auto enc = encoder("PhaseShiftModulated", CodecDir::Horizontal, 12);
    for (int x = 0; x < 3; ++x)
        for (int y = 0; y < 3; ++y)
            expectPattern(*enc, 3 * x + y, [=](int r, int c) {
                const double lx = 0.5 + 0.5 * std::cos(2 * kPi * c / (W / 24.0) - 2 * kPi * x / 3);
                const double my = 0.5 + 0.5 * std::cos(2 * kPi * r / (H / 16.0) - 2 * kPi * y / 3);
                return round8(255.0 * lx * my);  // sat8 rounds
            }, "Modulated x=" + std::to_string(x) + " y=" + std::to_string(y));
    for (int k = 0; k < 3; ++k)
        expectPattern(*enc, 9 + k, phaseVectorH(2 * kPi * k / 3, W), "Modulated cue k=" + std::to_string(k));
}

TEST(PatternSpec, PhaseShiftMicroIsThreeMainThenNineSingleFrames) {  // §1.13
    const double p[10] = {75.02, 70.00, 71.32, 72.47, 73.72, 76.23, 77.35, 78.40, 79.22, 80.00};
    auto enc = encoder("PhaseShiftMicro", CodecDir::Horizontal, 12);
    for (int k = 0; k < 3; ++k)
        expectPattern(*enc, k, phaseVectorH(-2 * kPi * k / 3, p[0]), "Micro main k=" + std::to_string(k));
    for (int i = 1; i <= 9; ++i)
        expectPattern(*enc, 2 + i, phaseVectorH(i % 2 ? kPi : 0.0, p[i]), "Micro single i=" + std::to_string(i));
}

TEST(PatternSpec, PhaseShift2p1IsTwoQuadratureSinusoidsAndFlat128) {  // §1.15
    auto enc = encoder("PhaseShift2p1", CodecDir::Horizontal, 3);
    expectPattern(*enc, 0, phaseVectorH(0, W), "2p1 frame 0");
    expectPattern(*enc, 1, phaseVectorH(kPi / 2, W), "2p1 frame 1");
    expectPattern(*enc, 2, flat(128), "2p1 flat");
}

TEST(PatternSpec, FastRatioIsFlat128Flat255AndRamp) {  // §1.16
    auto enc = encoder("FastRatio", CodecDir::Horizontal, 3);
    expectPattern(*enc, 0, flat(128), "FastRatio flat 128");
    expectPattern(*enc, 1, flat(255), "FastRatio flat 255");
    expectPattern(*enc, 2, [](int, int c) { return trunc8(c * 255.0 / (W - 1)); }, "FastRatio ramp");
}

TEST(PatternSpec, PhaseShift2x3AndGrayCodeFullScreens) {  // §1.9, §1.14 (both directions)
    auto ps = encoder("PhaseShift2x3", CodecDir::Both, 12);
    for (int k = 0; k < 3; ++k) {
        expectPattern(*ps, k, phaseVectorH(2 * kPi * k / 3, W / 16.0), "2x3 H fine");
        expectPattern(*ps, 3 + k, phaseVectorH(2 * kPi * k / 3, W), "2x3 H cue");
        expectPattern(*ps, 6 + k, phaseVectorV(2 * kPi * k / 3, H / 16.0), "2x3 V fine");
        expectPattern(*ps, 9 + k, phaseVectorV(2 * kPi * k / 3, H), "2x3 V cue");
    }
    auto gc = encoder("GrayCode", CodecDir::Both, 18);
    expectPattern(*gc, 0, flat(255), "GrayCode on");
    expectPattern(*gc, 1, flat(0), "GrayCode off");
    auto gray = [](int v) { return v ^ (v >> 1); };
    for (int p = 0; p < 10; ++p)
        expectPattern(*gc, 2 + p, [=](int, int c) { return (gray(c) >> (10 - p)) & 1 ? 255.0 : 0.0; },
                      "GrayCode H plane " + std::to_string(p));
    for (int p = 0; p < 6; ++p)
        expectPattern(*gc, 12 + p, [=](int r, int) { return (gray(r) >> (10 - p)) & 1 ? 255.0 : 0.0; },
                      "GrayCode V plane " + std::to_string(p));
}

}  // namespace
}  // namespace sl
