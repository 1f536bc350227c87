// A codec defined entirely in this file (the example of docs/adding-a-codec.md): one
// Encoder/Decoder pair and one registration line. The test checks that the registry, pattern
// generation and decoding pick it up with no other change, and that `slstudio-cli codecs`
// lists every codec the registry of the library holds (codecs compiled into the library appear
// there the same way).
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "codec_test_util.h"
#include "core/codec/axis_codec.h"
#include "core/codec/phase_chain.h"
#include "support/test_support.h"

namespace example {

// Five phase-shifted sinusoids, 8 periods across the axis, plus a 3-step one-period cue.
class FiveStepEncoder : public sl::AxisEncoder {
public:
    using sl::AxisEncoder::AxisEncoder;

protected:
    int axisPatternCount(const sl::CodecAxis&) const override { return 8; }
    cv::Mat axisPattern(int k, const sl::CodecAxis& a) const override {
        if (k < 5) return sl::phaseGroupPattern(k, 5, a.length / 8.0, a.length);
        return sl::phaseGroupPattern(k - 5, 3, a.length, a.length);
    }
};

class FiveStepDecoder : public sl::AxisDecoder {
public:
    using sl::AxisDecoder::AxisDecoder;

protected:
    int axisPatternCount(const sl::CodecAxis&) const override { return 8; }
    sl::AxisMaps decodeAxis(const cv::Mat* frames, const sl::CodecAxis& a) const override {
        sl::PhaseChainOptions o;
        o.minAmplitude = 10;
        return sl::decodePhaseChain(
            frames,
            {{5, sl::kernels::StepWeights::uniform(3), double(a.length)},
             {0, sl::kernels::StepWeights::uniform(5), a.length / 8.0}},
            a, o);
    }
};

SL_REGISTER_CODEC("ExampleFiveStep", "5-step phase shift, 8 periods, with a cue (test example)", 3,
                  false, FiveStepEncoder, FiveStepDecoder);

}  // namespace example

namespace sl::test {
namespace {

TEST(Extensibility, CodecDefinedInATestFileIsRegistered) {
    const auto names = CodecRegistry::instance().names();
    EXPECT_NE(std::find(names.begin(), names.end(), "ExampleFiveStep"), names.end());
    const CodecInfo* info = CodecRegistry::instance().find("ExampleFiveStep");
    ASSERT_NE(info, nullptr);
    EXPECT_TRUE(info->supports(CodecDir::Both));
}

TEST(Extensibility, PatternsOfTheNewCodecFollowItsDefinition) {
    auto enc = CodecRegistry::instance().createEncoder("ExampleFiveStep", {912, 570, CodecDir::Both});
    ASSERT_EQ(enc->numPatterns(), 16);
    const cv::Mat h = enc->fullPattern(1), v = enc->fullPattern(8 + 1);
    ASSERT_EQ(h.size(), cv::Size(912, 570));
    // Pattern 1: cos(2πc/114 − 2π/5), columns vary, rows constant; the V block is transposed.
    const double expected = 127.5 * (1 + std::cos(2 * CV_PI * 40 / 114.0 - 2 * CV_PI / 5));
    EXPECT_NEAR(h.at<uchar>(10, 40), expected, 1.0);
    EXPECT_EQ(h.at<uchar>(10, 40), h.at<uchar>(300, 40));
    const double expectedV = 127.5 * (1 + std::cos(2 * CV_PI * 40 / (570 / 8.0) - 2 * CV_PI / 5));
    EXPECT_NEAR(v.at<uchar>(40, 10), expectedV, 1.0);
}

TEST(Extensibility, NewCodecRoundTrips) {
    const CodecParams p{912, 570, CodecDir::Both};
    auto enc = CodecRegistry::instance().createEncoder("ExampleFiveStep", p);
    auto dec = CodecRegistry::instance().createDecoder("ExampleFiveStep", p);
    const SyntheticView view = planeView(320, 240);
    const DecodedMaps m = dec->decode(renderFrames(*enc, view));
    EXPECT_EQ(cv::countNonZero(m.mask), 320 * 240);
    EXPECT_LE(compareCoord(m.up, view.u, m.mask, 1.0).rms, 0.05);
    EXPECT_LE(compareCoord(m.vp, view.v, m.mask, 1.0).rms, 0.05);
}

TEST(Extensibility, CliListsEveryCodecOfTheLibrary) {
    std::string out;
    ASSERT_EQ(runCommand("\"" + cliPath() + "\" codecs", &out), 0) << out;
    std::istringstream lines(out);
    std::set<std::string> listed;
    for (std::string line; std::getline(lines, line);) {
        std::istringstream w(line);
        std::string first;
        w >> first;
        listed.insert(first);
    }
    for (const auto& name : CodecRegistry::instance().names()) {
        if (name == "ExampleFiveStep") continue;  // lives in this test binary, not in the library
        EXPECT_TRUE(listed.count(name)) << name << " missing from 'slstudio-cli codecs'";
    }
}

TEST(Extensibility, CliWritesThePatternsOfALibraryCodec) {
    const std::string dir = makeTempDir("patterns");
    std::string out;
    ASSERT_EQ(runCommand("\"" + cliPath() + "\" patterns --codec PhaseShiftHeterodyne --screen 912x570 "
                         "--dir both --out \"" + dir + "\"", &out), 0) << out;
    int files = 0;
    for (int k = 0; k < 30; ++k) {
        char name[64];
        std::snprintf(name, sizeof name, "/pattern_%02d.png", k);
        files += std::ifstream(dir + name).good();
    }
    EXPECT_EQ(files, 24);
}

}  // namespace
}  // namespace sl::test
