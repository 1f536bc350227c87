// Local homography / RBF mapping of camera points into the projector on synthetic up/vp maps
// generated from a known camera->projector homography.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/calibration/projector_mapping.h"
#include "core/error.h"

namespace sl {
namespace {

const cv::Matx33d kH(1.3, 0.05, 40, -0.03, 1.25, 25, 1e-5, -2e-5, 1);

cv::Point2f applyH(cv::Point2f p) {
    const cv::Vec3d q = kH * cv::Vec3d(p.x, p.y, 1);
    return {float(q[0] / q[2]), float(q[1] / q[2])};
}

DecodedMaps makeMaps(cv::Size size, double noise, double outlierFraction) {
    DecodedMaps m;
    m.up.create(size, CV_32F);
    m.vp.create(size, CV_32F);
    m.mask = cv::Mat(size, CV_8U, cv::Scalar(255));
    m.shading = cv::Mat(size, CV_8U, cv::Scalar(200));
    std::mt19937 rng(7);
    std::normal_distribution<float> n(0.f, float(noise));
    std::uniform_real_distribution<float> u(0.f, 1.f);
    for (int y = 0; y < size.height; ++y)
        for (int x = 0; x < size.width; ++x) {
            cv::Point2f p = applyH({float(x), float(y)});
            if (u(rng) < outlierFraction) p += cv::Point2f(30.f * (u(rng) - 0.5f), 30.f * (u(rng) - 0.5f));
            m.up.at<float>(y, x) = p.x + n(rng);
            m.vp.at<float>(y, x) = p.y + n(rng);
        }
    return m;
}

TEST(ProjectorMapping, LocalHomographyRecoversPoints) {
    const DecodedMaps m = makeMaps({200, 150}, 0.2, 0.03);
    const std::vector<cv::Point2f> pts = {{50.3f, 40.7f}, {100.5f, 75.25f}, {150.9f, 110.1f}};
    for (RobustFit f : {RobustFit::LMedS, RobustFit::Ransac}) {
        ProjectorMappingOptions o;
        o.robust = f;
        o.ransacThreshold = 1.0;
        o.minInlierFraction = 0.8;
        const auto out = mapToProjector(m, pts, o);
        ASSERT_EQ(out.size(), pts.size());
        for (size_t i = 0; i < pts.size(); ++i) {
            ASSERT_TRUE(out[i].has_value()) << toString(f) << " " << i;
            EXPECT_LT(cv::norm(*out[i] - applyH(pts[i])), 0.08) << toString(f) << " " << i;
        }
    }
}

// A point with an unusable neighbourhood is skipped and the others keep their own results at
// their own index (guards against spec §3.3 item 5: the shifted object-point index).
TEST(ProjectorMapping, SkippedPointDoesNotShiftOthers) {
    DecodedMaps m = makeMaps({200, 150}, 0.1, 0.0);
    m.mask(cv::Rect(80, 50, 40, 40)).setTo(0);
    const std::vector<cv::Point2f> pts = {{40.f, 30.f}, {100.f, 70.f}, {160.f, 120.f}};
    const auto out = mapToProjector(m, pts, {});
    ASSERT_EQ(out.size(), 3u);
    EXPECT_FALSE(out[1].has_value());
    ASSERT_TRUE(out[0] && out[2]);
    EXPECT_LT(cv::norm(*out[0] - applyH(pts[0])), 0.05);
    EXPECT_LT(cv::norm(*out[2] - applyH(pts[2])), 0.05);
}

// Windows at the image border are clipped (the original's inclusive bound read past the edge).
TEST(ProjectorMapping, BorderWindowsAreClipped) {
    const DecodedMaps m = makeMaps({120, 90}, 0.05, 0.0);
    const std::vector<cv::Point2f> pts = {{0.f, 0.f}, {119.f, 89.f}, {2.5f, 88.6f}, {-50.f, 10.f}};
    const auto out = mapToProjector(m, pts, {});
    for (size_t i = 0; i < 3; ++i) {
        ASSERT_TRUE(out[i].has_value()) << i;
        EXPECT_LT(cv::norm(*out[i] - applyH(pts[i])), 0.1) << i;
    }
    EXPECT_FALSE(out[3].has_value());  // window entirely outside: too few pixels
}

TEST(ProjectorMapping, RbfAlternative) {
    const DecodedMaps m = makeMaps({160, 120}, 0.1, 0.0);
    ProjectorMappingOptions o;
    o.method = ProjectorMappingMethod::Rbf;
    o.windowRadius = 6;
    const std::vector<cv::Point2f> pts = {{60.4f, 50.6f}, {90.f, 70.2f}};
    const auto out = mapToProjector(m, pts, o);
    for (size_t i = 0; i < pts.size(); ++i) {
        ASSERT_TRUE(out[i].has_value());
        EXPECT_LT(cv::norm(*out[i] - applyH(pts[i])), 0.1) << i;
    }
}

TEST(ProjectorMapping, NeedsBothDirections) {
    DecodedMaps m = makeMaps({40, 30}, 0, 0);
    m.vp.release();
    EXPECT_THROW(mapToProjector(m, {{10.f, 10.f}}, {}), CalibrationError);
    EXPECT_THROW(parseRobustFit("huber"), CalibrationError);
    EXPECT_EQ(parseMappingMethod("homographies"), ProjectorMappingMethod::LocalHomography);
}

}  // namespace
}  // namespace sl
