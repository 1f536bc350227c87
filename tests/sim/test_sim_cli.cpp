// `slstudio-cli simulate` and `evaluate`: outputs, figures against a perfect cloud, exit codes.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/io/point_cloud_io.h"
#include "core/sim/virtual_scanner.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace sl;

namespace {
std::string cli() {
    return test::cliPath();
}

double valueOf(const std::string& report, const std::string& key) {
    const auto p = report.find(key + ": ");
    if (p == std::string::npos) return -1;
    return std::stod(report.substr(p + key.size() + 2));
}

// A small scene file: a plane and a ball (fast to precompute).
std::string writeScene(const std::string& dir) {
    const std::string path = dir + "/scene.yml";
    std::ofstream(path) << "%YAML:1.0\n---\nsurfaces:\n"
                           "   - { type: plane, position: [0, 0, 600], normal: [0, 0.1, -1] }\n"
                           "   - { type: sphere, position: [20, 0, 480], radius: 50 }\n";
    return path;
}
}  // namespace

TEST(SimCli, SimulateWritesFramesCalibrationAndTruth) {
    const std::string dir = test::makeTempDir("simcli");
    const std::string out = dir + "/out";
    std::string log;
    ASSERT_EQ(test::runCommand(cli() + " simulate --scene " + writeScene(dir) +
                                   " --codec GrayCode --dir v --noise off --seed 5 --out " + out,
                               &log),
              0)
        << log;
    for (const char* f : {"frameSeq_00.bmp", "frameSeq_07.bmp", "calibration.xml", "rig.yml",
                          "xyz.tiff", "depth.tiff", "up.tiff", "vp.tiff", "mask.png", "shadow.png"})
        EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;
    EXPECT_FALSE(fs::exists(fs::path(out) / "frameSeq_08.bmp"));  // GrayCode v: 8 frames
    const sim::VirtualRig rig = sim::VirtualRig::load(out);
    EXPECT_FALSE(rig.radiometry.noise);
    EXPECT_EQ(rig.radiometry.seed, 5u);
    const sim::GroundTruth gt = sim::GroundTruth::load(out);
    EXPECT_EQ(gt.depth.size(), rig.cameraSize());
    EXPECT_GT(gt.countValid(), 100000);
}

TEST(SimCli, EvaluateReportsZeroErrorForTheTruthItself) {
    const std::string dir = test::makeTempDir("evalcli");
    const std::string out = dir + "/out";
    ASSERT_EQ(test::runCommand(cli() + " simulate --noise off --scene " + writeScene(dir) +
                               " --out " + out),
              0);
    const sim::GroundTruth gt = sim::GroundTruth::load(out);
    PointCloud perfect;
    perfect.xyz = gt.xyz.clone();
    perfect.xyz.setTo(cv::Scalar::all(std::numeric_limits<float>::quiet_NaN()), gt.mask == 0);
    perfect.shading = cv::Mat(gt.mask.size(), CV_8U, cv::Scalar(128));
    writePointCloud(dir + "/perfect.pcd", perfect);
    std::string report;
    ASSERT_EQ(test::runCommand(cli() + " evaluate --cloud " + dir + "/perfect.pcd --truth " + out,
                               &report),
              0)
        << report;
    EXPECT_NEAR(valueOf(report, "rms_mm"), 0.0, 1e-4) << report;
    EXPECT_NEAR(valueOf(report, "completeness_percent"), 100.0, 1e-6);
    EXPECT_NEAR(valueOf(report, "outlier_percent"), 0.0, 1e-6);

    // Move every other row 2 mm deeper along its camera ray: known RMS and outlier rate.
    for (int y = 0; y < perfect.xyz.rows; y += 2)
        for (int x = 0; x < perfect.xyz.cols; ++x) {
            cv::Vec3f& p = perfect.xyz.at<cv::Vec3f>(y, x);
            p *= (p[2] + 2.0f) / p[2];
        }
    writePointCloud(dir + "/shifted.pcd", perfect);
    writePointCloud(dir + "/shifted.ply", perfect);
    ASSERT_EQ(test::runCommand(cli() + " evaluate --cloud " + dir + "/shifted.pcd --truth " + out,
                               &report),
              0);
    EXPECT_NEAR(valueOf(report, "rms_mm"), std::sqrt(2.0), 0.02) << report;
    EXPECT_NEAR(valueOf(report, "outlier_percent"), 50.0, 1.0) << report;
    EXPECT_NEAR(valueOf(report, "p95_mm"), 2.0, 1e-3) << report;
    // A PLY (finite points only) is matched by projecting its points into the camera.
    ASSERT_EQ(test::runCommand(cli() + " evaluate --cloud " + dir + "/shifted.ply --truth " + out,
                               &report),
              0)
        << report;
    EXPECT_NEAR(valueOf(report, "outlier_percent"), 50.0, 1.0) << report;
    EXPECT_NEAR(valueOf(report, "rms_mm"), std::sqrt(2.0), 0.02) << report;
    EXPECT_GT(valueOf(report, "completeness_percent"), 99.0) << report;
}

