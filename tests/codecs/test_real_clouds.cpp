// Real example captures: the skull scanned with PhaseShift2x3 and with GrayCode (same pose,
// spec §4.2), each reconstructed with the shipped calibration. The two clouds must agree:
// median point distance <= 0.5 mm where both are valid. And every horizontal codec must follow
// the capture's geometry: its frames rendered through the skull's decoded columns.
#include <algorithm>
#include <cmath>
#include <map>

#include <opencv2/imgproc.hpp>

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

// Every shipped codec, decoded from its own patterns rendered through the real capture's geometry:
// each camera pixel of skull_2x3 sees the projector column its PhaseShift2x3 decode gives, with
// a gain from its measured amplitude (dark background and shadows stay dark), an ambient of 8
// grey levels and 1.5 grey levels of Gaussian noise. This is the scene of the real captures the
// original's patterns were made for: depth edges, albedo from 0 to full, a curved surface.
// Compared with the columns that made the frames, over the pixels both decode:
// * coverage: the codec decodes at least 95 % of those pixels (PhaseShift3Unwrap 90 %: its fill
//   stops at steps above π/4; PhaseShiftDescatter 60 %: a single axis leaves the 2-D pattern's
//   acos branch ambiguous on part of the pixels, which it masks);
// * no period errors: at most 0.5 % (Descatter 1 %) off by more than a quarter of the finest
//   period (at least 4 px);
// * noise-limited precision: the median error at most 1 % of the finest period (the phase noise
//   here is near 0.5 %). FastRatio, an intensity ramp, at most 2.5 % of the width; the Gray
//   codes at most 1 px (GrayCode's bit 0 is never projected, spec §1.14) and 0.5 px
//   (GrayCodeInverse's sub-pixel edges).
TEST(RealGeometry, EveryCodecFollowsTheSkullCapture) {
    SL_REQUIRE_EXAMPLE_DATA();
    const int W = 1824, H = 1140;
    const CodecParams params{W, H, CodecDir::Horizontal};
    const DecodedMaps truth = CodecRegistry::instance().createDecoder("PhaseShift2x3", params)->decode(
        readFrameSequence(examplePath("skull_2x3")));
    const int w = truth.up.cols, h = truth.up.rows;
    cv::Mat mapx = truth.up.clone(), mapy(h, w, CV_32F), gain(h, w, CV_32F);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const bool ok = truth.mask.at<uchar>(y, x) != 0;
            mapy.at<float>(y, x) = static_cast<float>(y) * H / h;
            // shading = 3B (spec §1.9); the pattern's amplitude is half its 255 range.
            gain.at<float>(y, x) = ok ? std::min(1.0f, truth.shading.at<uchar>(y, x) / 3.0f * 3.2f / 255.0f) : 0.02f;
            if (!ok) mapx.at<float>(y, x) = W / 2.0f;
        }
    struct Expect {
        double finestPeriod, coverage, grossShare, median;  // median: px
    };
    const double ph = 0.01;  // median bound of the phase codecs, in periods
    const std::map<std::string, Expect> codecs = {
        {"PhaseShift2x3", {W / 16.0, 0.95, 0.005, ph * W / 16.0}},
        {"PhaseShift3", {W, 0.95, 0.005, ph * W}},
        {"PhaseShift4", {W, 0.95, 0.005, ph * W}},
        {"PhaseShift3FastWrap", {W, 0.95, 0.005, ph * W}},
        {"PhaseShift2p1", {W, 0.95, 0.005, ph * W}},
        {"FastRatio", {W, 0.95, 0.005, 0.025 * W}},
        {"PhaseShift3Unwrap", {W / 4.0, 0.90, 0.005, ph * W / 4.0}},
        {"PhaseShiftNStep", {W / 24.0, 0.95, 0.005, ph * W / 24.0}},
        {"PhaseShiftDescatter", {W / 16.0, 0.60, 0.01, ph * W / 16.0}},
        {"PhaseShiftModulated", {W / 24.0, 0.95, 0.005, ph * W / 24.0}},
        {"PhaseShiftMicro", {70.0, 0.95, 0.005, ph * 70.0}},
        {"GrayCode", {2.0, 0.95, 0.005, 1.0}},
        {"GrayCodeInverse", {1.0, 0.95, 0.005, 0.5}},
        {"GrayCodePhaseShift", {W / 32.0, 0.95, 0.005, ph * W / 32.0}},
        {"PhaseShiftHeterodyne", {W / 70.0, 0.95, 0.005, ph * W / 70.0}},
        {"PhaseShiftN", {W / 32.0, 0.95, 0.005, ph * W / 32.0}},
    };
    for (const auto& [name, e] : codecs) {
        auto enc = CodecRegistry::instance().createEncoder(name, params);
        auto dec = CodecRegistry::instance().createDecoder(name, params);
        cv::RNG rng(7);
        FrameSequence frames;
        for (int k = 0; k < enc->numPatterns(); ++k) {
            cv::Mat pattern, seen, noise(h, w, CV_32F), frame;
            enc->fullPattern(k).convertTo(pattern, CV_32F);
            cv::remap(pattern, seen, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
            rng.fill(noise, cv::RNG::NORMAL, 0, 1.5);
            cv::Mat v = 8.0f + seen.mul(gain) + noise;
            v.convertTo(frame, CV_8U);
            frames.push_back(frame);
        }
        const DecodedMaps got = dec->decode(frames);
        const double grossAt = std::max(4.0, e.finestPeriod / 4);
        long lit = 0, gross = 0;
        std::vector<float> err;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                if (!truth.mask.at<uchar>(y, x)) continue;
                ++lit;
                if (!got.mask.at<uchar>(y, x)) continue;
                const float d = std::abs(got.up.at<float>(y, x) - truth.up.at<float>(y, x));
                err.push_back(d);
                gross += d > grossAt;
            }
        ASSERT_FALSE(err.empty()) << name << " decoded nothing";
        std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
        const double coverage = double(err.size()) / lit, share = double(gross) / err.size();
        const double median = err[err.size() / 2];
        std::printf("[ real geometry ] %-20s coverage %.3f, median error %.3f px, beyond %.0f px %.4f\n",
                    name.c_str(), coverage, median, grossAt, share);
        EXPECT_GE(coverage, e.coverage) << name;
        EXPECT_LE(share, e.grossShare) << name << ": period errors";
        EXPECT_LE(median, e.median) << name;
    }
}

}  // namespace
}  // namespace sl::test
