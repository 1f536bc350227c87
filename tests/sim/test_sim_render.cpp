// Radiometry of the virtual scanner: pattern sampling, response, noise statistics,
// saturation, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "sim_test_helpers.h"

using namespace sl::sim;
using namespace sl::sim::test;

namespace {
VirtualRig linearRig() {
    VirtualRig rig = noiseFreeRig();
    rig.radiometry.ambient = 0;
    rig.radiometry.projector.blackLevel = 0;
    rig.radiometry.projector.gamma = 1;
    rig.radiometry.camera.blackLevelDn = 0;
    return rig;
}
}  // namespace

TEST(SimRender, FrameIsDeterministicForSeedAndFrameIndex) {
    VirtualRig rig = VirtualRig::loadDefault();
    ASSERT_TRUE(rig.radiometry.noise);
    const VirtualScanner a(rig, planeScene(500));
    const cv::Mat pat(1, 1, CV_8U, cv::Scalar(128));
    const cv::Mat f0 = a.render(pat, 0), f0b = a.render(pat, 0), f1 = a.render(pat, 1);
    EXPECT_EQ(cv::norm(f0, f0b, cv::NORM_INF), 0);
    EXPECT_GT(cv::norm(f0, f1, cv::NORM_L1), 0.3 * f0.total());  // a different realisation
    rig.radiometry.seed = 99;
    const VirtualScanner b(rig, planeScene(500));
    EXPECT_GT(cv::norm(f0, b.render(pat, 0), cv::NORM_L1), 0.3 * f0.total());
}

TEST(SimRender, BilinearPatternSamplingFollowsGroundTruthUp) {
    const VirtualScanner s(linearRig(), planeScene(520, 0.8));
    const GroundTruth& gt = s.groundTruth();
    const int W = s.projectorSize().width;
    // Ramp 0..255 over 256 columns, repeated: linear between pattern pixel centres.
    cv::Mat ramp(1, W, CV_8U);
    for (int c = 0; c < W; ++c) ramp.at<uchar>(c) = static_cast<uchar>(c % 256);
    const cv::Mat white = s.renderFlat(255), frame = s.render(ramp);
    int checked = 0;
    for (int y = 0; y < gt.up.rows; y += 7)
        for (int x = 0; x < gt.up.cols; x += 7) {
            if (!gt.mask.at<uchar>(y, x)) continue;
            const double u = gt.up.at<float>(y, x);
            const double frac = u - 256 * std::floor(u / 256);
            if (frac > 254.5 || frac < 0.5 || u < 1 || u > W - 2) continue;  // ramp wraps there
            const double whiteDn = white.at<uchar>(y, x);
            if (whiteDn >= 255) continue;
            // Without ambient and offsets, DN = white * p(u) / 255 up to two roundings.
            const double expected = whiteDn * frac / 255.0;
            ASSERT_NEAR(frame.at<uchar>(y, x), expected, 1.0 + 0.5 * frac / 255.0)
                << x << "," << y << " up " << u;
            ++checked;
        }
    EXPECT_GT(checked, 5000);
}

TEST(SimRender, GammaShapesTheResponse) {
    VirtualRig rig = linearRig();
    rig.radiometry.projector.gamma = 2.2;
    const VirtualScanner s(rig, planeScene(500));
    const cv::Mat white = s.renderFlat(255), half = s.renderFlat(128);
    const double ratio = cv::mean(half)[0] / cv::mean(white)[0];
    EXPECT_NEAR(ratio, std::pow(128 / 255.0, 2.2), 0.01);
}

TEST(SimRender, NoiseMatchesShotPlusReadModel) {
    VirtualRig rig = VirtualRig::loadDefault();
    rig.radiometry.camera.electronsPerDn = 20;
    rig.radiometry.camera.readNoiseDn = 1.5;
    rig.radiometry.camera.gainDb = 6;
    VirtualScanner s(rig, planeScene(600, 0.5));
    const cv::Mat pat(1, 1, CV_8U, cv::Scalar(150));
    const cv::Mat noisy = s.render(pat, 3);
    s.setNoise(false);
    const cv::Mat clean = s.render(pat, 3);
    // Centre region, away from saturation: compare the residual with the model.
    const cv::Rect roi(400, 300, 480, 400);
    cv::Mat diff;
    cv::subtract(noisy(roi), clean(roi), diff, cv::noArray(), CV_32F);
    cv::Scalar mean, sd;
    cv::meanStdDev(diff, mean, sd);
    const double g = std::pow(10.0, 6 / 20.0);
    const double S = (cv::mean(clean(roi))[0] - rig.radiometry.camera.blackLevelDn) / g;
    const double predicted = std::sqrt(g * g * S / 20 + 1.5 * 1.5);
    ASSERT_GT(S, 20);
    EXPECT_NEAR(mean[0], 0.0, 0.05);
    // The quantisation of both frames adds a little; 8 % covers it.
    EXPECT_NEAR(sd[0], predicted, 0.08 * predicted);
}

