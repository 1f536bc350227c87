// Triangulator against analytic ground truth: a plane seen through a distorted camera lens,
// projector coordinates computed by projecting the true points.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "core/error.h"
#include "core/triangulation/triangulator.h"

namespace sl {
namespace {

CalibrationData makeRig(double k1cam, double k1proj) {
    CalibrationData c;
    c.frameWidth = 640;
    c.frameHeight = 480;
    c.screenResX = 1280;
    c.screenResY = 800;
    c.Kc = {1000, 0, 319.5, 0, 1000, 239.5, 0, 0, 1};
    c.kc = {k1cam, 0.05, 0.0005, -0.0003, 0};
    c.Kp = {1500, 0, 640, 0, 1500, 780, 0, 0, 1};
    c.kp = {k1proj, 0, 0, 0, 0};
    cv::Matx31d rvec(0.02, -0.25, 0.01);
    cv::Matx33d R;
    cv::Rodrigues(rvec, R);
    c.Rp = R;
    c.Tp = {150, -10, 20};
    return c;
}

struct Truth {
    DecodedMaps maps;
    cv::Mat xyz;
};

// Plane n.X = d seen by every raw camera pixel; up/vp from projecting X (with kp).
Truth planeTruth(const CalibrationData& c, cv::Vec3d n, double d) {
    Truth t;
    const cv::Size s(c.frameWidth, c.frameHeight);
    t.maps.up.create(s, CV_32F);
    t.maps.vp.create(s, CV_32F);
    t.maps.mask = cv::Mat(s, CV_8U, cv::Scalar(255));
    t.maps.shading = cv::Mat(s, CV_8U, cv::Scalar(200));
    t.xyz.create(s, CV_64FC3);
    std::vector<cv::Point2d> px;
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < s.width; ++x) px.emplace_back(x, y);
    std::vector<cv::Point2d> und;
    cv::undistortPoints(px, und, cv::Mat(c.Kc), cv::Mat(c.kc), cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-14));
    std::vector<cv::Point3d> X(px.size());
    for (size_t i = 0; i < px.size(); ++i) {
        const cv::Vec3d ray(und[i].x, und[i].y, 1);
        X[i] = cv::Point3d(ray * (d / n.dot(ray)));
    }
    std::vector<cv::Point2d> proj;
    cv::Mat rvec;
    cv::Rodrigues(cv::Mat(c.Rp), rvec);
    cv::projectPoints(X, rvec, cv::Mat(c.Tp), cv::Mat(c.Kp), cv::Mat(c.kp), proj);
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < s.width; ++x) {
            const size_t i = static_cast<size_t>(y) * s.width + x;
            t.maps.up.at<float>(y, x) = static_cast<float>(proj[i].x);
            t.maps.vp.at<float>(y, x) = static_cast<float>(proj[i].y);
            t.xyz.at<cv::Vec3d>(y, x) = cv::Vec3d(X[i].x, X[i].y, X[i].z);
        }
    return t;
}

double maxError(const PointCloud& cloud, const cv::Mat& truth) {
    double worst = 0;
    for (int y = 0; y < truth.rows; ++y)
        for (int x = 0; x < truth.cols; ++x) {
            const cv::Vec3f p = cloud.xyz.at<cv::Vec3f>(y, x);
            if (!std::isfinite(p[2])) return 1e9;
            worst = std::max(worst, cv::norm(cv::Vec3d(p[0], p[1], p[2]) - truth.at<cv::Vec3d>(y, x)));
        }
    return worst;
}

struct TriCase {
    bool useU, useV;
};

class TriangulatorPlane : public ::testing::TestWithParam<TriCase> {};

// Strong camera distortion (k1 = -0.25): rays on the raw grid give exact points, without
// resampling up (the original's remap would blur up across the image).
TEST_P(TriangulatorPlane, ReproducesPlaneThroughStrongCameraDistortion) {
    const CalibrationData cal = makeRig(-0.25, 0.0);
    Truth t = planeTruth(cal, cv::normalize(cv::Vec3d(0.1, -0.2, 1)), 500);
    DecodedMaps maps = t.maps;
    if (!GetParam().useU) maps.up.release();
    if (!GetParam().useV) maps.vp.release();
    const Triangulator tri(cal);
    const PointCloud cloud = tri.triangulate(maps);
    ASSERT_EQ(cloud.size(), cv::Size(640, 480));
    EXPECT_LT(maxError(cloud, t.xyz), 0.01);  // mm
    EXPECT_EQ(cloud.shading.at<uchar>(10, 10), 200);
}

INSTANTIATE_TEST_SUITE_P(Directions, TriangulatorPlane,
                         ::testing::Values(TriCase{true, false}, TriCase{false, true},
                                           TriCase{true, true}),
                         [](const auto& i) {
                             return std::string(i.param.useU ? "up" : "") +
                                    (i.param.useV ? "vp" : "");
                         });

