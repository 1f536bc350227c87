// The virtual camera + projector driven through the device interfaces, and the file camera.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/codec/codec.h"
#include "core/io/frame_sequence_io.h"
#include "core/sim/virtual_stage.h"
#include "core/triangulation/triangulator.h"
#include "devices/camera_files.h"
#include "devices/camera_virtual.h"
#include "devices/projector_virtual.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace sl;

namespace {

FrameSequence scanThroughDevices(Camera& cam, Projector& proj, const Encoder& enc) {
    std::vector<cv::Mat> patterns;
    for (int k = 0; k < enc.numPatterns(); ++k) patterns.push_back(enc.fullPattern(k));
    proj.setPatterns(patterns);
    cam.startCapture();
    FrameSequence frames;
    for (int k = 0; k < enc.numPatterns(); ++k) {
        proj.displayPattern(k);
        auto f = cam.getFrame(std::chrono::milliseconds(1000));
        EXPECT_TRUE(f.has_value());
        if (!f) return {};
        frames.push_back(f->image);
    }
    cam.stopCapture();
    return frames;
}

PointCloud reconstruct(const FrameSequence& frames, const CalibrationData& cal) {
    const CodecParams p{cal.screenResX, cal.screenResY, CodecDir::Horizontal};
    const auto dec = CodecRegistry::instance().createDecoder("PhaseShift2x3", p);
    TriangulatorOptions opt;
    opt.correctProjectorDistortion = true;
    return Triangulator(cal, opt).triangulate(dec->decode(frames));
}

std::shared_ptr<const sim::VirtualScanner> planeScanner() {
    sim::VirtualRig rig = sim::VirtualRig::loadDefault();
    rig.radiometry.noise = false;
    sim::Scene s;
    s.surfaces.push_back(sim::Surface::plane(sim::Pose{cv::Matx33d::eye(), {0, 0, 500}}));
    return std::make_shared<const sim::VirtualScanner>(rig, s);
}

}  // namespace

TEST(VirtualDevices, BackendsAreRegistered) {
    EXPECT_NE(CameraRegistry::instance().find("virtual"), nullptr);
    EXPECT_NE(CameraRegistry::instance().find("files"), nullptr);
    EXPECT_NE(ProjectorRegistry::instance().find("virtual"), nullptr);
    bool listed = false;
    for (const auto& c : CameraRegistry::instance().enumerateAll())
        listed = listed || (c.backend == "virtual" && c.id == "default");
    EXPECT_TRUE(listed);
}

// The acceptance test of the devices: one PhaseShift2x3 sequence through the interfaces gives
// exactly the frames (and so the cloud) that `slstudio-cli simulate` writes.
TEST(VirtualDevices, PairThroughInterfacesMatchesSimulateOutput) {
    auto cam = CameraRegistry::instance().create("virtual", "default", TriggerMode::Software);
    auto proj = ProjectorRegistry::instance().create("virtual", "default");
    ASSERT_EQ(proj->screenSize(), cv::Size(1280, 800));
    ASSERT_EQ(cam->frameSize(), cv::Size(1280, 1024));
    const CodecParams p{proj->screenSize().width, proj->screenSize().height, CodecDir::Horizontal};
    const auto enc = CodecRegistry::instance().createEncoder("PhaseShift2x3", p);
    const FrameSequence live = scanThroughDevices(*cam, *proj, *enc);
    ASSERT_EQ(live.size(), 6u);

    const std::string out = test::makeTempDir("devsim");
    std::string log;
    ASSERT_EQ(test::runCommand(
                  test::cliPath() + " simulate --codec PhaseShift2x3 --dir h --out " + out, &log),
              0)
        << log;
    const FrameSequence written = readFrameSequence(out);
    ASSERT_EQ(written.size(), live.size());
    for (size_t k = 0; k < live.size(); ++k)
        EXPECT_EQ(cv::norm(live[k], written[k], cv::NORM_INF), 0) << "frame " << k;

    const CalibrationData cal = CalibrationData::load(out + "/calibration.xml");
    const PointCloud a = reconstruct(live, cal), b = reconstruct(written, cal);
    ASSERT_GT(a.countValid(), 500000);
    EXPECT_EQ(a.countValid(), b.countValid());
    cv::Mat xa = a.xyz.clone(), xb = b.xyz.clone();
    cv::patchNaNs(xa, 0);
    cv::patchNaNs(xb, 0);
    EXPECT_EQ(cv::norm(xa, xb, cv::NORM_INF), 0);
}

