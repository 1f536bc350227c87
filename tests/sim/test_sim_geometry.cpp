// Geometry of the virtual scanner: lens model, ground-truth reprojection into camera and
// projector (checked with OpenCV's independent projectPoints), exact projector shadows.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "sim_test_helpers.h"

using namespace sl::sim;
using namespace sl::sim::test;

namespace {

// Projects every finite ground-truth point of `gt` with OpenCV and returns the largest
// deviation from the pixel centre (camera) and from up/vp (projector).
void reprojectionErrors(const VirtualRig& rig, const GroundTruth& gt, double& camErr,
                        double& projErr, int& checked) {
    const sl::CalibrationData& c = rig.calibration;
    std::vector<cv::Point3d> pts;
    std::vector<cv::Point2d> pix, uv;
    for (int y = 0; y < gt.xyz.rows; y += 3)
        for (int x = 0; x < gt.xyz.cols; x += 3) {
            if (!gt.mask.at<uchar>(y, x)) continue;
            const cv::Vec3f p = gt.xyz.at<cv::Vec3f>(y, x);
            pts.emplace_back(p[0], p[1], p[2]);
            pix.emplace_back(x, y);
            uv.emplace_back(gt.up.at<float>(y, x), gt.vp.at<float>(y, x));
        }
    checked = static_cast<int>(pts.size());
    std::vector<cv::Point2d> cam, proj;
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(c.Kc), cv::Mat(c.kc),
                      cam);
    cv::Vec3d rvec;
    cv::Rodrigues(cv::Mat(c.Rp), rvec);
    // projectPoints wants a rotation vector; Rp is orthonormal only to float precision, so
    // project with the exact matrix ourselves for the rotation and let OpenCV do the lens.
    std::vector<cv::Point3d> inProj;
    for (const auto& p : pts) {
        const cv::Vec3d q = c.Rp * cv::Vec3d(p.x, p.y, p.z) + c.Tp;
        inProj.emplace_back(q[0], q[1], q[2]);
    }
    cv::projectPoints(inProj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(c.Kp), cv::Mat(c.kp),
                      proj);
    camErr = projErr = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
        camErr = std::max(camErr, cv::norm(cam[i] - pix[i]));
        projErr = std::max(projErr, cv::norm(proj[i] - uv[i]));
    }
}

}  // namespace

TEST(SimLens, DistortionRoundTripMatchesOpenCv) {
    const Distortion k(-0.25, 0.12, 0.001, -0.0015, 0.02);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-0.45, 0.45);
    std::vector<cv::Point3d> pts;
    std::vector<cv::Point2d> ours;
    for (int i = 0; i < 500; ++i) {
        const cv::Point2d x(u(rng), u(rng));
        const cv::Point2d d = distortNormalized(k, x);
        cv::Point2d back;
        ASSERT_TRUE(undistortNormalized(k, d, back));
        EXPECT_NEAR(back.x, x.x, 1e-12);
        EXPECT_NEAR(back.y, x.y, 1e-12);
        pts.emplace_back(x.x, x.y, 1.0);
        ours.push_back(d);
    }
    std::vector<cv::Point2d> cvd;
    cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(cv::Matx33d::eye()),
                      cv::Mat(k), cvd);
    for (size_t i = 0; i < pts.size(); ++i) EXPECT_LT(cv::norm(cvd[i] - ours[i]), 1e-12);
}

TEST(SimGeometry, DefaultSceneGroundTruthReprojectsWithinMilliPixel) {
    const VirtualScanner scanner = VirtualScanner::loadDefault();
    const GroundTruth& gt = scanner.groundTruth();
    ASSERT_EQ(gt.xyz.size(), scanner.cameraSize());
    // The default scene fills most of the frame and most of it is lit.
    EXPECT_GT(gt.countValid(), 0.5 * gt.xyz.total());
    EXPECT_GT(count(gt.shadow), 1000);  // the objects cast shadows on the wall
    double camErr, projErr;
    int n;
    reprojectionErrors(scanner.rig(), gt, camErr, projErr, n);
    EXPECT_GT(n, 50000);
    EXPECT_LT(camErr, 1e-3);
    EXPECT_LT(projErr, 1e-3);
}