TEST(Triangulator, ProjectorDistortionIsCorrectedWhenAsked) {
    // Modes: both directions, up only, vp only, and up only and vp only through the full Brown
    // model (k1, k2, k3 and both tangential terms).
    for (int mode = 0; mode < 5; ++mode) {
        CalibrationData cal = makeRig(-0.1, -0.15);
        const bool vOnly = mode == 2 || mode == 4, uOnly = mode == 1 || mode == 3;
        // vp alone only measures depth with a vertical baseline component.
        if (vOnly) cal.Tp = {10, 150, 20};
        if (mode >= 3) cal.kp = {-0.15, 0.1, 0.002, -0.0015, -0.02};
        Truth t = planeTruth(cal, cv::normalize(cv::Vec3d(0.0, 0.1, 1)), 600);
        DecodedMaps maps = t.maps;
        if (uOnly) maps.vp.release();
        if (vOnly) maps.up.release();
        TriangulatorOptions opt;
        const double uncorrected = maxError(Triangulator(cal, opt).triangulate(maps), t.xyz);
        opt.correctProjectorDistortion = true;
        const double corrected = maxError(Triangulator(cal, opt).triangulate(maps), t.xyz);
        std::printf("mode %d: largest error %.5f mm uncorrected, %.5f mm corrected\n", mode, uncorrected,
                    corrected);
        EXPECT_GT(uncorrected, 0.5) << "mode " << mode;  // the distortion matters here
        EXPECT_LT(corrected, 0.02) << "mode " << mode;
        if (uOnly) {
            // The one-coordinate correction is Newton's method on the depth: one step takes the
            // error from tens of millimetres to about one (measured 1.0 and 0.7 mm), the default
            // second step to a few micrometres (1.7 and 1.1 µm): quadratic convergence.
            opt.projectorDistortionIterations = 1;
            const double onePass = maxError(Triangulator(cal, opt).triangulate(maps), t.xyz);
            std::printf("mode %d: one pass %.5f mm\n", mode, onePass);
            EXPECT_LT(onePass, 2.0) << "mode " << mode;
            EXPECT_LT(corrected, onePass / 100) << "mode " << mode;
        }
        if (vOnly) {
            // The row's plane starts further off (141 and 74 mm here), so vp takes two Newton
            // steps more: 28 and 8 mm after one, 1.1 and 0.1 mm after two, a few µm after the three
            // of iterations = 1 (2.0 and 0.5 µm) and single-precision round-off after the default
            // four (0.5 µm).
            opt.projectorDistortionIterations = 1;
            const double threeSteps = maxError(Triangulator(cal, opt).triangulate(maps), t.xyz);
            std::printf("mode %d: three steps %.5f mm\n", mode, threeSteps);
            EXPECT_LT(threeSteps, 0.01) << "mode " << mode;
            EXPECT_LT(corrected, 0.002) << "mode " << mode;
        }
    }
}

// With both directions, a pair (up, vp) off the epipolar line (e.g. vp unwrapped into the
// wrong period) is rejected instead of pulling the point off the surface.
// The same with a distorted projector and the correction on: the test is made on the
// undistorted pair.
TEST(Triangulator, BothDirectionsRejectPairsOffTheEpipolarLine) {
    for (const double k1 : {0.0, -0.1}) {
        CalibrationData cal = makeRig(0, k1);
        cal.Tp = {120, 60, 20};
        Truth t = planeTruth(cal, cv::Vec3d(0, 0, 1), 500);
        const cv::Rect wrong(200, 200, 40, 30), small(400, 300, 40, 30);
        t.maps.vp(wrong) += 50.f;   // a whole fringe period off
        t.maps.vp(small) += 0.5f;   // ordinary decoding noise
        TriangulatorOptions opt;
        opt.correctProjectorDistortion = k1 != 0.0;
        const PointCloud cloud = Triangulator(cal, opt).triangulate(t.maps);
        EXPECT_EQ(cv::countNonZero(cloud.xyz(wrong).reshape(1) == cloud.xyz(wrong).reshape(1)), 0) << k1;
        for (int y = small.y; y < small.br().y; ++y)
            for (int x = small.x; x < small.br().x; ++x) {
                const cv::Vec3f p = cloud.xyz.at<cv::Vec3f>(y, x);
                ASSERT_TRUE(std::isfinite(p[2])) << k1;
                EXPECT_NEAR(p[2], 500.0, 1.0) << k1;
            }
        EXPECT_EQ(cloud.countValid(), 640 * 480 - wrong.area()) << k1;
    }
}

TEST(Triangulator, MaskedAndBehindCameraPointsAreNaN) {
    const CalibrationData cal = makeRig(0, 0);
    Truth t = planeTruth(cal, cv::Vec3d(0, 0, 1), 400);
    t.maps.mask(cv::Rect(100, 100, 50, 50)).setTo(0);
    t.maps.up.at<float>(5, 5) = std::numeric_limits<float>::quiet_NaN();
    t.maps.vp.release();
    const PointCloud cloud = Triangulator(cal).triangulate(t.maps);
    EXPECT_TRUE(std::isnan(cloud.xyz.at<cv::Vec3f>(120, 120)[0]));
    EXPECT_TRUE(std::isnan(cloud.xyz.at<cv::Vec3f>(5, 5)[2]));
    EXPECT_EQ(cloud.countValid(), 640 * 480 - 2500 - 1);
}

TEST(Triangulator, FrameSizeMismatchIsAClearError) {
    const CalibrationData cal = makeRig(0, 0);
    DecodedMaps maps;
    maps.up = cv::Mat(240, 320, CV_32F, cv::Scalar(1));
    maps.mask = cv::Mat(240, 320, CV_8U, cv::Scalar(255));
    try {
        Triangulator(cal).triangulate(maps);
        FAIL() << "no exception";
    } catch (const FrameError& e) {
        EXPECT_NE(std::string(e.what()).find("320x240"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("640x480"), std::string::npos) << e.what();
    }
    DecodedMaps none;
    none.mask = cv::Mat(480, 640, CV_8U);
    EXPECT_THROW(Triangulator(cal).triangulate(none), FrameError);
}

}  // namespace
}  // namespace sl