TEST(VirtualDevices, CameraSeesWhatTheProjectorOfItsStageShows) {
    sim::VirtualStage::get("plane-test")->setScanner(planeScanner());
    CameraVirtual cam("plane-test");
    ProjectorVirtual proj("plane-test");
    cam.startCapture();
    proj.displayBlack();
    const cv::Mat black = cam.getFrame(std::chrono::milliseconds(100))->image;
    proj.displayWhite();
    const cv::Mat white = cam.getFrame(std::chrono::milliseconds(100))->image;
    EXPECT_GT(cv::mean(white)[0], cv::mean(black)[0] + 50);
    // Another stage is unaffected.
    ProjectorVirtual other("plane-test-2");
    other.displayBlack();
    EXPECT_GT(cv::mean(cam.getFrame(std::chrono::milliseconds(100))->image)[0],
              cv::mean(black)[0] + 50);
    // Shorter shutter -> darker frame (the signal scales with exposure above the black level).
    CameraSettings s = cam.settings();
    const double black0 = sim::VirtualRig::loadDefault().radiometry.camera.blackLevelDn;
    const double full = cv::mean(white)[0] - black0;
    s.shutterMs /= 2;
    cam.setSettings(s);
    const double half = cv::mean(cam.getFrame(std::chrono::milliseconds(100))->image)[0] - black0;
    EXPECT_NEAR(half / full, 0.5, 0.02);
    EXPECT_THROW(cam.setSettings({-1, 0}), DeviceError);
}

TEST(VirtualDevices, BadUseGivesDeviceErrors) {
    sim::VirtualStage::get("plane-test")->setScanner(planeScanner());
    CameraVirtual cam("plane-test");
    ProjectorVirtual proj("plane-test");
    EXPECT_THROW(cam.getFrame(std::chrono::milliseconds(10)), DeviceError);  // not started
    EXPECT_THROW(proj.displayPattern(0), DeviceError);                       // nothing uploaded
    EXPECT_THROW(proj.setPatterns({cv::Mat(2000, 2000, CV_8U, cv::Scalar(0))}), DeviceError);
    EXPECT_THROW(proj.setPatterns({cv::Mat(10, 10, CV_32F, cv::Scalar(0))}), DeviceError);
    proj.setPatterns({cv::Mat(1, 1, CV_8U, cv::Scalar(9))});
    EXPECT_THROW(proj.displayPattern(1), DeviceError);
    EXPECT_NO_THROW(proj.displayPattern(0));
}

TEST(FileCamera, ReplaysAFolderCyclically) {
    const std::string dir = test::makeTempDir("filecam");
    FrameSequence frames;
    for (int k = 0; k < 3; ++k) frames.push_back(cv::Mat(48, 64, CV_8U, cv::Scalar(10 + 40 * k)));
    frames[1].at<uchar>(5, 7) = 200;
    writeFrameSequence(dir, frames);
    auto cam = CameraRegistry::instance().create("files", dir, TriggerMode::Software);
    EXPECT_EQ(cam->frameSize(), cv::Size(64, 48));
    cam->startCapture();
    for (int k = 0; k < 7; ++k) {
        auto f = cam->getFrame(std::chrono::milliseconds(10));
        ASSERT_TRUE(f);
        EXPECT_EQ(cv::norm(f->image, frames[k % 3], cv::NORM_INF), 0) << k;
        EXPECT_EQ(f->flags, k % 3 == 0 ? 1u : 0u) << k;
    }
    // Restarting begins at the first frame again.
    cam->startCapture();
    EXPECT_EQ(
        cv::norm(cam->getFrame(std::chrono::milliseconds(10))->image, frames[0], cv::NORM_INF), 0);
}

TEST(FileCamera, MissingOrEmptyFolderIsAClearError) {
    const std::string missing = test::makeTempDir("filecam2") + "/absent";
    try {
        CameraFiles cam(missing);
        ADD_FAILURE() << "no error";
    } catch (const DeviceError& e) {
        EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
    }
    const std::string empty = test::makeTempDir("filecam3");
    EXPECT_THROW(CameraFiles cam(empty), DeviceError);
    EXPECT_THROW(CameraRegistry::instance().create("files", "", TriggerMode::Software),
                 DeviceError);
}
