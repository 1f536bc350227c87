// Round trips of the core codecs through an ideal camera, pattern definitions against the
// spec, and the fixes of the original's decoder defects.
#include <cmath>

#include <gtest/gtest.h>

#include "core/codec/codec.h"
#include "core/codec/gray_code.h"
#include "core/codec/phase_tools.h"
#include "core/error.h"
#include "support/codec_harness.h"

namespace sl {
namespace {

const cv::Size kScreen(1824, 1140);
const cv::Size kCamera(480, 360);

TEST(CodecRegistry, ListsCoreCodecsAndHidesCalibration) {
    const auto names = CodecRegistry::instance().names();
    for (const char* n : {"GrayCode", "PhaseShift2x3", "PhaseShift3"})
        EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
    EXPECT_EQ(std::find(names.begin(), names.end(), "Calibration"), names.end());
    const auto all = CodecRegistry::instance().names(true);
    EXPECT_NE(std::find(all.begin(), all.end(), "Calibration"), all.end());
    EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
}

TEST(CodecRegistry, UnknownNameAndBadDirectionAreClearErrors) {
    try {
        CodecRegistry::instance().createDecoder("NoSuchCodec", {1824, 1140, CodecDir::Horizontal});
        FAIL() << "no exception";
    } catch (const CodecError& e) {
        EXPECT_NE(std::string(e.what()).find("NoSuchCodec"), std::string::npos);
    }
    EXPECT_THROW(CodecRegistry::instance().createEncoder("PhaseShift2x3", {1824, 1140, CodecDir::None}),
                 CodecError);
    EXPECT_THROW(parseCodecDir("sideways"), CodecError);
    EXPECT_EQ(parseCodecDir("both"), CodecDir::Both);
    EXPECT_EQ(parseCodecDir("2"), CodecDir::Vertical);
}

TEST(PhaseTools, FastAtan2IsAccurateOverTheCircle) {
    double worst = 0;
    for (int i = 0; i < 100000; ++i) {
        const double a = 2 * M_PI * i / 100000.0;
        for (double r : {0.01, 1.0, 300.0}) {
            const float y = static_cast<float>(r * std::sin(a)), x = static_cast<float>(r * std::cos(a));
            double ref = std::atan2(static_cast<double>(y), static_cast<double>(x));
            if (ref < 0) ref += 2 * M_PI;
            const double got = pstools::atan2p(y, x);
            ASSERT_GE(got, 0.0);
            ASSERT_LT(got, 2 * M_PI);
            double d = std::fabs(got - ref);
            d = std::min(d, 2 * M_PI - d);
            worst = std::max(worst, d);
        }
    }
    EXPECT_LT(worst, 2e-5);
}

TEST(PhaseTools, CoarseAtan2IsGoodEnoughToSelectAPeriod) {
    double worst = 0;
    for (int i = 0; i < 100000; ++i) {
        const double a = 2 * M_PI * i / 100000.0;
        const float y = static_cast<float>(std::sin(a)), x = static_cast<float>(std::cos(a));
        double ref = std::atan2(static_cast<double>(y), static_cast<double>(x));
        if (ref < 0) ref += 2 * M_PI;
        double d = std::fabs(pstools::atan2pCoarse(y, x) - ref);
        worst = std::max(worst, std::min(d, 2 * M_PI - d));
    }
    EXPECT_LT(worst, 5e-3);
}

TEST(PhaseTools, PhaseVectorMatchesSpecDefinition) {
    const float period = 1824.f / 16.f;
    const cv::Mat v = pstools::phaseVector(1824, 2.f * pstools::kPi / 3.f, period);
    ASSERT_EQ(v.rows, 1824);
    ASSERT_EQ(v.cols, 1);
    int off = 0;
    for (int i = 0; i < 1824; ++i) {
        const double ref = 255.0 * 0.5 * (1 + std::cos(2 * M_PI * i / period - 2 * M_PI / 3));
        off += std::abs(static_cast<int>(ref) - v.at<uchar>(i)) > 0 ? 1 : 0;
        ASSERT_LE(std::abs(static_cast<int>(ref) - v.at<uchar>(i)), 1) << i;
    }
    EXPECT_LT(off, 20);  // float vs double may differ by 1 LSB on a few pixels only
}

TEST(PhaseShift2x3, PatternSetFollowsSpec) {
    auto enc = CodecRegistry::instance().createEncoder("PhaseShift2x3", {1824, 1140, CodecDir::Both});
    ASSERT_EQ(enc->numPatterns(), 12);
    // H block: 1xW rows; fine pitch W/16, cue pitch W.
    for (int k = 0; k < 6; ++k) {
        const cv::Mat p = enc->pattern(k);
        ASSERT_EQ(p.rows, 1);
        ASSERT_EQ(p.cols, 1824);
        const double pitch = k < 3 ? 1824.0 / 16 : 1824.0;
        for (int c : {0, 57, 500, 1823}) {
            const double ref = 255.0 * 0.5 * (1 + std::cos(2 * M_PI * c / pitch - 2 * M_PI * (k % 3) / 3));
            EXPECT_NEAR(p.at<uchar>(0, c), std::floor(ref), 1.0) << "k=" << k << " c=" << c;
        }
    }
    // V block: Hx1 columns with pitch H/16 then H.
    for (int k = 6; k < 12; ++k) {
        const cv::Mat p = enc->pattern(k);
        ASSERT_EQ(p.rows, 1140);
        ASSERT_EQ(p.cols, 1);
        const double pitch = k < 9 ? 1140.0 / 16 : 1140.0;
        const double ref = 255.0 * 0.5 * (1 + std::cos(2 * M_PI * 100 / pitch - 2 * M_PI * (k % 3) / 3));
        EXPECT_NEAR(p.at<uchar>(100, 0), std::floor(ref), 1.0);
    }
    const cv::Mat full = enc->fullPattern(3);
    EXPECT_EQ(full.size(), cv::Size(1824, 1140));
    EXPECT_EQ(full.at<uchar>(700, 321), enc->pattern(3).at<uchar>(0, 321));
}

TEST(GrayCode, PatternSetFollowsSpec) {
    auto enc = CodecRegistry::instance().createEncoder("GrayCode", {1824, 1140, CodecDir::Both});
    ASSERT_EQ(enc->numPatterns(), 18);
    EXPECT_EQ(enc->pattern(0).at<uchar>(0, 0), 255);
    EXPECT_EQ(enc->pattern(1).at<uchar>(0, 0), 0);
    // H plane p carries bit (10 - p) of gray(c); bit 0 is never projected.
    for (int p = 0; p < 10; ++p)
        for (int c : {0, 1, 2, 3, 911, 1234, 1823})
            EXPECT_EQ(enc->pattern(2 + p).at<uchar>(0, c) != 0,
                      ((grayEncode(c) >> (10 - p)) & 1u) != 0) << p << " " << c;
    for (int p = 0; p < 6; ++p)
        for (int r : {0, 31, 32, 600, 1139})
            EXPECT_EQ(enc->pattern(12 + p).at<uchar>(r, 0) != 0,
                      ((grayEncode(r) >> (10 - p)) & 1u) != 0) << p << " " << r;
    EXPECT_EQ(CodecRegistry::instance().createEncoder("GrayCode", {1824, 1140, CodecDir::Horizontal})->numPatterns(), 12);
    EXPECT_EQ(CodecRegistry::instance().createEncoder("GrayCode", {1824, 1140, CodecDir::Vertical})->numPatterns(), 8);
}

struct RoundTripCase {
    const char* codec;
    CodecDir dir;
    double rmsU, rmsV;   // allowed RMS error (projector px) of up / vp
    double maxU, maxV;   // allowed maximum error
};

class CodecRoundTrip : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(CodecRoundTrip, IdealCameraRecoversProjectorCoordinates) {
    const RoundTripCase& tc = GetParam();
    const CodecParams params{kScreen.width, kScreen.height, tc.dir};
    auto enc = CodecRegistry::instance().createEncoder(tc.codec, params);
    auto dec = CodecRegistry::instance().createDecoder(tc.codec, params);
    ASSERT_EQ(enc->numPatterns(), dec->numPatterns());
    const test::IdealScene scene = test::makeAffineScene(kCamera, kScreen);
    // Full white reads 250: a camera sample of 255 counts as clipped, and the phase decoders
    // mask it (PhaseCodecs.ClippedSamplesAreMaskedNotMisplaced).
    const DecodedMaps maps = dec->decode(test::renderIdeal(*enc, scene, 250.f / 255.f));

