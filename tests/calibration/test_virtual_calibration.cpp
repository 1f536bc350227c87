// Calibration of the default virtual rig from a rendered set of board poses: the recovered
// parameters must match the rig's true ones.
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "core/calibration/calibrator.h"
#include "core/calibration/virtual_calibration.h"
#include "core/sim/rig.h"
#include "core/sim/virtual_scanner.h"

namespace sl {
namespace {

// Calibrates a rendered set. The default rig's camera lens has k2 and tangential terms: they are
// freed (the spec §3.4 defaults fix them to zero and would bias k1).
CalibrationResult calibrateSet(const VirtualCalibrationSet& set, const VirtualCalibrationOptions& vo,
                               const sim::VirtualRig& rig) {
    CalibratorOptions o;
    o.target = vo.target;
    o.screenSize = rig.projectorSize();
    o.flags.camera = parseCalibrationFlags("fix_aspect_ratio,fix_k3");
    Calibrator cal(o);
    for (size_t k = 0; k < set.sequences.size(); ++k) cal.addSequence(set.sequences[k], set.names[k]);
    return cal.calibrate();
}

TEST(VirtualCalibration, RecoversDefaultRig) {
    const sim::VirtualRig rig = sim::VirtualRig::loadDefault();
    ASSERT_TRUE(rig.radiometry.noise);  // default noise
    VirtualCalibrationOptions vo;
    vo.target.rows = 9;
    vo.target.cols = 13;
    vo.target.spacing = 15;
    vo.poses = 10;
    const VirtualCalibrationSet set = renderVirtualCalibrationSet(rig, vo);
    ASSERT_EQ(set.sequences.size(), 10u);

    const CalibrationResult r = calibrateSet(set, vo, rig);
    EXPECT_EQ(r.usedViews(), 10) << r.report();
    const CalibrationData& d = r.data;
    const CalibrationData& t = set.truth;
    EXPECT_NEAR(d.Kc(0, 0) / t.Kc(0, 0), 1.0, 0.005);
    EXPECT_NEAR(d.Kp(0, 0) / t.Kp(0, 0), 1.0, 0.005);
    EXPECT_NEAR(d.Kc(0, 2), t.Kc(0, 2), 3.0);
    EXPECT_NEAR(d.Kc(1, 2), t.Kc(1, 2), 3.0);
    EXPECT_NEAR(d.Kp(0, 2), t.Kp(0, 2), 3.0);
    EXPECT_NEAR(d.Kp(1, 2), t.Kp(1, 2), 3.0);
    EXPECT_NEAR(d.kc[0], t.kc[0], 0.02);
    EXPECT_NEAR(d.kp[0], t.kp[0], 0.02);
    cv::Vec3d dr;
    cv::Rodrigues(cv::Mat(d.Rp * t.Rp.t()), dr);
    EXPECT_LT(cv::norm(dr) * 180 / CV_PI, 0.1);
    EXPECT_LT(cv::norm(d.Tp - t.Tp) / cv::norm(t.Tp), 0.005);
    EXPECT_LE(d.cam_error, 0.2);
    EXPECT_LE(d.proj_error, 0.3);
    std::cout << r.report();
}

// Symmetric circle grid, one view with the board partly outside the camera image: that view
// is detected as a partial grid and still contributes.
TEST(VirtualCalibration, CircleGridWithPartialView) {
    const sim::VirtualRig rig = sim::VirtualRig::loadDefault();
    VirtualCalibrationOptions vo;
    vo.target.type = TargetType::Circles;
    vo.target.rows = 7;
    vo.target.cols = 9;
    vo.target.spacing = 20;
    vo.poses = 5;
    VirtualCalibrationSet set = renderVirtualCalibrationSet(rig, vo);
    // The first pose moved 90 mm to the right: about a third of the grid leaves the image.
    sim::Pose shifted = set.poses[0];
    shifted.t += cv::Vec3d(90, 0, 0);
    sim::Scene scene;
    scene.surfaces.push_back(sim::makeCircleGrid(7, 9, 20, 10, shifted, vo.light, vo.dark));
    sim::VirtualScanner scanner(rig, std::move(scene));
    set.sequences.push_back(scanner.renderSequence("Calibration", CodecDir::Both));
    set.names.push_back("partial");

    const CalibrationResult r = calibrateSet(set, vo, rig);
    EXPECT_EQ(r.usedViews(), 6) << r.report();
    const CalibrationView& p = r.views.back();
    EXPECT_TRUE(p.detection.partial) << p.message;
    EXPECT_GE(p.mappedPoints, 20);
    EXPECT_LT(p.mappedPoints, 63);
    EXPECT_LT(p.cameraError, 0.3);
    EXPECT_NEAR(r.data.Kc(0, 0) / set.truth.Kc(0, 0), 1.0, 0.005);
    EXPECT_NEAR(r.data.Kp(0, 0) / set.truth.Kp(0, 0), 1.0, 0.005);
    EXPECT_LT(cv::norm(r.data.Tp - set.truth.Tp) / cv::norm(set.truth.Tp), 0.005);
    EXPECT_LE(r.data.cam_error, 0.2);
    EXPECT_LE(r.data.proj_error, 0.3);
}

TEST(VirtualCalibration, PosesSeeTheWholeBoard) {
    const sim::VirtualRig rig = sim::VirtualRig::loadDefault();
    TargetSpec t;
    t.rows = 9;
    t.cols = 13;
    t.spacing = 15;
    const auto poses = virtualBoardPoses(rig, t, 20);
    ASSERT_EQ(poses.size(), 20u);
    for (const auto& p : poses) {
        EXPECT_NEAR(cv::determinant(p.R), 1.0, 1e-9);
        EXPECT_GT(p.t[2], 200.0);
    }
    VirtualCalibrationOptions vo;
    vo.target.type = TargetType::AsymmetricCircles;
    EXPECT_THROW(renderVirtualCalibrationSet(rig, vo), CalibrationError);
}

}  // namespace
}  // namespace sl
