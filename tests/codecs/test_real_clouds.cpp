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
#include "core/codec/phase_ripple.h"
#include "core/codec/phase_tools.h"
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

// skull_3ps, the held-back PhaseShift3 capture, is byte-identical to frames 3-5 of skull_2x3
// (spec §4.2), and PhaseShift3FastWrap's patterns are the same up to rounding. So both decoders
// must reproduce the skull from those three real frames alone: the one-period phase against the
// 2x3 decode's columns (median within 0.5 % of the width, i.e. 9 px at 1824, nothing beyond a
// tenth of the width but the wrap at the screen's edge, median signed difference within 0.1 %),
// and the cloud against the 2x3 cloud. Measured: median |Δu| 6.6 px (signed −0.04 px), the
// camera noise through one 1824 px period; point distance 2.9 mm.
TEST(RealClouds, Skull3psFromThe2x3CueFramesFollowsThe2x3Decode) {
    SL_REQUIRE_EXAMPLE_DATA();
    const CalibrationData cal = CalibrationData::load(examplePath("calibration/calibration.xml"));
    const Triangulator tri(cal);
    const CodecParams params{cal.screenResX, cal.screenResY, CodecDir::Horizontal};
    const FrameSequence all = readFrameSequence(examplePath("skull_2x3"));
    ASSERT_EQ(all.size(), 6u);
    const FrameSequence three(all.begin() + 3, all.end());
    const DecodedMaps ref = CodecRegistry::instance().createDecoder("PhaseShift2x3", params)->decode(all);
    const PointCloud refCloud = tri.triangulate(ref);
    const double W = cal.screenResX;
    for (const std::string name : {"PhaseShift3", "PhaseShift3FastWrap"}) {
        const DecodedMaps got = CodecRegistry::instance().createDecoder(name, params)->decode(three);
        const PointCloud cloud = tri.triangulate(got);
        std::vector<float> du, ds, dp;
        long refValid = 0, gross = 0;
        for (int y = 0; y < ref.up.rows; ++y)
            for (int x = 0; x < ref.up.cols; ++x) {
                if (!ref.mask.at<uchar>(y, x)) continue;
                ++refValid;
                if (!got.mask.at<uchar>(y, x)) continue;
                const float d = std::abs(got.up.at<float>(y, x) - ref.up.at<float>(y, x));
                du.push_back(d);
                ds.push_back(got.up.at<float>(y, x) - ref.up.at<float>(y, x));
                gross += d > 0.1 * W;
                const cv::Vec3f p = cloud.xyz.at<cv::Vec3f>(y, x), q = refCloud.xyz.at<cv::Vec3f>(y, x);
                if (std::isfinite(p[2]) && std::isfinite(q[2])) dp.push_back(static_cast<float>(cv::norm(p - q)));
            }
        ASSERT_FALSE(du.empty()) << name << " decoded nothing";
        ASSERT_FALSE(dp.empty()) << name << " triangulated nothing";
        std::nth_element(du.begin(), du.begin() + du.size() / 2, du.end());
        std::nth_element(dp.begin(), dp.begin() + dp.size() / 2, dp.end());
        std::nth_element(ds.begin(), ds.begin() + ds.size() / 2, ds.end());
        const double coverage = double(du.size()) / refValid, share = double(gross) / du.size();
        std::printf("[ real data ] skull_3ps %-20s coverage %.3f, median |dup| %.2f px (signed %+.2f), beyond %.0f px %.5f, "
                    "median point distance %.3f mm\n",
                    name.c_str(), coverage, du[du.size() / 2], ds[ds.size() / 2], 0.1 * W, share, dp[dp.size() / 2]);
        EXPECT_GE(coverage, 0.95) << name;
        EXPECT_LE(du[du.size() / 2], 0.005 * W) << name;
        EXPECT_LE(std::abs(ds[ds.size() / 2]), 0.001 * W) << name << ": biased columns";
        // About 0.44 mm of depth per projector column on the skull: the 9 px bound is 4 mm.
        EXPECT_LE(dp[dp.size() / 2], 4.0) << name << ": cloud";
        EXPECT_LE(share, 0.002) << name;
    }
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
// The real skull capture's geometry: for each camera pixel the projector column it sees (the
// skull_2x3 decode) and its gain (from the shading); pixels outside the decode mask see a dim
// mid-screen column.
struct SkullGeometry {
    DecodedMaps truth;
    cv::Mat mapx, mapy, gain;
};

SkullGeometry skullGeometry(int W, int H) {
    SkullGeometry g;
    const CodecParams params{W, H, CodecDir::Horizontal};
    g.truth = CodecRegistry::instance().createDecoder("PhaseShift2x3", params)->decode(
        readFrameSequence(examplePath("skull_2x3")));
    const int w = g.truth.up.cols, h = g.truth.up.rows;
    g.mapx = g.truth.up.clone();
    g.mapy.create(h, w, CV_32F);
    g.gain.create(h, w, CV_32F);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const bool ok = g.truth.mask.at<uchar>(y, x) != 0;
            g.mapy.at<float>(y, x) = static_cast<float>(y) * H / h;
            // shading = 3B (spec §1.9); the pattern's amplitude is half its 255 range.
            g.gain.at<float>(y, x) =
                ok ? std::min(1.0f, g.truth.shading.at<uchar>(y, x) / 3.0f * 3.2f / 255.0f) : 0.02f;
            if (!ok) g.mapx.at<float>(y, x) = W / 2.0f;
        }
    return g;
}

