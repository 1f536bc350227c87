// Codec accuracy against the simulator's ground truth: render -> decode -> triangulate ->
// compare with the true depth. Noise-free frames (8-bit quantisation stays).
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>

#include "core/codec/codec.h"
#include "core/sim/evaluation.h"
#include "core/triangulation/triangulator.h"
#include "sim_test_helpers.h"

using namespace sl;
using namespace sl::sim;
using namespace sl::sim::test;

namespace {

struct ScanResult {
    DecodedMaps maps;
    PointCloud cloud;
    DepthErrorStats stats;
};

Triangulator makeTriangulator(const VirtualScanner& s) {
    TriangulatorOptions opt;
    opt.correctProjectorDistortion = true;  // the default rig's projector has distortion
    return Triangulator(s.rig().calibration, opt);
}

ScanResult scan(const VirtualScanner& s, const std::string& codec, CodecDir dir,
                const Triangulator& t) {
    const CodecParams p{s.projectorSize().width, s.projectorSize().height, dir};
    const auto decoder = CodecRegistry::instance().createDecoder(codec, p);
    ScanResult r;
    r.maps = decoder->decode(s.renderSequence(codec, dir));
    r.cloud = t.triangulate(r.maps);
    r.stats = evaluateOrganised(r.cloud.xyz, s.groundTruth());
    return r;
}

ScanResult scan(const VirtualScanner& s, const std::string& codec, CodecDir dir) {
    return scan(s, codec, dir, makeTriangulator(s));
}

// Depth change per projector column at each lit pixel, from the ground truth itself:
// triangulate up = true up +- 0.5 px.
double rmsDepthPerColumn(const VirtualScanner& s, const Triangulator& t) {
    const GroundTruth& gt = s.groundTruth();
    DecodedMaps a, b;
    a.mask = b.mask = gt.mask;
    a.up = gt.up - 0.5;
    b.up = gt.up + 0.5;
    const PointCloud ca = t.triangulate(a), cb = t.triangulate(b);
    double sum = 0;
    int n = 0;
    for (int y = 0; y < gt.mask.rows; y += 4)
        for (int x = 0; x < gt.mask.cols; x += 4) {
            const float za = ca.xyz.at<cv::Vec3f>(y, x)[2], zb = cb.xyz.at<cv::Vec3f>(y, x)[2];
            if (!std::isfinite(za) || !std::isfinite(zb)) continue;
            sum += double(zb - za) * (zb - za);
            ++n;
        }
    return n ? std::sqrt(sum / n) : 0;
}

}  // namespace

TEST(SimCodecs, PhaseShift2x3PlaneAt500mmIsWithin50Microns) {
    const VirtualScanner s(noiseFreeRig(), planeScene(500));
    const ScanResult r = scan(s, "PhaseShift2x3", CodecDir::Horizontal);
    EXPECT_GT(s.groundTruth().countValid(), 500000);
    EXPECT_GT(r.stats.completeness, 95.0);
    EXPECT_LE(r.stats.rmsMm, 0.05);
    EXPECT_LT(std::abs(r.stats.meanMm), 0.02);
    EXPECT_EQ(r.stats.outlierRate, 0.0);
    // Decoded up against the true up, in projector pixels.
    double sum = 0;
    int n = 0;
    for (int y = 0; y < r.maps.up.rows; y += 2)
        for (int x = 0; x < r.maps.up.cols; x += 2)
            if (r.maps.mask.at<uchar>(y, x) && s.groundTruth().mask.at<uchar>(y, x)) {
                const double e = r.maps.up.at<float>(y, x) - s.groundTruth().up.at<float>(y, x);
                sum += e * e;
                ++n;
            }
    EXPECT_LT(std::sqrt(sum / n), 0.05);
}