TEST(SimCli, BadInputsGiveExitCodesAndNamedFiles) {
    const std::string dir = test::makeTempDir("badcli");
    std::string log;
    EXPECT_EQ(
        test::runCommand(cli() + " simulate --rig " + dir + "/none.yml --out " + dir + "/o", &log),
        3);
    EXPECT_NE(log.find(dir + "/none.yml"), std::string::npos) << log;
    EXPECT_EQ(test::runCommand(cli() + " simulate --scene " + dir + "/none.yml --out " + dir + "/o",
                               &log),
              3);
    EXPECT_NE(log.find("none.yml"), std::string::npos) << log;
    EXPECT_EQ(test::runCommand(cli() + " simulate --dir sideways --out " + dir + "/o", &log), 2);
    EXPECT_EQ(test::runCommand(cli() + " simulate --codec NoSuchCodec --out " + dir + "/o", &log),
              2);
    EXPECT_EQ(test::runCommand(cli() + " simulate --noise maybe --out " + dir + "/o", &log), 2);
    EXPECT_EQ(test::runCommand(cli() + " simulate", &log), 2);  // --out is required
    std::ofstream(dir + "/file") << "x";
    EXPECT_EQ(
        test::runCommand(
            cli() + " simulate --scene " + writeScene(dir) + " --out " + dir + "/file/sub", &log),
        4);
    EXPECT_EQ(test::runCommand(cli() + " evaluate --cloud " + dir + "/c.pcd --truth " + dir, &log),
              3);
    EXPECT_NE(log.find("xyz.tiff"), std::string::npos) << log;
    EXPECT_EQ(test::runCommand(cli() + " simulate --help", &log), 0);
    EXPECT_NE(log.find("--noise"), std::string::npos);
    EXPECT_EQ(test::runCommand(cli() + " evaluate --help", &log), 0);
    EXPECT_NE(log.find("completeness"), std::string::npos);
}

TEST(SimCli, AccuracyWritesATableRowPerCodecAndDirection) {
    const std::string dir = test::makeTempDir("acccli");
    const std::string md = dir + "/sub/accuracy.md";
    std::string log;
    ASSERT_EQ(test::runCommand(cli() + " accuracy --codec PhaseShift2x3 --repeat 1 --scene " +
                                   writeScene(dir) + " --out " + md,
                               &log),
              0)
        << log;
    std::ifstream in(md);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (const char* row : {"| PhaseShift2x3 | h | 6 |", "| PhaseShift2x3 | v | 6 |",
                            "| PhaseShift2x3 | both | 12 |", "## Plane at 500 mm"})
        EXPECT_NE(text.find(row), std::string::npos) << row << "\n" << text;
    // The plane row (the last table) with realistic noise: sub-millimetre RMS, complete.
    const auto last = text.rfind("| PhaseShift2x3 | h | 6 | ");
    ASSERT_NE(last, std::string::npos);
    const double rms =
        std::stod(text.substr(last + std::string("| PhaseShift2x3 | h | 6 | ").size()));
    EXPECT_GT(rms, 0.0);
    EXPECT_LT(rms, 0.5);
    // Written atomically: nothing but the table is left in its folder.
    EXPECT_EQ(std::distance(fs::directory_iterator(dir + "/sub"), fs::directory_iterator()), 1);
    EXPECT_EQ(test::runCommand(cli() + " accuracy --codec NoSuchCodec", &log), 2);
    // The setup paragraph describes the shipped rig here, and any other rig given by --rig.
    EXPECT_NE(text.find("The shipped default virtual rig (camera 1280×1024, projector 1280×800"), std::string::npos)
        << text;
    EXPECT_NE(text.find("mostly along x), so projector rows carry little depth"), std::string::npos) << text;
}

// With --rig the table describes that rig: its sizes and the direction of its baseline (here a
// half-size camera with the projector 150 mm below it, parallel axes).
TEST(SimCli, AccuracyDescribesTheRigItWasGiven) {
    const std::string dir = test::makeTempDir("accrig");
    sl::CalibrationData cal = sim::VirtualRig::loadDefault().calibration;
    cal.frameWidth /= 2, cal.frameHeight /= 2;
    cal.Kc = cv::Matx33d(cal.Kc(0, 0) / 2, 0, (cal.frameWidth - 1) / 2.0, 0, cal.Kc(1, 1) / 2,
                         (cal.frameHeight - 1) / 2.0, 0, 0, 1);
    cal.Rp = cv::Matx33d::eye();
    cal.Tp = cv::Vec3d(0, -150, 0);  // projector centre −Rpᵀ·Tp = (0, 150, 0): below the camera
    fs::create_directories(dir + "/rig");
    cal.save(dir + "/rig/calibration.xml");
    const std::string md = dir + "/accuracy.md";
    std::string log;
    ASSERT_EQ(test::runCommand(cli() + " accuracy --codec PhaseShift2x3 --repeat 1 --rig " + dir +
                                   "/rig --scene " + writeScene(dir) + " --out " + md,
                               &log),
              0)
        << log;
    std::ifstream in(md);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("The rig " + dir + "/rig (camera 640×512, projector 1280×800"), std::string::npos)
        << text;
    EXPECT_EQ(text.find("shipped default"), std::string::npos) << text;
    EXPECT_NE(text.find("baseline 0, 150, 0 mm, mostly along y), so projector columns carry little depth"),
              std::string::npos)
        << text;
}

