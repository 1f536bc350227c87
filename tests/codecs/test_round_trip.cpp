// Ideal-camera round trip for every codec of this library and every direction it supports:
// patterns -> synthetic frames (exact ground truth, see codec_test_util.h) -> decoder.
// Tolerances are per codec because the 8-bit quantisation of the patterns themselves limits
// single-period codecs: the phase error it causes is about 0.0023/sqrt(N/2) rad, i.e. 0.2 px
// for a one-period code on a 912 px axis, but 0.015 px for a 16-period code.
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

}  // namespace
}  // namespace sl::test
