// The fast paths of PhaseShiftDescatter and PhaseShift3Unwrap: work buffers kept between calls
// must not carry anything from one sequence to the next, and the paths the shared
// every-level test (test_simd_levels.cpp) does not reach, Descatter's two-direction solve and
// its projector-gamma linearisation, must decode the same in every instruction-set build.
#include <thread>

#include <gtest/gtest.h>

#include "codec_test_util.h"
#include "core/codec/codec.h"
#include "core/codec/phase_shift_3_unwrap.h"
#include "core/util/simd_dispatch.h"

namespace sl::test {
namespace {

constexpr int kW = 912, kH = 570;

struct LevelGuard {
    simd::Level saved = simd::maxLevel();
    ~LevelGuard() { simd::setMaxLevel(saved); }
};

// Largest |a − b| over pixels valid in both masks.
double worstDiff(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
    double worst = 0;
    cv::minMaxLoc(cv::abs(a - b), nullptr, &worst, nullptr, nullptr, mask);
    return worst;
}

// A second, different view: a smaller camera with a steeper mapping and a depth step.
SyntheticView steppedView() {
    SyntheticView s = planeView(400, 300);
    for (int y = 0; y < s.u.rows; ++y)
        for (int x = 0; x < s.u.cols; ++x) {
            s.u.at<double>(y, x) = 60.0 + 1.7 * x + 0.1 * y + (x >= 250 ? 90.0 : 0.0);
            s.v.at<double>(y, x) = 30.0 + 1.6 * y + 0.02 * x;
        }
    return s;
}

TEST(DescatterUnwrapSpeedPath, UnwrapGivesTheSameMapsAfterDecodingAnotherSequence) {
    const CodecParams p{kW, kH, CodecDir::Horizontal};
    auto enc = CodecRegistry::instance().createEncoder("PhaseShift3Unwrap", p);
    auto dec = CodecRegistry::instance().createDecoder("PhaseShift3Unwrap", p);
    Radiometry rad;
    rad.noiseSigma = 1.0;
    const FrameSequence a = renderFrames(*enc, planeView(), rad);
    const FrameSequence b = renderFrames(*enc, steppedView(), rad);
    const DecodedMaps first = dec->decode(a);
    const DecodedMaps other = dec->decode(b);  // a different size and a different fill
    const DecodedMaps again = dec->decode(a);
    ASSERT_EQ(other.up.size(), cv::Size(400, 300));
    EXPECT_GT(cv::countNonZero(first.mask), 0.9 * first.mask.total());
    EXPECT_EQ(cv::countNonZero(first.mask != again.mask), 0);
    EXPECT_EQ(worstDiff(first.up, again.up, first.mask), 0.0);
    // The second sequence decodes as it does on a thread that has decoded nothing before (its
    // work buffers start empty).
    DecodedMaps fresh;
    std::thread([&] { fresh = dec->decode(b); }).join();
    EXPECT_GT(cv::countNonZero(fresh.mask), 0);
    EXPECT_EQ(cv::countNonZero(fresh.mask != other.mask), 0);
    EXPECT_EQ(worstDiff(fresh.up, other.up, fresh.mask), 0.0);
}

TEST(DescatterUnwrapSpeedPath, UnwrapWithReferenceDecodesTheSameAtEveryLevel) {
    LevelGuard g;
    const CodecParams p{kW, kH, CodecDir::Horizontal};
    auto enc = CodecRegistry::instance().createEncoder("PhaseShift3Unwrap", p);
    auto dec = CodecRegistry::instance().createDecoder("PhaseShift3Unwrap", p);
    const SyntheticView view = planeView();
    static_cast<PhaseShift3UnwrapDecoder*>(dec.get())->setReference({320, 240}, view.u.at<double>(240, 320));
    Radiometry rad;
    rad.noiseSigma = 1.5;
    const FrameSequence frames = renderFrames(*enc, view, rad);
    simd::setMaxLevel(simd::Level::Baseline);
    const DecodedMaps ref = dec->decode(frames);
    const CoordError e = compareCoord(ref.up, view.u, ref.mask, 0.25 * kW / 4);
    EXPECT_EQ(e.bad, 0);
    EXPECT_GT(e.completeness(), 0.95);
    for (simd::Level level : {simd::Level::Avx2, simd::Level::Avx512}) {
        if (level > simd::cpuLevel()) continue;
        simd::setMaxLevel(level);
        const DecodedMaps got = dec->decode(frames);
        const double total = double(ref.mask.total());
        EXPECT_LE(cv::countNonZero(ref.mask != got.mask) / total, 1e-3) << simd::levelName(level);
        EXPECT_LT(worstDiff(ref.up, got.up, ref.mask & got.mask), 1e-3) << simd::levelName(level);
    }
}

// PhaseShift3Unwrap unwraps level 0 by row runs when it starts from a level-0 pixel and by the
// per-pixel fill otherwise. A reference on the depth step of the stepped view (its left
// neighbour lies 0.4 periods away, the worst level) forces the per-pixel fill; one a little to
// the right of the step starts the run path. Both unwrap the region right of the step, to the
// same coordinates and without a period error.
TEST(DescatterUnwrapSpeedPath, UnwrapRunPathAndPerPixelFillAgree) {
    const CodecParams p{kW, kH, CodecDir::Horizontal};
    auto enc = CodecRegistry::instance().createEncoder("PhaseShift3Unwrap", p);
    auto dec = CodecRegistry::instance().createDecoder("PhaseShift3Unwrap", p);
    auto* unwrap = static_cast<PhaseShift3UnwrapDecoder*>(dec.get());
    const SyntheticView view = steppedView();
    Radiometry rad;
    rad.noiseSigma = 1.0;
    const FrameSequence frames = renderFrames(*enc, view, rad);
    cv::Mat right(view.u.size(), CV_8U, cv::Scalar(0));
    right.colRange(252, right.cols).setTo(255);
    DecodedMaps maps[2];
    const cv::Point refs[2] = {{320, 150}, {250, 150}};  // run path, per-pixel fill
    for (int i = 0; i < 2; ++i) {
        unwrap->setReference(refs[i], view.u.at<double>(refs[i]));
        maps[i] = dec->decode(frames);
        const CoordError e = compareCoord(maps[i].up, view.u, maps[i].mask, 0.25 * kW / 4, right);
        EXPECT_EQ(e.bad, 0) << "reference " << refs[i];
        EXPECT_GT(e.completeness(), 0.95) << "reference " << refs[i];
        EXPECT_LT(e.rms, 0.5) << "reference " << refs[i];  // px
    }
    const cv::Mat both = maps[0].mask & maps[1].mask & right;
    EXPECT_GT(cv::countNonZero(both), 0.95 * cv::countNonZero(right));
    EXPECT_LT(worstDiff(maps[0].up, maps[1].up, both), 1e-3);  // px
}

// Both directions (the 2x2 solve) and each single axis (the field decoder's hand-written rows)
// with a linear projector, and one direction through an uncompensated gamma of 2.2 (the
// linearisation path), at every level against the baseline.
TEST(DescatterUnwrapSpeedPath, DescatterPathsDecodeTheSameAtEveryLevel) {
    LevelGuard g;
    struct Case {
        CodecDir dir;
        double gamma;
    };
    // Both directions; each single axis through the hand-written row decoder (linear projector);
    // the gamma-corrected path.
    for (const Case c : {Case{CodecDir::Both, 1.0}, Case{CodecDir::Horizontal, 1.0}, Case{CodecDir::Vertical, 1.0},
                         Case{CodecDir::Horizontal, 2.2}}) {
        const CodecParams p{kW, kH, c.dir};
        auto enc = CodecRegistry::instance().createEncoder("PhaseShiftDescatter", p);
        auto dec = CodecRegistry::instance().createDecoder("PhaseShiftDescatter", p);
        const SyntheticView view = planeView();
        Radiometry rad;
        rad.noiseSigma = 1.0;
        rad.gamma = c.gamma;
        const FrameSequence frames = renderFrames(*enc, view, rad);
        simd::setMaxLevel(simd::Level::Baseline);
        const DecodedMaps ref = dec->decode(frames);
        const std::string what = toString(c.dir) + ", gamma " + std::to_string(c.gamma);
        // The baseline build itself is right: no pixel off by a quarter period.
        const bool vertical = c.dir == CodecDir::Vertical;
        const CoordError e = vertical ? compareCoord(ref.vp, view.v, ref.mask, 0.25 * kH / 16)
                                      : compareCoord(ref.up, view.u, ref.mask, 0.25 * kW / 16);
        EXPECT_EQ(e.bad, 0) << what;
        EXPECT_GT(e.completeness(), c.dir == CodecDir::Both ? 0.95 : 0.5) << what;
        for (simd::Level level : {simd::Level::Avx2, simd::Level::Avx512}) {
            if (level > simd::cpuLevel()) continue;
            simd::setMaxLevel(level);
            const DecodedMaps got = dec->decode(frames);
            const double total = double(ref.mask.total());
            const cv::Mat both = ref.mask & got.mask;
            EXPECT_LE(cv::countNonZero(ref.mask != got.mask) / total, 1e-3) << what << ", " << simd::levelName(level);
            if (c.dir != CodecDir::Vertical) {
                EXPECT_LT(worstDiff(ref.up, got.up, both), 1e-3) << what << ", " << simd::levelName(level);
            }
            if (c.dir != CodecDir::Horizontal) {
                EXPECT_LT(worstDiff(ref.vp, got.vp, both), 1e-3) << what << ", " << simd::levelName(level);
            }
        }
    }
}

}  // namespace
}  // namespace sl::test