TEST(SimRender, SaturatesAt255AndBottomsAtBlackLevel) {
    VirtualRig rig = noiseFreeRig();
    rig.radiometry.camera.exposureMs = 500;
    VirtualScanner s(rig, planeScene(500));
    double mn, mx;
    cv::minMaxLoc(s.renderFlat(255), &mn, &mx, nullptr, nullptr, s.groundTruth().mask);
    EXPECT_EQ(mn, 255);
    rig.radiometry.camera.exposureMs = 1e-4;
    s.setRadiometry(rig.radiometry);
    cv::minMaxLoc(s.renderFlat(255), &mn, &mx);
    EXPECT_EQ(mn, rig.radiometry.camera.blackLevelDn);
    EXPECT_EQ(mx, rig.radiometry.camera.blackLevelDn);
}

TEST(SimRender, ShadowedPixelsSeeOnlyAmbient) {
    Scene sc = planeScene(650);
    sc.surfaces.push_back(Surface::sphere({50, 0, 420}, 40));
    const VirtualScanner s(noiseFreeRig(), sc);
    const cv::Mat white = s.renderFlat(255), black = s.renderFlat(0);
    const GroundTruth& gt = s.groundTruth();
    ASSERT_GT(count(gt.shadow), 1000);
    cv::Mat diff;
    cv::absdiff(white, black, diff);
    double mx;
    cv::minMaxLoc(diff, nullptr, &mx, nullptr, nullptr, gt.shadow);
    EXPECT_EQ(mx, 0);  // the projector does not reach shadowed pixels
    // ... and lit pixels do see it.
    EXPECT_GT(cv::mean(diff, gt.mask)[0], 50);
}

TEST(SimRender, DefocusLowersFineContrast) {
    VirtualRig rig = linearRig();
    const int W = rig.projectorSize().width;
    cv::Mat stripes(1, W, CV_8U);
    for (int c = 0; c < W; ++c) stripes.at<uchar>(c) = (c / 2) % 2 ? 255 : 0;
    VirtualScanner sharp(rig, planeScene(500));
    rig.radiometry.camera.defocusSigmaPx = 2.0;
    VirtualScanner blurred(rig, planeScene(500));
    const cv::Rect roi(500, 400, 200, 200);
    cv::Scalar m1, s1, m2, s2;
    cv::meanStdDev(sharp.render(stripes)(roi), m1, s1);
    cv::meanStdDev(blurred.render(stripes)(roi), m2, s2);
    EXPECT_NEAR(m1[0], m2[0], 2.0);  // blur keeps the energy
    EXPECT_LT(s2[0], 0.3 * s1[0]);
}

TEST(SimRender, AcceptsTiledAndColourPatterns) {
    const VirtualScanner s(noiseFreeRig(), planeScene(500));
    const cv::Size screen = s.projectorSize();
    cv::Mat row(1, screen.width, CV_8U);
    for (int c = 0; c < screen.width; ++c) row.at<uchar>(c) = static_cast<uchar>(c % 200);
    cv::Mat full;
    cv::repeat(row, screen.height, 1, full);
    cv::Mat colour;
    cv::cvtColor(full, colour, cv::COLOR_GRAY2BGR);
    const cv::Mat a = s.render(row), b = s.render(full), c = s.render(colour);
    EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0);
    EXPECT_EQ(cv::norm(a, c, cv::NORM_INF), 0);
    EXPECT_THROW(s.render(cv::Mat()), sl::FrameError);
    EXPECT_THROW(s.render(cv::Mat(4, 4, CV_32F, cv::Scalar(0))), sl::FrameError);
}