struct GeometryExpect {
    double finestPeriod, coverage, grossShare, median;  // median: px
};

// Renders every listed codec's patterns through the geometry (projector response v^gamma,
// ambient 8, 1.5 grey levels of noise), decodes them and checks coverage of the lit pixels, the
// share of errors beyond a quarter of the finest period (at least 4 px) and the median error.
void checkCodecsThrough(const SkullGeometry& g, int W, int H, double gamma,
                        const std::map<std::string, GeometryExpect>& codecs) {
    const CodecParams params{W, H, CodecDir::Horizontal};
    const int w = g.truth.up.cols, h = g.truth.up.rows;
    for (const auto& [name, e] : codecs) {
        auto enc = CodecRegistry::instance().createEncoder(name, params);
        auto dec = CodecRegistry::instance().createDecoder(name, params);
        cv::RNG rng(7);
        FrameSequence frames;
        for (int k = 0; k < enc->numPatterns(); ++k) {
            cv::Mat pattern, seen, noise(h, w, CV_32F), frame;
            enc->fullPattern(k).convertTo(pattern, CV_32F, 1.0 / 255);
            if (gamma != 1.0) cv::pow(pattern, gamma, pattern);
            pattern *= 255.0f;
            cv::remap(pattern, seen, g.mapx, g.mapy, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
            rng.fill(noise, cv::RNG::NORMAL, 0, 1.5);
            cv::Mat v = 8.0f + seen.mul(g.gain) + noise;
            v.convertTo(frame, CV_8U);
            frames.push_back(frame);
        }
        const DecodedMaps got = dec->decode(frames);
        const double grossAt = std::max(4.0, e.finestPeriod / 4);
        long lit = 0, gross = 0;
        std::vector<float> err;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                if (!g.truth.mask.at<uchar>(y, x)) continue;
                ++lit;
                if (!got.mask.at<uchar>(y, x)) continue;
                const float d = std::abs(got.up.at<float>(y, x) - g.truth.up.at<float>(y, x));
                err.push_back(d);
                gross += d > grossAt;
            }
        ASSERT_FALSE(err.empty()) << name << " decoded nothing";
        std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
        const double coverage = double(err.size()) / lit, share = double(gross) / err.size();
        const double median = err[err.size() / 2];
        std::printf("[ real geometry ] gamma %.1f %-20s coverage %.3f, median error %.3f px, beyond %.0f px %.4f\n",
                    gamma, name.c_str(), coverage, median, grossAt, share);
        EXPECT_GE(coverage, e.coverage) << name;
        EXPECT_LE(share, e.grossShare) << name << ": period errors";
        EXPECT_LE(median, e.median) << name;
    }
}

TEST(RealGeometry, EveryCodecFollowsTheSkullCapture) {
    SL_REQUIRE_EXAMPLE_DATA();
    const int W = 1824, H = 1140;
    const double ph = 0.01;  // median bound of the phase codecs, in periods
    checkCodecsThrough(skullGeometry(W, H), W, H, 1.0,
                       {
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
                       });
}

