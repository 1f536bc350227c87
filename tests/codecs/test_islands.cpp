// kernels::removeSmallIslands: specks of gross errors go, surfaces stay, whatever their shape.
#include <gtest/gtest.h>

#include "core/codec/islands.h"

namespace sl::kernels {
namespace {

// A smooth ramp (0.9 px per column, 0.3 per row) over a 120 x 90 map, every pixel valid.
struct Ramp {
    cv::Mat coord, mask;
    Ramp() : coord(90, 120, CV_32F), mask(90, 120, CV_8U, cv::Scalar(255)) {
        for (int y = 0; y < coord.rows; ++y)
            for (int x = 0; x < coord.cols; ++x) coord.at<float>(y, x) = 0.9f * x + 0.3f * y;
    }
    void offset(cv::Rect r, float d) { coord(r) += d; }
};

TEST(Islands, SpecksOfGrossErrorsAreMaskedAndTheSurfaceKept) {
    Ramp g;
    g.offset({10, 10, 4, 4}, 50.f);   // 16 px one period off: a speck
    g.offset({60, 40, 1, 1}, 100.f);  // a single pixel
    g.offset({30, 60, 6, 6}, -40.f);  // 36 px: as large as the minimum area allows, kept
    cv::Mat mask = g.mask.clone();
    removeSmallIslands(g.coord, mask, 4.f, 32);
    EXPECT_EQ(cv::countNonZero(mask(cv::Rect(10, 10, 4, 4))), 0);
    EXPECT_EQ(mask.at<uchar>(40, 60), 0);
    EXPECT_EQ(cv::countNonZero(mask(cv::Rect(30, 60, 6, 6))), 36);
    EXPECT_EQ(cv::countNonZero(mask), 120 * 90 - 16 - 1);
}

TEST(Islands, SurfacesOfAnyShapeStayAndDiagonalContactDoesNotJoin) {
    Ramp g;
    g.mask.setTo(0);
    // A U whose arms (20 px each) meet only in its last row (17 px): no part reaches the area
    // alone, the union of its runs does (57 px), reaching the first arm late.
    g.mask(cv::Rect(5, 5, 2, 10)).setTo(255);
    g.mask(cv::Rect(20, 5, 2, 10)).setTo(255);
    g.mask(cv::Rect(5, 15, 17, 1)).setTo(255);
    // A thin line one pixel wide, 60 long, and a 5 x 5 square touching the corner.
    g.mask(cv::Rect(40, 70, 60, 1)).setTo(255);
    g.mask(cv::Rect(115, 85, 5, 5)).setTo(255);
    // Pixels touching only diagonally: 20 single pixels on a diagonal, each its own region.
    for (int i = 0; i < 20; ++i) g.mask.at<uchar>(45 + i, 30 + i) = 255;
    const int u = cv::countNonZero(g.mask(cv::Rect(0, 0, 30, 50)));
    cv::Mat mask = g.mask.clone();
    removeSmallIslands(g.coord, mask, 4.f, 32);
    EXPECT_EQ(cv::countNonZero(mask(cv::Rect(0, 0, 30, 50))), u);           // the U
    EXPECT_EQ(cv::countNonZero(mask(cv::Rect(40, 70, 60, 1))), 60);         // the line
    EXPECT_EQ(cv::countNonZero(mask(cv::Rect(115, 85, 5, 5))), 0);          // 25 px, at the border
    EXPECT_EQ(cv::countNonZero(mask(cv::Rect(30, 45, 20, 20))), 0);         // the diagonal
}

TEST(Islands, StepsAboveTheLimitSplitRegionsAndNaNLinksNothing) {
    Ramp g;
    // A steep ramp (5 px per column) is cut into one-pixel columns by a 4 px limit, and each
    // column, 90 px tall, still stands; with a 6 px limit nothing changes.
    for (int y = 0; y < 90; ++y)
        for (int x = 0; x < 120; ++x) g.coord.at<float>(y, x) = 5.f * x;
    cv::Mat mask = g.mask.clone();
    removeSmallIslands(g.coord, mask, 4.f, 32);
    EXPECT_EQ(cv::countNonZero(mask), 120 * 90);
    // Columns only 20 px tall are below the area and go.
    cv::Mat shortMask = g.mask.clone();
    shortMask.rowRange(20, 90).setTo(0);
    removeSmallIslands(g.coord, shortMask, 4.f, 32);
    EXPECT_EQ(cv::countNonZero(shortMask), 0);
    shortMask = g.mask.clone();
    shortMask.rowRange(20, 90).setTo(0);
    removeSmallIslands(g.coord, shortMask, 6.f, 32);
    EXPECT_EQ(cv::countNonZero(shortMask), 120 * 20);
    // A NaN pixel inside a valid region is cut off as a region of its own.
    Ramp n;
    n.coord.at<float>(45, 60) = std::numeric_limits<float>::quiet_NaN();
    cv::Mat nm = n.mask.clone();
    removeSmallIslands(n.coord, nm, 4.f, 32);
    EXPECT_EQ(nm.at<uchar>(45, 60), 0);
    EXPECT_EQ(cv::countNonZero(nm), 120 * 90 - 1);
}

// Fed stripe by stripe (in any order, as kernels::forRows runs them), the filter gives the same
// mask as over the whole map, also for regions that span stripes and specks cut by a boundary.
TEST(Islands, StripesGiveTheSameMaskAsTheWholeMap) {
    Ramp g;
    cv::RNG rng(3);
    for (int i = 0; i < 40; ++i) {
        const int x = rng.uniform(0, 115), y = rng.uniform(0, 85), s = rng.uniform(1, 7);
        g.offset({x, y, std::min(s, 120 - x), std::min(s, 90 - y)}, 30.f * rng.uniform(1, 4));
        g.mask(cv::Rect(rng.uniform(0, 110), rng.uniform(0, 88), rng.uniform(1, 10), 1)).setTo(0);
    }
    cv::Mat whole = g.mask.clone();
    removeSmallIslands(g.coord, whole, 4.f, 12);
    ASSERT_LT(cv::countNonZero(whole), cv::countNonZero(g.mask));  // something was removed
    cv::Mat striped = g.mask.clone();
    IslandFilter f(g.coord, striped, 4.f, 12);
    const int starts[] = {45, 0, 70, 13, 44};  // stripes [0,13) [13,44) [44,45) [45,70) [70,90)
    const int ends[] = {70, 13, 90, 44, 45};
    for (int i = 0; i < 5; ++i)
        for (int y = starts[i]; y < ends[i]; ++y) f.addRow(starts[i], y);
    f.finish();
    EXPECT_EQ(cv::countNonZero(striped != whole), 0);
}

}  // namespace
}  // namespace sl::kernels
