// slstudio-cli end to end: help on every command, exit codes, and the bad-input cases of
// `reconstruct` (message, exit code and no output file).
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/calibration/calibration_data.h"
#include "core/io/frame_sequence_io.h"
#include "core/io/point_cloud_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace sl {
namespace {

int cli(const std::string& args, std::string* out = nullptr) {
    return test::runCommand("'" + test::cliPath() + "' " + args, out);
}

TEST(Cli, EveryCommandHasHelp) {
    std::string out;
    ASSERT_EQ(cli("--help", &out), 0);
    for (const char* cmd : {"codecs", "patterns", "reconstruct"}) {
        EXPECT_NE(out.find(cmd), std::string::npos) << cmd;
        std::string help;
        EXPECT_EQ(cli(std::string(cmd) + " --help", &help), 0) << cmd;
        EXPECT_NE(help.find("usage: slstudio-cli " + std::string(cmd)), std::string::npos) << help;
    }
    // Every listed command answers --help with its usage.
    std::istringstream lines(out);
    std::string line;
    bool inList = false;
    int listed = 0;
    while (std::getline(lines, line)) {
        if (line == "commands:") { inList = true; continue; }
        if (inList && line.empty()) break;
        if (!inList) continue;
        std::istringstream ls(line);
        std::string name;
        ls >> name;
        std::string help;
        EXPECT_EQ(cli(name + " --help", &help), 0) << name;
        EXPECT_NE(help.find("usage:"), std::string::npos) << name;
        ++listed;
    }
    EXPECT_GE(listed, 3);
    EXPECT_EQ(cli("frobnicate", &out), 2);
    EXPECT_EQ(cli("patterns --codec PhaseShift2x3", &out), 2);
    EXPECT_NE(out.find("--screen"), std::string::npos) << out;
}

TEST(Cli, CodecsListsEveryRegisteredCodec) {
    std::string out;
    ASSERT_EQ(cli("codecs", &out), 0);
    for (const auto& name : CodecRegistry::instance().names())
        EXPECT_NE(out.find(name), std::string::npos) << name;
    EXPECT_NE(out.find("PhaseShift2x3              6     6    12"), std::string::npos) << out;
    EXPECT_EQ(out.find("Calibration"), std::string::npos);
}

TEST(Cli, PatternsWritesFullScreenImages) {
    const std::string dir = test::makeTempDir("patterns");
    std::string out;
    ASSERT_EQ(cli("patterns --codec GrayCode --screen 640x400 --dir both --out " + dir, &out), 0) << out;
    int n = 0;
    for (auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ".png";
    EXPECT_EQ(n, 2 + 10 + 6);
    const cv::Mat p = cv::imread(dir + "/pattern_02.png", cv::IMREAD_UNCHANGED);
    ASSERT_EQ(p.size(), cv::Size(640, 400));
    EXPECT_EQ(p.type(), CV_8U);
    // Most significant column bit: left half dark, right half bright.
    EXPECT_EQ(p.at<uchar>(200, 100), 0);
    EXPECT_EQ(p.at<uchar>(200, 600), 255);
    EXPECT_EQ(cli("patterns --codec Nope --screen 640x400 --out " + dir, &out), 2);
    EXPECT_NE(out.find("unknown codec 'Nope'"), std::string::npos) << out;
}

class CliReconstruct : public ::testing::Test {
protected:
    void SetUp() override {
        dir_ = test::makeTempDir("recon");
        // A small synthetic rig: calibration for 64x48 frames.
        CalibrationData c;
        c.Kc = {80, 0, 31.5, 0, 80, 23.5, 0, 0, 1};
        c.Kp = {100, 0, 64, 0, 100, 40, 0, 0, 1};
        c.Tp = {50, 0, 0};
        c.frameWidth = 64;
        c.frameHeight = 48;
        c.screenResX = 128;
        c.screenResY = 80;
        c.save(dir_ + "/calibration.xml");
        FrameSequence f;
        for (int i = 0; i < 6; ++i) f.push_back(cv::Mat(48, 64, CV_8U, cv::Scalar(100 + 20 * (i % 3))));
        writeFrameSequence(dir_ + "/good", f);
    }
    std::string run(const std::string& frames, const std::string& cal, int expectRc,
                    const std::string& outFile) {
        std::string out;
        EXPECT_EQ(cli("reconstruct --calibration " + cal + " --frames " + frames + " --out " + outFile, &out),
                  expectRc) << out;
        return out;
    }
    std::string dir_;
};

TEST_F(CliReconstruct, BadInputsGiveMessagesAndNoOutput) {
    const std::string out = dir_ + "/cloud.ply";
    // Wrong frame count.
    {
        FrameSequence f(5, cv::Mat(48, 64, CV_8U, cv::Scalar(100)));
        writeFrameSequence(dir_ + "/five", f);
        const std::string m = run(dir_ + "/five", dir_ + "/calibration.xml", 3, out);
        EXPECT_NE(m.find("5 frames"), std::string::npos) << m;
        EXPECT_NE(m.find("6 are needed"), std::string::npos) << m;
    }
    // Frame size differs from the calibration.
    {
        FrameSequence f(6, cv::Mat(40, 60, CV_8U, cv::Scalar(100)));
        writeFrameSequence(dir_ + "/small", f);
        const std::string m = run(dir_ + "/small", dir_ + "/calibration.xml", 3, out);
        EXPECT_NE(m.find("60x40"), std::string::npos) << m;
        EXPECT_NE(m.find("64x48"), std::string::npos) << m;
    }
    // Unreadable frame.
    {
        fs::copy(dir_ + "/good", dir_ + "/corrupt");
        std::ofstream(dir_ + "/corrupt/frameSeq_03.bmp") << "garbage";
        const std::string m = run(dir_ + "/corrupt", dir_ + "/calibration.xml", 3, out);
        EXPECT_NE(m.find("frameSeq_03.bmp"), std::string::npos) << m;
    }
    // Missing and corrupt calibration.
    {
        std::string m = run(dir_ + "/good", dir_ + "/none.xml", 3, out);
        EXPECT_NE(m.find("none.xml"), std::string::npos) << m;
        std::ofstream(dir_ + "/bad.xml") << "<?xml version=\"1.0\"?><opencv_storage><Kc>1</Kc></opencv_storage>";
        m = run(dir_ + "/good", dir_ + "/bad.xml", 3, out);
        EXPECT_NE(m.find("bad.xml"), std::string::npos) << m;
        EXPECT_NE(m.find("Kc"), std::string::npos) << m;
    }
    // Flat frames decode to an empty mask: exit 1, nothing written.
    {
        const std::string m = run(dir_ + "/good", dir_ + "/calibration.xml", 1, out);
        EXPECT_NE(m.find("no valid points"), std::string::npos) << m;
    }
    EXPECT_FALSE(fs::exists(out));
}

TEST(CliRealData, ReconstructsSkull2x3) {
    SL_REQUIRE_EXAMPLE_DATA();
    const std::string dir = test::makeTempDir("skull");
    std::string out;
    const std::string cmd = "reconstruct --codec PhaseShift2x3 --dir h --calibration " +
                            test::examplePath("calibration/calibration.xml") + " --frames " +
                            test::examplePath("skull_2x3") + " --out " + dir + "/skull.pcd --up " +
                            dir + "/up.tif --mask " + dir + "/mask.png --shading " + dir + "/shading.png";
    ASSERT_EQ(cli(cmd, &out), 0) << out;
    EXPECT_NE(out.find("valid points:"), std::string::npos);
    EXPECT_NE(out.find("decode:"), std::string::npos);
    EXPECT_NE(out.find("triangulate:"), std::string::npos);
    const PointCloud cloud = readPointCloud(dir + "/skull.pcd");
    ASSERT_EQ(cloud.size(), cv::Size(1688, 1352));
    const cv::Vec3f p = cloud.xyz.at<cv::Vec3f>(500, 1300);
    EXPECT_LT(cv::norm(cv::Vec3d(p[0], p[1], p[2]) - cv::Vec3d(88.0, -33.8, 422.3)), 1.0);
    const cv::Mat up = cv::imread(dir + "/up.tif", cv::IMREAD_UNCHANGED);
    ASSERT_EQ(up.type(), CV_32F);
    const cv::Mat mask = cv::imread(dir + "/mask.png", cv::IMREAD_UNCHANGED);
    EXPECT_EQ(cv::countNonZero(mask), cloud.countValid());
}

// --repeat reports the steady state (median after the first call) and gives the same cloud;
// --repeat and --threads outside their ranges are usage errors.
TEST(CliRealData, RepeatReportsTheSteadyStateAndKeepsTheResult) {
    SL_REQUIRE_EXAMPLE_DATA();
    const std::string dir = test::makeTempDir("repeat");
    const std::string base = "reconstruct --codec PhaseShift2x3 --dir h --calibration " +
                             test::examplePath("calibration/calibration.xml") + " --frames " +
                             test::examplePath("skull_2x3");
    std::string out;
    ASSERT_EQ(cli(base + " --out " + dir + "/a.pcd --repeat 3 --threads 1", &out), 0) << out;
    EXPECT_NE(out.find("(1 thread, "), std::string::npos) << out;
    EXPECT_NE(out.find("median of 2 after the first"), std::string::npos) << out;
    ASSERT_EQ(cli(base + " --out " + dir + "/b.pcd", &out), 0) << out;
    EXPECT_NE(out.find("one cold call"), std::string::npos) << out;
    const PointCloud a = readPointCloud(dir + "/a.pcd"), b = readPointCloud(dir + "/b.pcd");
    EXPECT_EQ(a.countValid(), b.countValid());
    for (const char* bad : {" --repeat 0", " --repeat x", " --threads 0"}) {
        EXPECT_EQ(cli(base + " --out " + dir + "/c.pcd" + bad, &out), 2) << bad << ": " << out;
        EXPECT_FALSE(fs::exists(dir + "/c.pcd")) << bad;
    }
}

}  // namespace
}  // namespace sl
