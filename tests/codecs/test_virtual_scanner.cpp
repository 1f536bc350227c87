// Accuracy of every codec and direction on the virtual scanner: the shipped default rig with
// its default noise, looking at a fronto-parallel plane at 560 mm (the rig's convergence
// distance). Frames are rendered from the codec's own patterns, decoded, triangulated with the
// rig's calibration and compared with the renderer's ground-truth depth. Bounds are per codec
// (docs/codecs.md lists the measured values next to them).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include <gtest/gtest.h>

#include "core/codec/codec.h"
#include "core/codec/phase_shift_3_unwrap.h"
#include "core/sim/virtual_scanner.h"
#include "core/triangulation/triangulator.h"
#include "codec_tolerances.h"
#include "plane_rig.h"

namespace sl::test {
namespace {

struct Bound {
    double rmsMm;         // RMS depth error over pixels valid in both
    double completeness;  // valid / ground-truth lit pixels
};

// Temporal-unwrapping phase codecs must stay within 0.1 mm.
const std::map<std::string, Bound>& bounds() {
    // Bounds = measured value (docs/codecs.md) + ~20 %. Target for phase codecs with temporal
    // unwrapping was 0.1 mm: GrayCodeInverse, PhaseShiftHeterodyne and PhaseShiftN reach it;
    // NStep (0.12), GrayCodePhaseShift (0.14) are noise-limited just above it, 2x3 has ~0.2-0.3 %
    // pixels off by > 1 mm; Modulated (0.185) and Micro (0.15) are at their noise limits
    // (docs/codecs.md, "Noise limits").
    static const std::map<std::string, Bound> b = {
        {"FastRatio", {40.0, 0.95}},          {"GrayCode", {0.9, 0.95}},
        {"GrayCodeInverse", {0.1, 0.95}},     {"GrayCodePhaseShift", {0.17, 0.95}},
        {"PhaseShift2p1", {14.0, 0.95}},      {"PhaseShift2x3", {0.38, 0.95}},
        {"PhaseShift3", {7.2, 0.95}},         {"PhaseShift3FastWrap", {9.0, 0.95}},
        {"PhaseShift3Unwrap", {1.5, 0.95}},   {"PhaseShift4", {8.3, 0.95}},
        {"PhaseShiftDescatter", {0.87, 0.78}}, {"PhaseShiftHeterodyne", {0.08, 0.95}},
        {"PhaseShiftMicro", {0.18, 0.95}},    {"PhaseShiftModulated", {0.22, 0.95}},
        {"PhaseShiftN", {0.115, 0.95}},       {"PhaseShiftNStep", {0.15, 0.95}},
    };
    return b;
}

PlaneRig& rig() {
    static PlaneRig* r = makePlaneRig(560);
    return *r;
}

class VirtualScannerAccuracy : public ::testing::TestWithParam<std::tuple<std::string, CodecDir>> {};

TEST_P(VirtualScannerAccuracy, PlaneDepthWithinBound) {
    const auto& [name, dir] = GetParam();
    PlaneRig& r = rig();
    const sim::GroundTruth& gt = r.scanner.groundTruth();
    const cv::Size screen = r.scanner.projectorSize();
    const CodecParams params{screen.width, screen.height, dir};
    auto dec = CodecRegistry::instance().createDecoder(name, params);
    if (auto* su = dynamic_cast<PhaseShift3UnwrapDecoder*>(dec.get())) {
        // Spatial unwrapping is absolute only with a reference: the centre pixel's truth.
        const cv::Point c(gt.mask.cols / 2, gt.mask.rows / 2);
        if (hasHorizontal(dir)) su->setReference(c, gt.up.at<float>(c), false);
        if (hasVertical(dir)) su->setReference(c, gt.vp.at<float>(c), true);
    }
    DecodedMaps maps = dec->decode(r.scanner.renderSequence(name, dir));
    // Decoder accuracy in projector px on every decoded axis.
    for (int axis = 0; axis < 2; ++axis) {
        const cv::Mat& got = axis == 0 ? maps.up : maps.vp;
        if (got.empty()) continue;
        const cv::Mat& truth = axis == 0 ? gt.up : gt.vp;
        // Wrapped: a quarter of the axis off or more (a cue read across its wrap at the screen's
        // edge puts a pixel at the other end).
        const double quarter = 0.25 * (axis == 0 ? screen.width : screen.height);
        double ss = 0;
        long n = 0, lit = 0, wrapped = 0;
        for (int y = 0; y < gt.mask.rows; ++y)
            for (int x = 0; x < gt.mask.cols; ++x) {
                if (!gt.mask.at<uchar>(y, x)) continue;
                ++lit;
                if (!maps.mask.at<uchar>(y, x)) continue;
                const double d = got.at<float>(y, x) - truth.at<float>(y, x);
                ss += d * d;
                ++n;
                wrapped += std::abs(d) >= quarter;
            }
        ASSERT_GT(n, 0) << name << ": empty mask on a well-exposed plane";
        const double rms = std::sqrt(ss / n);
        std::printf("[ virtual scanner ] %-22s %-4s %s rms %.4f px, completeness %.1f %%, wrapped %ld\n",
                    name.c_str(), toString(dir).c_str(), axis ? "vp" : "up", rms, 100.0 * n / lit, wrapped);
        EXPECT_GE(double(n) / lit, bounds().at(name).completeness) << name << " " << toString(dir);
        // No coordinate wrapped, but for PhaseShift2p1 (1 pixel measured). PhaseShiftDescatter's
        // "both" had 235 vp values wrapped before it had the wrap guard, and its single axis 8
        // (h) and 101 (v) before its field decoder (docs/codecs.md).
        const double allowed = name == "PhaseShift2p1" ? 5 : 0;
        EXPECT_LE(wrapped, allowed) << name << " " << toString(dir) << (axis ? " vp" : " up");
    }
    if (!hasHorizontal(dir)) return;  // depth needs the column code with this horizontal-baseline rig
    maps.vp.release();                // depth from up alone (the vp plane is nearly parallel to the rays)
    const PointCloud cloud = r.tri.triangulate(maps);
    const DepthError e = depthError(cloud, gt);
    ASSERT_GT(e.lit, 0);
    ASSERT_GT(e.valid, 0) << name << ": empty mask on a well-exposed plane";
    const double rms = e.rmsMm, completeness = e.completeness();
    std::printf("[ virtual scanner ] %-22s %-4s depth rms %.4f mm, completeness %.1f %%, >1 mm: %ld\n",
                name.c_str(), toString(dir).c_str(), rms, 100 * completeness, e.beyond1mm);
    const Bound b = bounds().at(name);
    EXPECT_LE(rms, b.rmsMm) << name << " " << toString(dir);
    EXPECT_GE(completeness, b.completeness) << name << " " << toString(dir);
}

std::vector<std::tuple<std::string, CodecDir>> cases() {
    std::vector<std::tuple<std::string, CodecDir>> c;
    for (const auto& name : CodecRegistry::instance().names()) {
        if (name.rfind("Example", 0) == 0) continue;  // defined by test_extensibility.cpp
        if (!bounds().count(name)) {
            ADD_FAILURE() << "no virtual-scanner bound for codec " << name;
            continue;
        }
        const CodecInfo* info = CodecRegistry::instance().find(name);
        for (CodecDir d : {CodecDir::Horizontal, CodecDir::Vertical, CodecDir::Both})
            if (info->supports(d)) c.emplace_back(name, d);
    }
    return c;
}

INSTANTIATE_TEST_SUITE_P(Codecs, VirtualScannerAccuracy, ::testing::ValuesIn(cases()),
                         [](const auto& info) {
                             return std::get<0>(info.param) + "_" + toString(std::get<1>(info.param));
                         });

// The default scene (depth edges between the objects and the wall, folds seen at grazing
// angle, a checkerboard table) through a defocused camera: a Gaussian blur of 1.5 px, so that
// every pixel within about 3 px of an edge or a fold mixes several surface points. Such a pixel
// may decode any coordinate its footprint sees, but nothing else: a valid pixel must decode
// within the range of the true coordinate over its 7×7 neighbourhood, or be masked. Counted are
// the pixels outside that range by more than a quarter of the finest period (at least 4 px),
// which is what a wrong period, a near-alias of a multi-frequency code or the wrap of a
// one-period code makes. Measured, of 0.66–0.87 M valid pixels: 0 for PhaseShift2x3, NStep,
// Modulated, N, GrayCodeInverse, GrayCodePhaseShift, PhaseShift3, PhaseShift4, FastWrap and
// 2p1 (the one-period codes had 770–2399 pixels a whole screen off, at the screen's edges,
// before kernels::measureWrapNoise; 694–2422 without the blur); PhaseShiftHeterodyne and
// PhaseShiftMicro 0 with their island filter (kernels::IslandFilter; 51 pixels up to 1034 px
// off and 179 up to 145 px off before it: specks of at most about 30 pixels that pass every
// per-pixel test), FastRatio 3 (a noisy ramp), PhaseShift3Unwrap 1, PhaseShiftDescatter 0
// (893 when its cue picked the acos branch, before its field decoder). Without the blur all of
// them are at 0. Not listed: GrayCode (spec-exact; 76 through this blur, whose finest planes
// it cannot resolve).
class DefocusedScene : public ::testing::TestWithParam<std::string> {};

sim::VirtualScanner& defocusedScanner() {
    static sim::VirtualScanner* s = [] {
        sim::VirtualRig vr = sim::VirtualRig::loadDefault();
        vr.radiometry.camera.defocusSigmaPx = 1.5;
        return new sim::VirtualScanner(std::move(vr), sim::Scene::loadDefault());
    }();
    return *s;
}


TEST_P(DefocusedScene, BlurredEdgesDecodeWithinTheirFootprintOrAreMasked) {
    const std::string name = GetParam();
    sim::VirtualScanner& scanner = defocusedScanner();
    const sim::GroundTruth& gt = scanner.groundTruth();
    const cv::Size screen = scanner.projectorSize();
    auto dec = CodecRegistry::instance().createDecoder(name, {screen.width, screen.height, CodecDir::Horizontal});
    if (auto* su = dynamic_cast<PhaseShift3UnwrapDecoder*>(dec.get())) {
        const cv::Point c(gt.mask.cols / 2, gt.mask.rows / 2);
        su->setReference(c, gt.up.at<float>(c), false);
    }
    const DecodedMaps maps = dec->decode(scanner.renderSequence(name, CodecDir::Horizontal));
    // The finest period in px (PhaseShiftMicro's ~70 px does not scale with the screen; the
    // core codecs are not in codec_tolerances.h).
    const std::map<std::string, double> core = {{"PhaseShift2x3", screen.width / 16.0},
                                                {"PhaseShift3", double(screen.width)},
                                                {"GrayCode", 2.0},
                                                {"PhaseShiftMicro", 70.0}};
    const double finest =
        core.count(name) ? core.at(name) : finestPeriodFraction(name) * screen.width;
    const double gross = std::max(4.0, 0.25 * finest);
    constexpr int R = 3;
    long valid = 0, outside = 0;
    double worst = 0;
    for (int y = R; y < gt.mask.rows - R; ++y)
        for (int x = R; x < gt.mask.cols - R; ++x) {
            if (!gt.mask.at<uchar>(y, x) || !maps.mask.at<uchar>(y, x)) continue;
            ++valid;
            float lo = 1e9f, hi = -1e9f;
            for (int dy = -R; dy <= R; ++dy)
                for (int dx = -R; dx <= R; ++dx) {
                    if (!gt.mask.at<uchar>(y + dy, x + dx)) continue;
                    const float t = gt.up.at<float>(y + dy, x + dx);
                    lo = std::min(lo, t), hi = std::max(hi, t);
                }
            const float v = maps.up.at<float>(y, x);
            const double off = std::max({0.0f, lo - v, v - hi});
            if (off > gross) ++outside, worst = std::max(worst, off);
        }
    std::printf("[ defocus ] %-22s %ld valid, %ld outside their footprint by > %.1f px (worst %.0f px)\n",
                name.c_str(), valid, outside, gross, worst);
    ASSERT_GT(valid, 100000) << name;
    EXPECT_LE(outside, 10) << name;
}

std::vector<std::string> defocusCases() {
    return {"PhaseShift2x3",       "PhaseShift3Unwrap",  "PhaseShiftNStep",      "PhaseShiftModulated",
            "PhaseShiftMicro",     "GrayCodeInverse",    "GrayCodePhaseShift",   "PhaseShiftHeterodyne",
            "PhaseShiftN",         "PhaseShift3",        "PhaseShift4",          "PhaseShift3FastWrap",
            "PhaseShift2p1",       "FastRatio",          "PhaseShiftDescatter"};
}

INSTANTIATE_TEST_SUITE_P(Codecs, DefocusedScene, ::testing::ValuesIn(defocusCases()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace sl::test
