// The codec library's accuracy requirement: phase codecs with temporal unwrapping reach
// ≤ 0.1 mm RMS depth error on the default plane scene — the shipped default rig with its
// default noise looking at a fronto-parallel plane at 500 mm, albedo 0.7 (the scene of the
// "Plane at 500 mm" table in docs/accuracy.md). Codecs whose pattern design cannot reach it by
// physics are listed in docs/codecs.md ("Noise limits") with the reason and are not part of
// this test; their own bounds are in test_virtual_scanner.cpp.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "core/codec/codec.h"
#include "core/sim/virtual_scanner.h"
#include "core/triangulation/triangulator.h"

namespace sl::test {
namespace {

struct PlaneRig {
    sim::VirtualScanner scanner;
    Triangulator tri;
};

PlaneRig& planeRig() {
    static PlaneRig* r = [] {
        sim::VirtualRig vr = sim::VirtualRig::loadDefault();
        sim::Scene scene;
        scene.surfaces.push_back(sim::Surface::plane(sim::Pose{cv::Matx33d::eye(), {0, 0, 500}}, 0, 0,
                                                     sim::Albedo::uniform(0.7)));
        const CalibrationData cal = vr.calibration;
        TriangulatorOptions opt;
        opt.correctProjectorDistortion = true;
        return new PlaneRig{sim::VirtualScanner(std::move(vr), std::move(scene)), Triangulator(cal, opt)};
    }();
    return *r;
}

class DefaultPlaneTenthOfAMillimetre : public ::testing::TestWithParam<std::string> {};

TEST_P(DefaultPlaneTenthOfAMillimetre, DepthRmsAtMostATenthOfAMillimetre) {
    const std::string name = GetParam();
    PlaneRig& r = planeRig();
    const sim::GroundTruth& gt = r.scanner.groundTruth();
    const cv::Size screen = r.scanner.projectorSize();
    auto dec = CodecRegistry::instance().createDecoder(name, {screen.width, screen.height, CodecDir::Horizontal});
    const PointCloud cloud = r.tri.triangulate(dec->decode(r.scanner.renderSequence(name, CodecDir::Horizontal)));
    double ss = 0;
    long n = 0, lit = 0;
    for (int y = 0; y < gt.mask.rows; ++y)
        for (int x = 0; x < gt.mask.cols; ++x) {
            if (!gt.mask.at<uchar>(y, x)) continue;
            ++lit;
            const float z = cloud.xyz.at<cv::Vec3f>(y, x)[2];
            if (!std::isfinite(z)) continue;
            const double d = z - gt.depth.at<float>(y, x);
            ss += d * d;
            ++n;
        }
    ASSERT_GT(lit, 0);
    ASSERT_GT(n, lit * 0.95) << name << ": less than 95 % of the lit plane reconstructed";
    const double rms = std::sqrt(ss / n);
    std::printf("[ plane 500 mm ] %-22s depth rms %.4f mm, completeness %.1f %%\n", name.c_str(), rms,
                100.0 * n / lit);
    EXPECT_LE(rms, 0.1) << name;
}

INSTANTIATE_TEST_SUITE_P(Codecs, DefaultPlaneTenthOfAMillimetre,
                         ::testing::Values("PhaseShiftNStep", "PhaseShiftN", "PhaseShiftHeterodyne",
                                           "GrayCodePhaseShift", "GrayCodeInverse"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace sl::test
