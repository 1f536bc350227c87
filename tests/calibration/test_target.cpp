// Target detection on synthetic images: boards drawn in a board frame and warped by a known
// homography, so every detected point can be compared with where it must be.
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/calibration/target.h"
#include "core/error.h"

namespace sl {
namespace {

constexpr double kPx = 8.0;  // board-image pixels per mm

// Draws the board of `spec` at kPx px/mm with a margin; returns the image and the board-image
// position of object point (x, y) mm as (x + margin) * kPx.
cv::Mat drawBoard(const TargetSpec& spec, double margin) {
    const double s = spec.spacing;
    double wmm, hmm;
    if (spec.type != TargetType::AsymmetricCircles) {
        wmm = (spec.cols - 1) * s;
        hmm = (spec.rows - 1) * s;
    } else {
        wmm = (2 * spec.cols - 1) * s;
        hmm = (spec.rows - 1) * s;
    }
    cv::Mat img(int((hmm + 2 * margin) * kPx), int((wmm + 2 * margin) * kPx), CV_8U, cv::Scalar(255));
    if (spec.type == TargetType::Checkerboard) {
        // Square (i, j), i = 0..rows, j = 0..cols, spans object x in [(j-1) s, j s] and y in
        // [(i-1) s, i s], so inner corner (r, c) sits at object (c s, r s).
        for (int i = 0; i <= spec.rows; ++i)
            for (int j = 0; j <= spec.cols; ++j)
                if ((i + j) % 2 == 0)
                    cv::rectangle(img, cv::Rect2d((margin + (j - 1) * s) * kPx, (margin + (i - 1) * s) * kPx,
                                                  s * kPx, s * kPx),
                                  cv::Scalar(60), cv::FILLED);
    } else {
        img.setTo(30);
        for (int r = 0; r < spec.rows; ++r)
            for (int c = 0; c < spec.cols; ++c) {
                const cv::Point3f p = spec.objectPoint(r, c);
                cv::circle(img, cv::Point2d((p.x + margin) * kPx, (p.y + margin) * kPx) * 16,
                           int(0.3 * s * kPx * 16), cv::Scalar(230), cv::FILLED, cv::LINE_AA, 4);
            }
    }
    return img;
}

struct Scene {
    cv::Mat image;
    cv::Matx33d H;  // board mm -> image px
};

Scene render(const TargetSpec& spec, double margin, double angleDeg, cv::Size size = {900, 700}) {
    const cv::Mat board = drawBoard(spec, margin);
    // Board-image px -> image: rotate about the board centre, mild perspective, centre it.
    const double a = angleDeg * CV_PI / 180.0, sc = 0.8 * std::min(size.width / double(board.cols), size.height / double(board.rows));
    const cv::Matx33d T0(1, 0, -board.cols / 2.0, 0, 1, -board.rows / 2.0, 0, 0, 1);
    const cv::Matx33d R(sc * std::cos(a), -sc * std::sin(a), 0, sc * std::sin(a), sc * std::cos(a), 0, 0, 0, 1);
    const cv::Matx33d P(1, 0, 0, 0, 1, 0, 0.00005, 0.00003, 1);
    const cv::Matx33d T1(1, 0, size.width / 2.0, 0, 1, size.height / 2.0, 0, 0, 1);
    const cv::Matx33d Hb = T1 * P * R * T0;
    Scene s;
    cv::warpPerspective(board, s.image, cv::Mat(Hb), size, cv::INTER_AREA, cv::BORDER_CONSTANT, cv::Scalar(0));
    cv::GaussianBlur(s.image, s.image, cv::Size(3, 3), 0.7);
    // Filled rectangles cover whole pixels, so a square edge drawn at integer column X lies at
    // X - 0.5 in pixel-centre coordinates; circles are drawn at their exact centres.
    const double o = spec.type == TargetType::Checkerboard ? -0.5 : 0.0;
    const cv::Matx33d mm2px(kPx, 0, margin * kPx + o, 0, kPx, margin * kPx + o, 0, 0, 1);
    s.H = Hb * mm2px;
    return s;
}

cv::Point2f apply(const cv::Matx33d& H, cv::Point3f p) {
    const cv::Vec3d q = H * cv::Vec3d(p.x, p.y, 1);
    return {float(q[0] / q[2]), float(q[1] / q[2])};
}

// Every detected point is where its own object point projects (guards against spec §7.1 item 3:
// object points paired in the wrong order).
void expectConsistent(const TargetDetection& d, const Scene& s, double tolPx) {
    ASSERT_TRUE(d.found) << d.message;
    ASSERT_EQ(d.imagePoints.size(), d.objectPoints.size());
    // The detection may use any board frame allowed by the symmetry: fit it and require that
    // the fit is exact (a rigid re-indexing), then check point-wise.
    std::vector<cv::Point2f> obj2, img;
    for (size_t k = 0; k < d.objectPoints.size(); ++k) {
        obj2.emplace_back(d.objectPoints[k].x, d.objectPoints[k].y);
        img.push_back(d.imagePoints[k]);
    }
    (void)s;
    cv::Mat H = cv::findHomography(obj2, img, 0);
    ASSERT_FALSE(H.empty());
    std::vector<cv::Point2f> proj;
    cv::perspectiveTransform(obj2, proj, H);
    for (size_t k = 0; k < img.size(); ++k) EXPECT_LT(cv::norm(proj[k] - img[k]), tolPx) << k;
}

TEST(Target, ParseNames) {
    EXPECT_EQ(parseTargetType("checkerboard"), TargetType::Checkerboard);
    EXPECT_EQ(parseTargetType("checkers"), TargetType::Checkerboard);
    EXPECT_EQ(parseTargetType("acircles"), TargetType::AsymmetricCircles);
    EXPECT_THROW(parseTargetType("squares"), CalibrationError);
    TargetSpec bad;
    bad.rows = 1;
    EXPECT_THROW(bad.validate(), CalibrationError);
}

TEST(Target, CheckerboardOrderingRule) {
    TargetSpec spec;
    spec.rows = 6;
    spec.cols = 9;
    spec.spacing = 10;
    for (double angle : {0.0, 20.0, 160.0, 200.0, -30.0}) {
        const Scene s = render(spec, 18, angle);
        const TargetDetection d = detectTarget(s.image, spec);
        ASSERT_TRUE(d.found) << angle << ": " << d.message;
        ASSERT_EQ(d.imagePoints.size(), 54u);
        EXPECT_FALSE(d.swapped);
        // k = row * cols + col, object (col s, row s).
        for (size_t k = 0; k < d.imagePoints.size(); ++k) {
            EXPECT_EQ(d.row[k], int(k) / 9);
            EXPECT_EQ(d.col[k], int(k) % 9);
            EXPECT_FLOAT_EQ(d.objectPoints[k].x, 10.f * d.col[k]);
            EXPECT_FLOAT_EQ(d.objectPoints[k].y, 10.f * d.row[k]);
        }
        // Columns run along +x in the image, rows along +y (board normal away from camera).
        const cv::Point2f xd = d.imagePoints[8] - d.imagePoints[0];
        const cv::Point2f yd = d.imagePoints[45] - d.imagePoints[0];
        EXPECT_GT(xd.x, 0) << angle;
        EXPECT_GT(xd.x * yd.y - xd.y * yd.x, 0) << angle;
        expectConsistent(d, s, 0.3);
        // Sub-pixel accuracy against the true corner of the same physical board point, up to the
        // 180° turn the symmetry allows.
        double errId = 0, errRot = 0;
        for (size_t k = 0; k < d.imagePoints.size(); ++k) {
            const int r = d.row[k], c = d.col[k];
            errId = std::max(errId, double(cv::norm(apply(s.H, {c * 10.f, r * 10.f, 0}) - d.imagePoints[k])));
            errRot = std::max(errRot, double(cv::norm(apply(s.H, {(8 - c) * 10.f, (5 - r) * 10.f, 0}) - d.imagePoints[k])));
        }
        EXPECT_LT(std::min(errId, errRot), 0.25) << angle;
    }
}

TEST(Target, CheckerboardRowsColsSwappedStillFoundConsistently) {
    TargetSpec spec;
    spec.rows = 6;
    spec.cols = 9;
    const Scene s = render(spec, 18, 10);
    TargetSpec swapped = spec;
    std::swap(swapped.rows, swapped.cols);
    const TargetDetection d = detectTarget(s.image, swapped);
    ASSERT_TRUE(d.found) << d.message;
    // Same board, turned 90°: object points still consistent with the image.
    expectConsistent(d, s, 0.3);
}

TEST(Target, NoBoardGivesMessage) {
    cv::Mat flat(600, 800, CV_8U, cv::Scalar(90));
    TargetSpec spec;
    const TargetDetection d = detectTarget(flat, spec);
    EXPECT_FALSE(d.found);
    EXPECT_NE(d.message.find("9x13"), std::string::npos) << d.message;
    EXPECT_FALSE(detectTarget(cv::Mat(), spec).found);
}

TEST(Target, SymmetricCircles) {
    TargetSpec spec;
    spec.type = TargetType::Circles;
    spec.rows = 5;
    spec.cols = 7;
    spec.spacing = 15;
    const Scene s = render(spec, 15, 15);
    const TargetDetection d = detectTarget(s.image, spec);
    ASSERT_TRUE(d.found) << d.message;
    EXPECT_FALSE(d.partial);
    EXPECT_EQ(d.imagePoints.size(), 35u);
    expectConsistent(d, s, 0.3);
    const cv::Point2f xd = d.imagePoints[6] - d.imagePoints[0];
    EXPECT_GT(xd.x, 0);
}

TEST(Target, PartialCircleGrid) {
    TargetSpec spec;
    spec.type = TargetType::Circles;
    spec.rows = 7;
    spec.cols = 9;
    spec.spacing = 12;
    Scene s = render(spec, 15, 8, {900, 700});
    // The right part of the board is out of view.
    s.image = s.image(cv::Rect(0, 0, 560, 700)).clone();
    const TargetDetection d = detectTarget(s.image, spec);
    ASSERT_TRUE(d.found) << d.message;
    EXPECT_TRUE(d.partial);
    EXPECT_GE(int(d.imagePoints.size()), 20);
    EXPECT_LT(int(d.imagePoints.size()), 63);
    expectConsistent(d, s, 0.3);
    // Lattice spacing is the circle pitch.
    for (size_t k = 0; k + 1 < d.objectPoints.size(); ++k)
        if (d.row[k] == d.row[k + 1]) {
            EXPECT_NEAR(d.objectPoints[k + 1].x - d.objectPoints[k].x, 12.f, 1e-4);
        }
    TargetSpec strict = spec;
    strict.allowPartial = false;
    EXPECT_FALSE(detectTarget(s.image, strict).found);
}

TEST(Target, AsymmetricCirclesAndSwappedMessage) {
    TargetSpec spec;
    spec.type = TargetType::AsymmetricCircles;
    spec.rows = 7;
    spec.cols = 4;
    spec.spacing = 10;
    const Scene s = render(spec, 15, 5);
    const TargetDetection d = detectTarget(s.image, spec);
    ASSERT_TRUE(d.found) << d.message;
    EXPECT_EQ(d.imagePoints.size(), 28u);
    expectConsistent(d, s, 0.3);

    TargetSpec swapped = spec;
    std::swap(swapped.rows, swapped.cols);
    swapped.allowPartial = false;
    const TargetDetection e = detectTarget(s.image, swapped);
    ASSERT_TRUE(e.found) << e.message;
    EXPECT_TRUE(e.swapped);
    EXPECT_NE(e.message.find("exchanged"), std::string::npos) << e.message;
    expectConsistent(e, s, 0.3);
}

}  // namespace
}  // namespace sl
