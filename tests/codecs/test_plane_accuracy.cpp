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
#include "plane_rig.h"

namespace sl::test {
namespace {

PlaneRig& planeRig() {
    static PlaneRig* r = makePlaneRig(500);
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
    const DepthError e = depthError(cloud, gt);
    ASSERT_GT(e.lit, 0);
    ASSERT_GT(e.completeness(), 0.95) << name << ": less than 95 % of the lit plane reconstructed";
    std::printf("[ plane 500 mm ] %-22s depth rms %.4f mm, completeness %.1f %%\n", name.c_str(), e.rmsMm,
                100.0 * e.completeness());
    EXPECT_LE(e.rmsMm, 0.1) << name;
}

INSTANTIATE_TEST_SUITE_P(Codecs, DefaultPlaneTenthOfAMillimetre,
                         ::testing::Values("PhaseShiftNStep", "PhaseShiftN", "PhaseShiftHeterodyne",
                                           "GrayCodePhaseShift", "GrayCodeInverse"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace sl::test
