// `slstudio-cli calibrate` end to end on the shipped sequences (folder of calseqN folders).
#include <gtest/gtest.h>

#include "core/calibration/calibration_data.h"
#include "support/test_support.h"

namespace sl {
namespace {

TEST(CliCalibrate, CalibratesShippedSequences) {
    SL_REQUIRE_EXAMPLE_DATA();
    const std::string dir = test::makeTempDir("cli-calibrate");
    // Three sequence folders given one by one (a parent folder of sequences works too).
    const std::string cmd = test::cliPath() + " calibrate --frames " +
                            test::examplePath("calibration/calseq1") + " " +
                            test::examplePath("calibration/calseq3") + " " +
                            test::examplePath("calibration/calseq5") +
                            " --target checkerboard --rows 9 --cols 13 --size 10 --screen 1824x1140"
                            " --out " + dir + "/calibration.xml --export " + dir + "/c.slcalib " +
                            dir + "/c.m --residuals " + dir + "/res";
    std::string out;
    ASSERT_EQ(test::runCommand(cmd, &out), 0) << out;
    EXPECT_NE(out.find("Views: 3 given, 3 used"), std::string::npos) << out;
    EXPECT_NE(out.find("calseq5"), std::string::npos);
    const CalibrationData c = CalibrationData::load(dir + "/calibration.xml");
    const CalibrationData s = CalibrationData::load(test::examplePath("calibration/calibration.xml"));
    EXPECT_NEAR(c.Kc(0, 0) / s.Kc(0, 0), 1.0, 0.02);
    EXPECT_LE(c.cam_error, 0.4);
    std::string ignored;
    EXPECT_EQ(test::runCommand("test -s " + dir + "/res/calib-residuals-calseq1.png", &ignored), 0);
    EXPECT_EQ(test::runCommand("test -s " + dir + "/c.slcalib", &ignored), 0);
}

TEST(CliCalibrate, UsageErrorsAndTooFewViews) {
    std::string out;
    EXPECT_EQ(test::runCommand(test::cliPath() + " calibrate --frames x --rows 9 --cols 13 --size 10 --out y.xml", &out), 2)
        << out;
    EXPECT_NE(out.find("--screen"), std::string::npos) << out;
    EXPECT_EQ(test::runCommand(test::cliPath() + " calibrate --frames x --rows 9 --cols 13 --size 10 "
                               "--screen 1824x1140 --target hexagons --out y.xml", &out), 2);
    EXPECT_NE(out.find("hexagons"), std::string::npos) << out;
    // A folder that does not exist: the view is reported, and with no usable view it fails.
    const std::string dir = test::makeTempDir("cli-calibrate-bad");
    EXPECT_EQ(test::runCommand(test::cliPath() + " calibrate --frames " + dir + "/missing --rows 9 "
                               "--cols 13 --size 10 --screen 1824x1140 --out " + dir + "/c.xml", &out), 1)
        << out;
    EXPECT_NE(out.find("missing"), std::string::npos) << out;
    EXPECT_NE(out.find("at least 3 usable views"), std::string::npos) << out;
}

}  // namespace
}  // namespace sl

namespace sl {
namespace {

// `simulate --calibration-set` renders a calibration set that `calibrate` accepts.
TEST(CliCalibrate, SimulateRendersACalibrationSet) {
    const std::string dir = test::makeTempDir("simcal");
    std::string out;
    ASSERT_EQ(test::runCommand(test::cliPath() + " simulate --calibration-set --out " + dir +
                                   "/set --poses 3 --no-background",
                               &out),
              0)
        << out;
    for (int i = 1; i <= 3; ++i) {
        const std::string seq = dir + "/set/calseq" + std::to_string(i);
        EXPECT_EQ(test::runCommand("test -s " + seq + "/frameSeq_00.png && test -s " + seq +
                                   "/frameSeq_11.png && ! test -e " + seq + "/frameSeq_12.png"),
                  0)
            << seq;
    }
    EXPECT_EQ(test::runCommand("test -s " + dir + "/set/true_calibration.xml"), 0);
    EXPECT_EQ(test::runCommand(test::cliPath() + " simulate --calibration-set --out " + dir +
                                   "/bad --poses 3 --codec GrayCode",
                               &out),
              2)
        << out;
}

}  // namespace
}  // namespace sl