TEST(SimGeometry, StrongDistortionRaysStayOnTheRawGrid) {
    VirtualRig rig = noiseFreeRig();
    rig.calibration.kc = {-0.3, 0.1, 0.0005, 0.0005, 0};
    const VirtualScanner scanner(rig, planeScene(500));
    double camErr, projErr;
    int n;
    reprojectionErrors(rig, scanner.groundTruth(), camErr, projErr, n);
    EXPECT_GT(n, 50000);
    EXPECT_LT(camErr, 1e-3);
    EXPECT_LT(projErr, 1e-3);
}

TEST(SimGeometry, FrontoParallelPlaneHasExactDepth) {
    const VirtualScanner scanner(noiseFreeRig(), planeScene(500));
    const GroundTruth& gt = scanner.groundTruth();
    int finite = 0;
    double maxDev = 0;
    for (int y = 0; y < gt.depth.rows; ++y)
        for (int x = 0; x < gt.depth.cols; ++x) {
            const float z = gt.depth.at<float>(y, x);
            if (!std::isfinite(z)) continue;
            ++finite;
            maxDev = std::max(maxDev, std::abs(z - 500.0));
        }
    EXPECT_EQ(finite, static_cast<int>(gt.depth.total()));  // an unbounded plane fills the view
    EXPECT_LT(maxDev, 1e-4);
}

TEST(SimGeometry, SpherePointsLieOnTheSphere) {
    Scene s;
    const cv::Vec3d c(20, -10, 480);
    s.surfaces.push_back(Surface::sphere(c, 60));
    const VirtualScanner scanner(noiseFreeRig(), s);
    const GroundTruth& gt = scanner.groundTruth();
    int hits = 0;
    for (int y = 0; y < gt.xyz.rows; ++y)
        for (int x = 0; x < gt.xyz.cols; ++x) {
            const cv::Vec3f p = gt.xyz.at<cv::Vec3f>(y, x);
            if (!std::isfinite(p[0])) continue;
            ++hits;
            ASSERT_NEAR(cv::norm(cv::Vec3d(p[0], p[1], p[2]) - c), 60.0, 1e-3);
        }
    // Expected disc area: pi * (f r / z)^2 pixels, roughly.
    const double expected = CV_PI * std::pow(1800.0 * 60 / 480, 2);
    EXPECT_NEAR(hits, expected, 0.1 * expected);
}

