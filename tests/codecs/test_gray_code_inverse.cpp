// GrayCodeInverse's sub-pixel step at two magnifications: 1.4 camera pixels per projector
// column (runs of one code are short: the decoder's look-around path) and 6 (long runs: the
// scan path). Both must interpolate between the column boundaries, i.e. reach a small fraction
// of a column, far below the integer code's 0.29 px RMS. (Below one camera pixel per column
// neighbouring codes differ by more than one and the integer code is kept: docs/codecs.md.)
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace sl::test