TEST(SimCodecs, GrayCodeIsWithinItsQuantisation) {
    const VirtualScanner s(noiseFreeRig(), planeScene(500));
    const Triangulator t = makeTriangulator(s);
    const ScanResult r = scan(s, "GrayCode", CodecDir::Horizontal, t);
    // The original pattern set leaves out the lowest bit: levels are 2 projector columns
    // apart, so a correct decode is never more than 1 column off. Its depth equivalent:
    const double perColumn = rmsDepthPerColumn(s, t);
    ASSERT_GT(perColumn, 0.1);
    EXPECT_GT(r.stats.completeness, 95.0);
    EXPECT_LE(r.stats.rmsMm, 1.0 * perColumn);
    // ... and it is really quantised (much worse than phase shifting).
    EXPECT_GT(r.stats.rmsMm, 0.3 * perColumn);
    EXPECT_LT(std::abs(r.stats.meanMm), 0.2 * perColumn);
}

TEST(SimCodecs, SphereRadiusFromPhaseShift2x3IsWithin100Microns) {
    Scene sc;
    const cv::Vec3d c(10, 5, 480);
    const double radius = 60;
    sc.surfaces.push_back(Surface::sphere(c, radius));
    const VirtualScanner s(noiseFreeRig(), sc);
    const ScanResult r = scan(s, "PhaseShift2x3", CodecDir::Horizontal);
    // Linear least-squares sphere: |X|^2 = 2 c.X + (r^2 - |c|^2).
    cv::Mat A(0, 4, CV_64F), b(0, 1, CV_64F);
    for (int y = 0; y < r.cloud.xyz.rows; y += 2)
        for (int x = 0; x < r.cloud.xyz.cols; x += 2) {
            const cv::Vec3f p = r.cloud.xyz.at<cv::Vec3f>(y, x);
            if (!std::isfinite(p[2])) continue;
            const double row[4] = {2.0 * p[0], 2.0 * p[1], 2.0 * p[2], 1.0};
            A.push_back(cv::Mat(1, 4, CV_64F, const_cast<double*>(row)).clone());
            b.push_back(double(p[0]) * p[0] + double(p[1]) * p[1] + double(p[2]) * p[2]);
        }
    ASSERT_GT(A.rows, 20000);
    cv::Mat sol;
    ASSERT_TRUE(cv::solve(A, b, sol, cv::DECOMP_SVD));
    const cv::Vec3d fc(sol.at<double>(0), sol.at<double>(1), sol.at<double>(2));
    const double fr = std::sqrt(sol.at<double>(3) + fc.dot(fc));
    EXPECT_NEAR(fr, radius, 0.1);
    EXPECT_LT(cv::norm(fc - c), 0.1);
}

// The triangulator's rays live on the raw (distorted) grid and the simulator renders on the
// same grid: strong barrel distortion must not cost accuracy.
TEST(SimCodecs, StrongDistortionPlaneStaysWithin50Microns) {
    VirtualRig rig = noiseFreeRig();
    rig.calibration.kc = {-0.25, 0.08, 0.0005, -0.0004, 0};
    ASSERT_GE(std::abs(rig.calibration.kc[0]), 0.2);
    const VirtualScanner s(rig, planeScene(500));
    const ScanResult r = scan(s, "PhaseShift2x3", CodecDir::Horizontal);
    EXPECT_GT(r.stats.completeness, 95.0);
    EXPECT_LE(r.stats.rmsMm, 0.05);
    EXPECT_EQ(r.stats.outlierRate, 0.0);
}

// With both directions the triangulator intersects two planes in the least-squares sense; the
// row plane has a weak depth geometry in this mostly horizontal baseline, so the bound is a
// little looser than for columns alone.
TEST(SimCodecs, BothDirectionsAgreeWithTruth) {
    const VirtualScanner s(noiseFreeRig(), planeScene(520));
    const ScanResult r = scan(s, "PhaseShift2x3", CodecDir::Both);
    ASSERT_FALSE(r.maps.vp.empty());
    EXPECT_GT(r.stats.completeness, 95.0);
    EXPECT_LE(r.stats.rmsMm, 0.06);
}
