// PhaseShift3Unwrap's absolute period offset without a reference (phase_shift_3_unwrap.h): of
// the offsets that keep the unwrapped pixels inside the screen, the one that centres them. An
// object narrower than the screen fits at several offsets, and its wrapped phases are the same
// at each of them, so only a prior can choose: the rig's object in the middle of the projected
// image. (An object one period off the centre is therefore placed a period off: that is the
// documented ambiguity, which setReference() removes.)
#include <gtest/gtest.h>

#include "codec_test_util.h"
#include "core/codec/codec.h"

namespace sl::test {
namespace {

constexpr int kW = 912, kH = 570;  // 4 periods of 228 px

// Camera columns map to projector columns u0 + slope·x (rows to rows), 640 x 480.
SyntheticView rampView(double u0, double slope) {
    SyntheticView s = planeView();
    for (int y = 0; y < s.u.rows; ++y)
        for (int x = 0; x < s.u.cols; ++x) {
            s.u.at<double>(y, x) = u0 + slope * x + 0.02 * y;
            s.v.at<double>(y, x) = 40.0 + 1.0 * y;
        }
    return s;
}

// Share of the valid pixels within 1 px of the truth, and the share decoded at all.
struct Placement {
    double within1px = 0, valid = 0;
};
// The view's frames with 1 grey level of noise, decoded without a reference.
DecodedMaps decodeView(const SyntheticView& view) {
    const CodecParams p{kW, kH, CodecDir::Horizontal};
    auto enc = CodecRegistry::instance().createEncoder("PhaseShift3Unwrap", p);
    auto dec = CodecRegistry::instance().createDecoder("PhaseShift3Unwrap", p);
    Radiometry rad;
    rad.noiseSigma = 1.0;
    return dec->decode(renderFrames(*enc, view, rad));
}
Placement decodeWithoutReference(const SyntheticView& view) {
    const DecodedMaps m = decodeView(view);
    const CoordError e = compareCoord(m.up, view.u, m.mask, 1.0);
    Placement r;
    r.valid = e.completeness();
    r.within1px = e.valid ? 1.0 - double(e.bad) / e.valid : 0.0;
    return r;
}

// Columns 330..586 (about 1.1 periods, centred on the screen's 456): offsets −1, 0 and +1 all
// keep every pixel on the screen. Taking the smallest of them would put every pixel one period
// (228 px) too far left.
TEST(UnwrapOffset, ACentredObjectNarrowerThanTheScreenGetsItsAbsoluteColumns) {
    const Placement r = decodeWithoutReference(rampView(330.0, 0.4));
    EXPECT_GT(r.valid, 0.95);
    EXPECT_GT(r.within1px, 0.99) << "the period offset was not the centred one";
}

// Columns 20..852 (3.6 periods): only one offset keeps them on the screen.
TEST(UnwrapOffset, AViewSpanningMostOfTheScreenIsPlacedByTheScreenEdges) {
    const Placement r = decodeWithoutReference(rampView(20.0, 1.3));
    EXPECT_GT(r.valid, 0.95);
    EXPECT_GT(r.within1px, 0.99);
}

// A wall spanning 3.6 periods (columns 20..852) and, in front of it, a disc whose columns jump
// off the wall's by 50..170 px (more than the fill's π/4 step) all round its rim, so the two
// are separate regions. The disc's phase is smoother (0.3 px per pixel against 1.3), so its
// blocks have the best quality; but only one region is unwrapped without a reference, and it
// must be the larger one, whose span also fixes its offset: the wall, with its absolute
// columns. The disc (0.16 periods wide) has no offset of its own and must not be placed at all
// rather than a period off.
TEST(UnwrapOffset, TheLargestSurfaceIsUnwrappedNotTheSmoothestBlock) {
    SyntheticView view = rampView(20.0, 1.3);
    cv::Mat wall(view.u.size(), CV_8U, cv::Scalar(255)), disc(view.u.size(), CV_8U, cv::Scalar(0));
    const double xc = 150, yc = 240, r = 60;
    for (int y = 0; y < view.u.rows; ++y)
        for (int x = 0; x < view.u.cols; ++x) {
            const double dx = x - xc, dy = y - yc, d2 = dx * dx + dy * dy;
            if (d2 < (r + 3) * (r + 3)) wall.at<uchar>(y, x) = 0;  // the rim's mixed pixels count for neither
            if (d2 >= r * r) continue;
            view.u.at<double>(y, x) = 325.0 + 0.3 * dx + 0.02 * dy;
            if (d2 < (r - 3) * (r - 3)) disc.at<uchar>(y, x) = 255;
        }
    const DecodedMaps m = decodeView(view);
    const CoordError onWall = compareCoord(m.up, view.u, m.mask, 1.0, wall);
    EXPECT_GT(onWall.completeness(), 0.95) << "the wall was not unwrapped";
    EXPECT_LT(double(onWall.bad) / std::max(1L, onWall.valid), 0.01) << "the wall is off by a period";
    const CoordError onDisc = compareCoord(m.up, view.u, m.mask, 1.0, disc);
    EXPECT_EQ(onDisc.bad, 0) << "disc pixels placed with a guessed offset";
}

// Two wide surfaces, the lower one 60 px further along the columns (a step above the fill's
// π/4 all along their border, so no path joins them): each spans 3.6 periods, so the screen
// fixes the offset of each one on its own, and both are unwrapped with their absolute columns.
TEST(UnwrapOffset, SeparateSurfacesThatSpanTheScreenAreEachPlaced) {
    SyntheticView view = rampView(10.0, 1.3);
    for (int y = view.u.rows / 2; y < view.u.rows; ++y)
        for (int x = 0; x < view.u.cols; ++x) view.u.at<double>(y, x) += 60.0;
    const DecodedMaps m = decodeView(view);
    for (const bool lower : {false, true}) {
        cv::Mat half(view.u.size(), CV_8U, cv::Scalar(0));
        half.rowRange(lower ? view.u.rows / 2 + 1 : 0, lower ? view.u.rows : view.u.rows / 2 - 1).setTo(255);
        const CoordError e = compareCoord(m.up, view.u, m.mask, 1.0, half);
        EXPECT_GT(e.completeness(), 0.95) << (lower ? "lower" : "upper") << " surface not unwrapped";
        EXPECT_LT(double(e.bad) / std::max(1L, e.valid), 0.01) << (lower ? "lower" : "upper") << " surface misplaced";
    }
}

}  // namespace
}  // namespace sl::test