// A sphere between a wall and the projector: a pixel on the wall is shadowed exactly when the
// segment from its point to the projector centre passes through the sphere; a pixel on the
// sphere is shadowed exactly when it faces away from the projector.
TEST(SimGeometry, ProjectorShadowsAreExactlyTheConstructedOnes) {
    const VirtualRig rig = noiseFreeRig();
    const cv::Vec3d centre(40, 0, 430), C = rig.projectorCentre();
    const double r = 35;
    Scene s;
    s.surfaces.push_back(Surface::plane(Pose{cv::Matx33d::eye(), {0, 0, 600}}, 220, 180));
    s.surfaces.push_back(Surface::sphere(centre, r));
    const VirtualScanner scanner(rig, s);
    const GroundTruth& gt = scanner.groundTruth();
    const sl::CalibrationData& cal = rig.calibration;
    // Project every hit point into the projector with OpenCV, in one call.
    std::vector<cv::Point3d> inProj;
    std::vector<cv::Point> pix;
    for (int y = 0; y < gt.xyz.rows; ++y)
        for (int x = 0; x < gt.xyz.cols; ++x) {
            if (gt.surface.at<int>(y, x) < 0) {
                ASSERT_EQ(gt.shadow.at<uchar>(y, x), 0);
                ASSERT_EQ(gt.mask.at<uchar>(y, x), 0);
                continue;
            }
            const cv::Vec3f pf = gt.xyz.at<cv::Vec3f>(y, x);
            const cv::Vec3d q = cal.Rp * cv::Vec3d(pf[0], pf[1], pf[2]) + cal.Tp;
            inProj.emplace_back(q[0], q[1], q[2]);
            pix.emplace_back(x, y);
        }
    std::vector<cv::Point2d> uvs;
    cv::projectPoints(inProj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(cal.Kp),
                      cv::Mat(cal.kp), uvs);
    int wallShadow = 0, sphereShadow = 0, compared = 0, skipped = 0;
    for (size_t i = 0; i < pix.size(); ++i) {
        const int x = pix[i].x, y = pix[i].y;
        const int surf = gt.surface.at<int>(y, x);
        const cv::Vec3f pf = gt.xyz.at<cv::Vec3f>(y, x);
        const cv::Vec3d X(pf[0], pf[1], pf[2]);
        const cv::Point2d uv = uvs[i];
        // Outside the projector image counts as unlit too; stay clear of its border by a hair.
        const double m = 1e-3;
        if (std::abs(uv.x + 0.5) < m || std::abs(uv.x - (cal.screenResX - 0.5)) < m ||
            std::abs(uv.y + 0.5) < m || std::abs(uv.y - (cal.screenResY - 0.5)) < m) {
            ++skipped;
            continue;
        }
        const bool inside = uv.x >= -0.5 && uv.x <= cal.screenResX - 0.5 && uv.y >= -0.5 &&
                            uv.y <= cal.screenResY - 0.5;
        bool shadow;
        if (surf == 0) {
            // Distance from the sphere centre to the segment X -> C.
            const cv::Vec3d d = C - X;
            const double t = std::clamp((centre - X).dot(d) / d.dot(d), 0.0, 1.0);
            const double dist = cv::norm(X + t * d - centre);
            if (std::abs(dist - r) < 1e-4) {
                ++skipped;
                continue;
            }
            shadow = dist < r;
            wallShadow += shadow;
        } else {
            const cv::Vec3d n = cv::normalize(X - centre);
            const double cosI = n.dot(cv::normalize(C - X));
            if (std::abs(cosI) < 1e-6) {
                ++skipped;
                continue;
            }
            shadow = cosI < 0;
            sphereShadow += shadow;
        }
        shadow = shadow || !inside;
        ++compared;
        ASSERT_EQ(gt.shadow.at<uchar>(y, x) != 0, shadow) << "pixel " << x << "," << y;
        ASSERT_EQ(gt.mask.at<uchar>(y, x) != 0, !shadow) << "pixel " << x << "," << y;
    }
    EXPECT_GT(wallShadow, 2000);
    EXPECT_GT(sphereShadow, 500);
    EXPECT_LT(skipped, 50);
    EXPECT_GT(compared, 100000);
}

// Calibration targets: the rendered checkerboard's detected corners match the ground-truth
// corner positions projected through the camera model.
TEST(SimGeometry, CheckerboardCornersMatchGroundTruth) {
    VirtualRig rig = noiseFreeRig();
    // A little optical blur, as any real lens has: gradient-based corner refinement is biased
    // ("pixel locking", ~0.1 px) on perfectly sharp box-filtered edges.
    rig.radiometry.camera.defocusSigmaPx = 1.0;
    const int rows = 9, cols = 13;
    const double square = 10;
    const Pose pose = Pose::fromRodrigues({0.15, -0.25, 0.05}, {-60, -40, 450});
    Scene s;
    s.surfaces.push_back(makeCheckerboard(rows, cols, square, pose));
    const VirtualScanner scanner(rig, s);
    const cv::Mat white = scanner.renderFlat(255);
    std::vector<cv::Point2f> corners;
    ASSERT_TRUE(cv::findChessboardCorners(white, cv::Size(cols, rows), corners));
    cv::cornerSubPix(white, corners, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
    const std::vector<cv::Point3d> truth = targetPoints(rows, cols, square, pose);
    ASSERT_EQ(corners.size(), truth.size());
    // The detector may start at either end of the board; align by the first corner.
    std::vector<cv::Point2d> proj;
    for (const auto& X : truth) {
        cv::Point2d p;
        ASSERT_TRUE(scanner.cameraPixel({X.x, X.y, X.z}, p));
        proj.push_back(p);
    }
    if (cv::norm(cv::Point2d(corners.front()) - proj.front()) >
        cv::norm(cv::Point2d(corners.front()) - proj.back()))
        std::reverse(corners.begin(), corners.end());
    double sum = 0;
    for (size_t i = 0; i < corners.size(); ++i) {
        const double e = cv::norm(cv::Point2d(corners[i]) - proj[i]);
        sum += e * e;
        EXPECT_LT(e, 0.3) << "corner " << i;
    }
    EXPECT_LT(std::sqrt(sum / corners.size()), 0.1);
}
