// Ideal-camera round trip for every codec of this library and every direction it supports:
// patterns -> synthetic frames (exact ground truth, see codec_test_util.h) -> decoder.
// Tolerances are per codec because the 8-bit quantisation of the patterns themselves limits
// single-period codecs: the phase error it causes is about 0.0023/sqrt(N/2) rad, i.e. 0.2 px
// for a one-period code on a 912 px axis, but 0.015 px for a 16-period code.
#include <algorithm>
#include <cstdio>
#include <map>

#include "codec_test_util.h"
#include "codec_tolerances.h"
#include "core/codec/codec.h"

namespace sl::test {
namespace {

class RoundTrip : public ::testing::TestWithParam<std::tuple<std::string, CodecDir>> {};

TEST_P(RoundTrip, DecodesIdealFramesToTheTrueProjectorCoordinate) {
    const auto& [name, dir] = GetParam();
    const Tolerance tol = tolerances().at(name);
    const CodecParams params{912, 570, dir};
    auto enc = CodecRegistry::instance().createEncoder(name, params);
    auto dec = CodecRegistry::instance().createDecoder(name, params);
    ASSERT_EQ(enc->numPatterns(), dec->numPatterns());
    const SyntheticView view = planeView();
    const DecodedMaps maps = dec->decode(renderFrames(*enc, view));
    ASSERT_EQ(maps.mask.size(), view.u.size());
    ASSERT_EQ(maps.shading.size(), view.u.size());
    const double total = double(view.u.rows) * view.u.cols;
    if (tol.singleAxisCompleteness >= 1.0 || (dir == CodecDir::Both && name == "PhaseShiftDescatter"))
        EXPECT_EQ(cv::countNonZero(maps.mask), total) << name << ": the ideal mask must be complete";
    else
        EXPECT_GE(cv::countNonZero(maps.mask) / total, tol.singleAxisCompleteness) << name;
    for (int axis = 0; axis < 2; ++axis) {
        const bool want = axis == 0 ? hasHorizontal(dir) : hasVertical(dir);
        const cv::Mat& got = axis == 0 ? maps.up : maps.vp;
        if (!want) {
            EXPECT_TRUE(got.empty()) << name << ": unexpected " << (axis ? "vp" : "up");
            continue;
        }
        ASSERT_FALSE(got.empty()) << name << ": missing " << (axis ? "vp" : "up");
        const CoordError e = compareCoord(got, axis == 0 ? view.u : view.v, maps.mask, tol.maxAbs);
        std::printf("[ round trip ] %s %s %s: rms %.4f px, max %.4f px\n", name.c_str(),
                    toString(dir).c_str(), axis ? "vp" : "up", e.rms, e.maxAbs);
        EXPECT_LE(e.rms, tol.rms) << name << " " << (axis ? "vp" : "up");
        EXPECT_LE(e.maxAbs, tol.maxAbs) << name << " " << (axis ? "vp" : "up");
    }
}

std::vector<std::tuple<std::string, CodecDir>> cases() {
    std::vector<std::tuple<std::string, CodecDir>> c;
    for (const auto& [name, tol] : tolerances()) {
        const CodecInfo* info = CodecRegistry::instance().find(name);
        if (!info) {
            ADD_FAILURE() << "codec not registered: " << name;
            continue;
        }
        for (CodecDir d : {CodecDir::Horizontal, CodecDir::Vertical, CodecDir::Both})
            if (info->supports(d)) c.emplace_back(name, d);
    }
    return c;
}

INSTANTIATE_TEST_SUITE_P(Codecs, RoundTrip, ::testing::ValuesIn(cases()),
                         [](const auto& info) {
                             return std::get<0>(info.param) + "_" +
                                    toString(std::get<1>(info.param));
                         });

// The same round trip on other projector screens, in both directions: the example rig's LC4500
// (1824×1140), a 1280×800 projector and an odd 801×601 one, the 640×480 camera view spanning
// 11–86 % of each axis. Nothing in a codec may assume the 912×570 test screen. The error bounds
// are the 912 px ones scaled by the axis length (the one-period codecs' error grows with it, the
// others' stays far below), the completeness bound is the single-axis one.
class RoundTripScreens : public ::testing::TestWithParam<std::string> {};

TEST_P(RoundTripScreens, DecodesIdealFramesOnOtherScreenSizes) {
    const std::string name = GetParam();
    const Tolerance tol = tolerances().at(name);
    for (const cv::Size screen : {cv::Size(1824, 1140), cv::Size(1280, 800), cv::Size(801, 601)}) {
        SyntheticView view;
        const int w = 640, h = 480;
        view.u.create(h, w, CV_64F);
        view.v.create(h, w, CV_64F);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const double a = x / double(w), b = y / double(h);
                view.u.at<double>(y, x) = screen.width * (0.11 + 0.75 * a + 0.03 * b + 0.02 * a * b);
                view.v.at<double>(y, x) = screen.height * (0.09 + 0.02 * a + 0.8 * b + 0.02 * a * a);
            }
        const CodecParams params{screen.width, screen.height, CodecDir::Both};
        auto enc = CodecRegistry::instance().createEncoder(name, params);
        auto dec = CodecRegistry::instance().createDecoder(name, params);
        const DecodedMaps maps = dec->decode(renderFrames(*enc, view));
        const double valid = cv::countNonZero(maps.mask) / double(w * h);
        EXPECT_GE(valid, std::min(tol.singleAxisCompleteness, 0.99))
            << name << " on " << screen.width << "x" << screen.height;
        for (int axis = 0; axis < 2; ++axis) {
            const double scale = (axis == 0 ? screen.width : screen.height) / 912.0;
            const CoordError e = compareCoord(axis == 0 ? maps.up : maps.vp, axis == 0 ? view.u : view.v, maps.mask,
                                              tol.maxAbs);
            std::printf("[ screens ] %s %dx%d %s: valid %.4f, rms %.4f px, max %.4f px\n", name.c_str(),
                        screen.width, screen.height, axis ? "vp" : "up", valid, e.rms, e.maxAbs);
            // GrayCodeInverse keeps the integer code where a camera pixel spans more than one
            // projector pixel (up to 2.1 columns and 1.9 rows here): 1/√12 px RMS.
            const double span = axis == 0 ? screen.width * 0.75 / w : screen.height * 0.8 / h;
            const double rmsBound =
                std::max(tol.rms * std::max(1.0, scale), name == "GrayCodeInverse" && span > 1.0 ? 0.30 : 0.0);
            EXPECT_LE(e.rms, rmsBound) << name << " " << screen.width << "x" << screen.height;
            EXPECT_LE(e.maxAbs, tol.maxAbs * std::max(1.0, scale))
                << name << " " << screen.width << "x" << screen.height << (axis ? " vp" : " up");
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Codecs, RoundTripScreens, ::testing::ValuesIn([] {
                             std::vector<std::string> n;
                             for (const auto& [name, tol] : tolerances()) n.push_back(name);
                             return n;
                         }()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace sl::test