// The same geometry through an uncompensated projector gamma of 2.2, for the codecs with more
// than one period, where the bend of a 3-step cue becomes a period error. Measured (coverage,
// share beyond a quarter period, median): PhaseShift2x3 0.978 / 0 / 0.31 px (0.28 / 0.43 / 5.3 px
// before it measured gamma); PhaseShiftN 0.998 / 0 / 0.08 (0.67 kept before); PhaseShiftNStep
// 0.929 / 0.0010 / 0.10 (0.78 / 0.0015); PhaseShiftModulated 0.889 / 0.0006 / 0.23 (0.82 /
// 0.0008 / 0.41, its depth-based estimate found 2.02); PhaseShiftMicro 0.989 / 0 / 0.25
// (0.998 / 0.0034 / 0.25 when it decided on the linearised match alone);
// PhaseShiftDescatter 0.638 / 0.021 / 0.81; PhaseShift3Unwrap 0.950 / 0 / 1.39 px (14.6 px of
// ripple before it measured gamma); the Gray-code hybrids and Heterodyne as at gamma 1.
// The remaining period errors are in the dimmest, most crushed pixels.
TEST(RealGeometry, MultiPeriodCodecsThroughProjectorGamma) {
    SL_REQUIRE_EXAMPLE_DATA();
    const int W = 1824, H = 1140;
    const double ph = 0.01;
    checkCodecsThrough(skullGeometry(W, H), W, H, 2.2,
                       {
                           {"PhaseShift2x3", {W / 16.0, 0.95, 0.001, 0.5}},
                           {"PhaseShiftN", {W / 32.0, 0.97, 0.001, ph * W / 32.0}},
                           {"PhaseShiftNStep", {W / 24.0, 0.90, 0.003, ph * W / 24.0}},
                           {"PhaseShiftModulated", {W / 24.0, 0.85, 0.002, 0.4}},
                           {"PhaseShiftMicro", {70.0, 0.95, 0.001, 0.4}},
                           {"PhaseShiftDescatter", {W / 16.0, 0.55, 0.03, 1.2}},
                           {"GrayCodePhaseShift", {W / 32.0, 0.95, 0.001, ph * W / 32.0}},
                           {"PhaseShiftHeterodyne", {W / 70.0, 0.95, 0.001, ph * W / 70.0}},
                           {"GrayCodeInverse", {1.0, 0.95, 0.001, 0.5}},
                           {"PhaseShift3Unwrap", {W / 4.0, 0.90, 0.001, 3.0}},
                       });
}

// The example rig's projector is linear (the skull's PhaseShift2x3 and Gray-code clouds agree),
// so the projector-gamma estimate must leave its real captures alone: the skull and the six
// calibration sequences (both blocks), whose consistency residuals have their minimum at
// γ = 0.98–1.00. A false γ here would bend every real decode.
TEST(RealGeometry, RealCapturesOfALinearProjectorAreNotCorrected) {
    SL_REQUIRE_EXAMPLE_DATA();
    const FrameSequence skull = readFrameSequence(examplePath("skull_2x3"));
    EXPECT_EQ(pstools::estimateCueGamma(skull.data(), 16, 55.f), 1.0) << "skull_2x3";
    for (int i = 1; i <= 6; ++i) {
        const std::string name = "calibration/calseq" + std::to_string(i);
        const FrameSequence cal = readFrameSequence(examplePath(name));
        ASSERT_EQ(cal.size(), 12u) << name;
        EXPECT_EQ(pstools::estimateCueGamma(cal.data(), 16, 10.f), 1.0) << name << ", columns";
        EXPECT_EQ(pstools::estimateCueGamma(cal.data() + 6, 16, 10.f), 1.0) << name << ", rows";
    }
    // The one-period estimate on the raw 3-step phase of the single-period captures: skull_3ps
    // (the 2x3 cue frames) and each calibration sequence's cue blocks (frames 3–5 columns,
    // 9–11 rows), whose checkerboards put a strong albedo pattern over the phase.
    auto onePeriodGamma = [](const FrameSequence& f, int first, float extent) {
        cv::Mat coord, mask;
        pstools::decodePhase3(f, first, extent, 10.f, coord, mask, nullptr, true);
        return kernels::correctOnePeriodGamma(coord, mask, extent, kernels::PhaseFormula::ThreeStep);
    };
    const CalibrationData calib = CalibrationData::load(examplePath("calibration/calibration.xml"));
    const float W = static_cast<float>(calib.screenResX), H = static_cast<float>(calib.screenResY);
    EXPECT_EQ(onePeriodGamma(skull, 3, W), 1.0) << "skull_3ps";
    for (int i = 1; i <= 6; ++i) {
        const std::string name = "calibration/calseq" + std::to_string(i);
        const FrameSequence cal = readFrameSequence(examplePath(name));
        EXPECT_EQ(onePeriodGamma(cal, 3, W), 1.0) << name << ", columns";
        EXPECT_EQ(onePeriodGamma(cal, 9, H), 1.0) << name << ", rows";
    }
}

}  // namespace
}  // namespace sl::test