    ASSERT_EQ(maps.mask.size(), kCamera);
    ASSERT_EQ(maps.shading.size(), kCamera);
    EXPECT_EQ(maps.up.empty(), !hasHorizontal(tc.dir));
    EXPECT_EQ(maps.vp.empty(), !hasVertical(tc.dir));
    // Mask: every unlit pixel rejected; lit pixels accepted except at most a thin border of
    // jump-tested codecs.
    int litRejected = 0, lit = 0;
    for (int y = 0; y < kCamera.height; ++y)
        for (int x = 0; x < kCamera.width; ++x) {
            const bool v = scene.valid.at<uchar>(y, x) != 0;
            const bool m = maps.mask.at<uchar>(y, x) != 0;
            if (!v) {
                ASSERT_FALSE(m) << "unlit pixel (" << x << "," << y << ") accepted";
            }
            lit += v;
            litRejected += v && !m;
        }
    EXPECT_LT(litRejected, 0.02 * lit) << litRejected << " of " << lit << " lit pixels rejected";

    if (hasHorizontal(tc.dir)) {
        const auto e = test::coordinateError(maps.up, scene.u, maps.mask, scene.valid);
        EXPECT_LE(e.rms, tc.rmsU);
        EXPECT_LE(e.max, tc.maxU);
        RecordProperty("up_rms", std::to_string(e.rms));
    }
    if (hasVertical(tc.dir)) {
        const auto e = test::coordinateError(maps.vp, scene.v, maps.mask, scene.valid);
        EXPECT_LE(e.rms, tc.rmsV);
        EXPECT_LE(e.max, tc.maxV);
    }
}

// Phase codecs: 8-bit patterns and an 8-bit camera leave ~0.29 LSB of rounding noise per
// frame each, i.e. ~0.045 px RMS at the 114 px fine pitch of PhaseShift2x3 (71 px for rows);
// the single-period PhaseShift3 has 16x the pitch and hence ~16x the error.
// GrayCode: the original patterns stop at bit 1 for columns (2 px stripes) and bit 5 for rows
// (32 px stripes); the decoded stripe centre is within half a stripe (+0.5 px sampling), and
// one stripe at the stripe edges where the camera sees a mixed value.
INSTANTIATE_TEST_SUITE_P(
    Core, CodecRoundTrip,
    ::testing::Values(RoundTripCase{"PhaseShift2x3", CodecDir::Horizontal, 0.05, 0, 0.25, 0},
                      RoundTripCase{"PhaseShift2x3", CodecDir::Vertical, 0, 0.05, 0, 0.25},
                      RoundTripCase{"PhaseShift2x3", CodecDir::Both, 0.05, 0.05, 0.25, 0.25},
                      RoundTripCase{"Calibration", CodecDir::Both, 0.05, 0.05, 0.25, 0.25},
                      RoundTripCase{"PhaseShift3", CodecDir::Horizontal, 0.8, 0, 4.0, 0},
                      RoundTripCase{"PhaseShift3", CodecDir::Vertical, 0, 0.5, 0, 2.5},
                      RoundTripCase{"PhaseShift3", CodecDir::Both, 0.8, 0.5, 4.0, 2.5},
                      RoundTripCase{"GrayCode", CodecDir::Horizontal, 0.7, 0, 2.5, 0},
                      RoundTripCase{"GrayCode", CodecDir::Vertical, 0, 10.0, 0, 32.5},
                      RoundTripCase{"GrayCode", CodecDir::Both, 0.7, 10.0, 2.5, 32.5}),
    [](const auto& info) {
        return std::string(info.param.codec) + "_" + toString(info.param.dir);
    });

// Defect guard (spec §1.2/§7.3): the original clamps the period index to 0..255 and has no
// consistency check, so a corrupted cue yields a confidently wrong up. Here such pixels are
// masked.
TEST(PhaseShift2x3, InconsistentCueIsMaskedNotMisplaced) {
    const CodecParams params{kScreen.width, kScreen.height, CodecDir::Horizontal};
    auto enc = CodecRegistry::instance().createEncoder("PhaseShift2x3", params);
    auto dec = CodecRegistry::instance().createDecoder("PhaseShift2x3", params);
    const test::IdealScene scene = test::makeAffineScene(kCamera, kScreen);
    FrameSequence frames = test::renderIdeal(*enc, scene);
    // Shift the cue by a quarter period of the fine pattern's period count: the cue-predicted
    // period lands half-way between two periods.
    const cv::Rect bad(20, 20, 60, 60);
    auto shifted = test::makeAffineScene(kCamera, kScreen);
    shifted.u += 1824.f / 16.f * 0.5f;
    const FrameSequence wrongCue = test::renderIdeal(*enc, shifted);
    for (int k = 3; k < 6; ++k) wrongCue[k](bad).copyTo(frames[k](bad));
    const DecodedMaps maps = dec->decode(frames);
    const int accepted = cv::countNonZero(maps.mask(bad));
    EXPECT_LT(accepted, bad.area() / 20) << "pixels with an inconsistent cue must be masked";
    // Outside the corrupted block everything still decodes.
    const auto e = test::coordinateError(maps.up, scene.u, maps.mask, scene.valid);
    EXPECT_LT(e.max, 0.25);
}

// Defect guard: the original decodes pixels whose samples clipped at 255 (an over-exposed scene,
// a specular highlight) as valid, and the clipped sample bends the phase: with the surface 20 %
// brighter than the camera's range, every pixel whose brightest sample exceeds 255 is off by up
// to several degrees of phase (px at the fine pitch, tens of px for the one-period code). Such
// pixels are masked; the others decode as in the ideal round trip.
TEST(PhaseCodecs, ClippedSamplesAreMaskedNotMisplaced) {
    for (const char* name : {"PhaseShift2x3", "PhaseShift3"}) {
        const CodecParams params{kScreen.width, kScreen.height, CodecDir::Horizontal};
        auto enc = CodecRegistry::instance().createEncoder(name, params);
        auto dec = CodecRegistry::instance().createDecoder(name, params);
        const test::IdealScene scene = test::makeAffineScene(kCamera, kScreen);
        const FrameSequence frames = test::renderIdeal(*enc, scene, 1.2f);
        const DecodedMaps maps = dec->decode(frames);
        cv::Mat clipped(kCamera, CV_8U, cv::Scalar(0));
        for (const cv::Mat& f : frames) clipped |= f == 255;
        const int clippedValid = cv::countNonZero(clipped & maps.mask);
        EXPECT_EQ(clippedValid, 0) << name << ": pixels with a clipped sample kept";
        const auto e = test::coordinateError(maps.up, scene.u, maps.mask, scene.valid);
        const double maxErr = std::string(name) == "PhaseShift2x3" ? 0.25 : 4.0;  // the round trip's bounds
        std::printf("%s at albedo 1.2: %d pixels valid, largest error %.3f px\n", name, e.count, e.max);
        // Which pixels escape clipping depends on the phase (measured: 5 % for PhaseShift2x3,
        // whose six samples must all stay below 255, 19 % for PhaseShift3).
        EXPECT_GT(e.count, 0.02 * cv::countNonZero(scene.valid)) << name << ": the unclipped pixels decode";
        EXPECT_LE(e.max, maxErr) << name;
    }
}

// Defect guard (spec §1.14): the original compares each bit plane against (on - off) instead
// of the mid-level, which biases bits under ambient light. With strong ambient light and a
// dim surface the mid-level decision still decodes every stripe.
TEST(GrayCode, MidLevelThresholdSurvivesAmbientLight) {
    const CodecParams params{kScreen.width, kScreen.height, CodecDir::Horizontal};
    auto enc = CodecRegistry::instance().createEncoder("GrayCode", params);
    auto dec = CodecRegistry::instance().createDecoder("GrayCode", params);
    const test::IdealScene scene = test::makeAffineScene(kCamera, kScreen);
    const DecodedMaps maps = dec->decode(test::renderIdeal(*enc, scene, 0.4f, 120.f));
    const auto e = test::coordinateError(maps.up, scene.u, maps.mask, scene.valid);
    EXPECT_GT(e.count, 0.9 * cv::countNonZero(scene.valid));
    EXPECT_LE(e.p99, 1.5);
    EXPECT_LE(e.max, 2.5);
}

TEST(Decoder, WrongFrameCountAndMixedSizesAreRejected) {
    const CodecParams params{kScreen.width, kScreen.height, CodecDir::Horizontal};
    auto dec = CodecRegistry::instance().createDecoder("PhaseShift2x3", params);
    FrameSequence five(5, cv::Mat(10, 10, CV_8U, cv::Scalar(0)));
    EXPECT_THROW(dec->decode(five), FrameError);
    FrameSequence mixed(6, cv::Mat(10, 10, CV_8U, cv::Scalar(0)));
    mixed[4] = cv::Mat(10, 12, CV_8U, cv::Scalar(0));
    EXPECT_THROW(dec->decode(mixed), FrameError);
    FrameSequence colour(6, cv::Mat(10, 10, CV_8UC3, cv::Scalar(0)));
    EXPECT_THROW(dec->decode(colour), FrameError);
}

}  // namespace
}  // namespace sl
