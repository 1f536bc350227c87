// The shipped example captures (../shared/data/slstudio-example or $SLSTUDIO_DATA): skull_2x3
// and skull_gray reconstructed with the shipped calibration.
#include <cmath>

#include <gtest/gtest.h>

#include "core/calibration/calibration_data.h"
#include "core/codec/codec.h"
#include "core/io/frame_sequence_io.h"
#include "core/triangulation/triangulator.h"
#include "support/test_support.h"

namespace sl {
namespace {

DecodedMaps decodeExample(const std::string& folder, const std::string& codec,
                          const CalibrationData& cal) {
    const FrameSequence frames = readFrameSequence(test::examplePath(folder));
    auto dec = CodecRegistry::instance().createDecoder(
        codec, {cal.screenResX, cal.screenResY, CodecDir::Horizontal});
    return dec->decode(frames);
}

TEST(RealData, Skull2x3PointMatchesReference) {
    SL_REQUIRE_EXAMPLE_DATA();
    const CalibrationData cal = CalibrationData::load(test::examplePath("calibration/calibration.xml"));
    const DecodedMaps maps = decodeExample("skull_2x3", "PhaseShift2x3", cal);
    const PointCloud cloud = Triangulator(cal).triangulate(maps);
    // Reference point from an independent reconstruction (spec §2.2), in mm.
    const cv::Vec3f p = cloud.xyz.at<cv::Vec3f>(500, 1300);
    ASSERT_TRUE(std::isfinite(p[2]));
    EXPECT_LT(cv::norm(cv::Vec3d(p[0], p[1], p[2]) - cv::Vec3d(88.0, -33.8, 422.3)), 1.0)
        << p[0] << " " << p[1] << " " << p[2];
    // Depth range of the skull scene: roughly 300-560 mm, and a substantial cloud.
    std::vector<float> z;
    for (int y = 0; y < cloud.xyz.rows; ++y)
        for (int x = 0; x < cloud.xyz.cols; ++x) {
            const float d = cloud.xyz.at<cv::Vec3f>(y, x)[2];
            if (std::isfinite(d)) z.push_back(d);
        }
    ASSERT_GT(z.size(), 200000u);
    std::sort(z.begin(), z.end());
    EXPECT_GT(z[z.size() / 1000], 300.f);
    EXPECT_LT(z[z.size() - 1 - z.size() / 1000], 560.f);
}

TEST(RealData, GrayCodeAgreesWithPhaseShift) {
    SL_REQUIRE_EXAMPLE_DATA();
    const CalibrationData cal = CalibrationData::load(test::examplePath("calibration/calibration.xml"));
    const DecodedMaps ps = decodeExample("skull_2x3", "PhaseShift2x3", cal);
    const DecodedMaps gc = decodeExample("skull_gray", "GrayCode", cal);
    int both = 0, close = 0;
    for (int y = 0; y < ps.up.rows; ++y)
        for (int x = 0; x < ps.up.cols; ++x)
            if (ps.mask.at<uchar>(y, x) && gc.mask.at<uchar>(y, x)) {
                ++both;
                close += std::fabs(ps.up.at<float>(y, x) - gc.up.at<float>(y, x)) <= 2.f;
            }
    ASSERT_GT(both, 200000);
    EXPECT_GE(static_cast<double>(close) / both, 0.95) << close << " of " << both;
}

}  // namespace
}  // namespace sl