// An over-exposed capture (the default rig with 2.4 times its responsivity) decodes sparse,
// since the decoders mask clipped samples; `reconstruct` says how many pixels clipped and what
// to do, and keeps quiet about a normal exposure.
TEST(SimCli, ReconstructWarnsOfAnOverExposedCapture) {
    const std::string dir = test::makeTempDir("clipcli");
    fs::create_directories(dir + "/rig");
    sim::VirtualRig::loadDefault().calibration.save(dir + "/rig/calibration.xml");
    std::ofstream(dir + "/rig/rig.yml") << "%YAML:1.0\n---\ncalibration: \"calibration.xml\"\n"
                                           "camera:\n   responsivity: 30.\n";
    std::string log;
    for (const bool bright : {false, true}) {
        const std::string out = dir + (bright ? "/bright" : "/normal");
        ASSERT_EQ(test::runCommand(cli() + " simulate --codec PhaseShift2x3 --scene " + writeScene(dir) + " --out " +
                                       out + (bright ? " --rig " + dir + "/rig/rig.yml" : ""),
                                   &log),
                  0)
            << log;
        const int rc = test::runCommand(cli() + " reconstruct --codec PhaseShift2x3 --calibration " + out +
                                            "/calibration.xml --frames " + out + " --out " + out + "/c.ply",
                                        &log);
        EXPECT_EQ(rc, 0) << log;
        const double clipped = valueOf(log, "clipped");
        if (bright) {
            EXPECT_GT(clipped, 5.0) << log;
            EXPECT_NE(log.find("warning: "), std::string::npos) << log;
            EXPECT_NE(log.find("lower the camera exposure"), std::string::npos) << log;
        } else {
            // The near ball's brightest pixels clip: 0.2 %, below the 1 % that warns.
            EXPECT_GE(clipped, 0.0) << log;
            EXPECT_LT(clipped, 1.0) << log;
            EXPECT_EQ(log.find("warning"), std::string::npos) << log;
        }
    }
}

// The virtual rig's projector has lens distortion (kp k1 = −0.02): `reconstruct` corrects it by
// default, as the application does, and --ignore-projector-distortion gives the original's
// camera-only triangulation, which bends the surface by millimetres at the image edges.
TEST(SimCli, ReconstructCorrectsTheProjectorDistortionByDefault) {
    const std::string dir = test::makeTempDir("kpcli");
    const std::string out = dir + "/out";
    std::string log;
    ASSERT_EQ(test::runCommand(cli() + " simulate --codec PhaseShiftNStep --scene " + writeScene(dir) + " --out " + out,
                               &log),
              0)
        << log;
    const std::string base = cli() + " reconstruct --codec PhaseShiftNStep --calibration " + out +
                             "/calibration.xml --frames " + out;
    ASSERT_EQ(test::runCommand(base + " --out " + dir + "/a.pcd", &log), 0) << log;
    EXPECT_NE(log.find("projector distortion corrected"), std::string::npos) << log;
    ASSERT_EQ(test::runCommand(base + " --ignore-projector-distortion --out " + dir + "/b.pcd", &log), 0) << log;
    EXPECT_NE(log.find("projector distortion ignored"), std::string::npos) << log;
    EXPECT_EQ(test::runCommand(base + " --ignore-projector-distortion --correct-projector-distortion --out " + dir +
                                   "/c.pcd",
                               &log),
              2)
        << log;
    std::string a, b;
    ASSERT_EQ(test::runCommand(cli() + " evaluate --cloud " + dir + "/a.pcd --truth " + out, &a), 0) << a;
    ASSERT_EQ(test::runCommand(cli() + " evaluate --cloud " + dir + "/b.pcd --truth " + out, &b), 0) << b;
    std::printf("[ kp ] corrected: rms %.3f mm, outliers %.2f %%; ignored: rms %.3f mm, outliers %.2f %%\n",
                valueOf(a, "rms_mm"), valueOf(a, "outlier_percent"), valueOf(b, "rms_mm"),
                valueOf(b, "outlier_percent"));
    // NStep's noise on this scene is about 0.1 mm (docs/accuracy.md).
    EXPECT_LT(valueOf(a, "rms_mm"), 0.3) << a;
    EXPECT_LT(valueOf(a, "outlier_percent"), 0.5) << a;
    EXPECT_GT(valueOf(b, "rms_mm"), 3 * valueOf(a, "rms_mm")) << b;
}
