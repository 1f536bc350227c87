// GrayCodeInverse's sub-pixel step at two magnifications: 1.4 camera pixels per projector
// column (runs of one code are short: the decoder's look-around path) and 6 (long runs: the
// scan path). Both must interpolate between the column boundaries, i.e. reach a small fraction
// of a column, far below the integer code's 0.29 px RMS. (Below one camera pixel per column
// neighbouring codes differ by more than one and the integer code is kept: docs/codecs.md.)
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "codec_test_util.h"
#include "core/codec/codec.h"

namespace sl::test {
namespace {

// u = u0 + x / magnification (+ a slight tilt), v fixed.
SyntheticView magnifiedView(double magnification, int w = 640, int h = 64) {
    SyntheticView s;
    s.u.create(h, w, CV_64F);
    s.v.create(h, w, CV_64F);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            s.u.at<double>(y, x) = 100.3 + x / magnification + 0.02 * y;
            s.v.at<double>(y, x) = 200.0 + 0.5 * y;
        }
    return s;
}

TEST(GrayCodeInverse, SubPixelAtLowAndHighMagnification) {
    const CodecParams params{912, 570, CodecDir::Horizontal};
    auto enc = CodecRegistry::instance().createEncoder("GrayCodeInverse", params);
    auto dec = CodecRegistry::instance().createDecoder("GrayCodeInverse", params);
    for (double mag : {1.4, 6.0}) {
        const SyntheticView view = magnifiedView(mag);
        const DecodedMaps maps = dec->decode(renderFrames(*enc, view));
        double ss = 0, worst = 0;
        long n = 0;
        // Interior pixels (the first and last run of a row keep the integer code by design).
        for (int y = 0; y < view.u.rows; ++y)
            for (int x = 8 * int(std::ceil(mag)); x < view.u.cols - 8 * int(std::ceil(mag)); ++x) {
                ASSERT_TRUE(maps.mask.at<uchar>(y, x)) << "masked at " << x << "," << y << ", magnification " << mag;
                const double d = maps.up.at<float>(y, x) - view.u.at<double>(y, x);
                ss += d * d;
                worst = std::max(worst, std::abs(d));
                ++n;
            }
        const double rms = std::sqrt(ss / n);
        std::printf("[ GrayCodeInverse ] magnification %.1f: rms %.3f px, max %.3f px\n", mag, rms, worst);
        EXPECT_LT(rms, 0.12) << "magnification " << mag;
        EXPECT_LT(worst, 0.4) << "magnification " << mag;
    }
}

// Defocus: the frames blurred by a Gaussian of σ camera pixels (0.9 projector columns each) with
// 1 DN of noise. The 1- and 2-column planes lose their contrast first; the decoder drops the
// planes that most lit pixels see below its contrast threshold and decodes the rest with the same
// sub-pixel edges. Before it did, σ = 3 kept 64 % of the view at 0.87 px RMS and σ = 4.5 kept
// 1.8 %; now both keep all of it at 0.14 and 0.25 px (h; v alike).
TEST(GrayCodeInverse, DefocusedFramesDropTheUnresolvedPlanes) {
    for (const CodecDir dir : {CodecDir::Horizontal, CodecDir::Vertical})
        for (const double sigma : {1.5, 3.0, 4.5}) {
            const CodecParams p{912, 570, dir};
            auto enc = CodecRegistry::instance().createEncoder("GrayCodeInverse", p);
            auto dec = CodecRegistry::instance().createDecoder("GrayCodeInverse", p);
            const SyntheticView view = planeView();
            Radiometry rad;
            rad.noiseSigma = 1.0;
            FrameSequence frames = renderFrames(*enc, view, rad);
            for (cv::Mat& f : frames) cv::GaussianBlur(f, f, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT101);
            const DecodedMaps m = dec->decode(frames);
            const bool h = dir == CodecDir::Horizontal;
            const CoordError e = compareCoord(h ? m.up : m.vp, h ? view.u : view.v, m.mask, 2.0);
            std::printf("[ defocus ] GrayCodeInverse %s sigma %.1f: valid %.3f, rms %.3f px, max %.2f px\n",
                        toString(dir).c_str(), sigma, e.completeness(), e.rms, e.maxAbs);
            EXPECT_GE(e.completeness(), 0.99) << toString(dir) << " sigma " << sigma;
            EXPECT_LE(e.rms, sigma < 2 ? 0.1 : sigma < 4 ? 0.2 : 0.35) << toString(dir) << " sigma " << sigma;
            // Errors stay within the coarsest dropped stripe (8 columns at σ = 4.5), no code errors.
            EXPECT_LE(e.maxAbs, sigma < 2 ? 2.0 : 6.0) << toString(dir) << " sigma " << sigma;
        }
}

}  // namespace
}  // namespace sl::test
