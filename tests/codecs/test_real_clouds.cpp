// Real example captures: the skull scanned with PhaseShift2x3 and with GrayCode (same pose,
// spec §4.2), each reconstructed with the shipped calibration. The two clouds must agree:
// median point distance <= 0.5 mm where both are valid.
#include <algorithm>
#include <cmath>

#include "core/calibration/calibration_data.h"
#include "core/codec/codec.h"
#include "core/io/frame_sequence_io.h"
#include "core/triangulation/triangulator.h"
#include "support/test_support.h"
#include <cstdio>

namespace sl::test {
namespace {

PointCloud reconstruct(const std::string& folder, const std::string& codec, const Triangulator& tri,
                       const CalibrationData& cal) {
    const FrameSequence f = readFrameSequence(examplePath(folder));
    auto dec = CodecRegistry::instance().createDecoder(
        codec, {cal.screenResX, cal.screenResY, CodecDir::Horizontal});
    return tri.triangulate(dec->decode(f));
}

TEST(RealClouds, Skull2x3AndGrayCodeCloudsAgree) {
    SL_REQUIRE_EXAMPLE_DATA();
    const CalibrationData cal = CalibrationData::load(examplePath("calibration/calibration.xml"));
    const Triangulator tri(cal);
    const PointCloud a = reconstruct("skull_2x3", "PhaseShift2x3", tri, cal);
    const PointCloud b = reconstruct("skull_gray", "GrayCode", tri, cal);
    std::vector<float> d;
    for (int y = 0; y < a.xyz.rows; ++y)
        for (int x = 0; x < a.xyz.cols; ++x) {
            const cv::Vec3f p = a.xyz.at<cv::Vec3f>(y, x), q = b.xyz.at<cv::Vec3f>(y, x);
            if (std::isfinite(p[2]) && std::isfinite(q[2])) d.push_back(static_cast<float>(cv::norm(p - q)));
        }
    ASSERT_GT(d.size(), 200000u) << "too few pixels valid in both clouds";
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    const float median = d[d.size() / 2];
    std::printf("[ real data ] skull_2x3 vs skull_gray: %zu common points, median distance %.3f mm\n",
                d.size(), median);
    EXPECT_LE(median, 0.5f);
}

}  // namespace
}  // namespace sl::test
