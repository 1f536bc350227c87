// The Aravis backend against Aravis's in-process fake GenICam camera (no network, no
// hardware): enumeration, software-triggered frames through the Camera interface, errors.
#include <cstdlib>

#include <gtest/gtest.h>

#include "devices/camera.h"

namespace sl {
namespace {

#ifdef SLSTUDIO_HAVE_ARAVIS

class AravisFake : public ::testing::Test {
protected:
    void SetUp() override { setenv("SLSTUDIO_ARAVIS_FAKE", "1", 1); }
};

TEST_F(AravisFake, EnumeratesTheFakeCamera) {
    const CameraBackend* b = CameraRegistry::instance().find("aravis");
    ASSERT_NE(b, nullptr);
    bool found = false;
    for (const auto& c : b->enumerate()) found = found || c.id == "Fake_1";
    EXPECT_TRUE(found);
}

TEST_F(AravisFake, SoftwareTriggeredFramesThroughTheInterface) {
    auto cam = CameraRegistry::instance().create("aravis", "Fake_1", TriggerMode::Software);
    ASSERT_TRUE(cam);
    const cv::Size size = cam->frameSize();
    EXPECT_GT(size.width, 0);
    EXPECT_GT(size.height, 0);
    cam->setSettings({10.0, 0.0});
    cam->startCapture();
    ASSERT_TRUE(cam->isCapturing());
    int got = 0;
    for (int i = 0; i < 3; ++i) {
        auto f = cam->getFrame(std::chrono::milliseconds(2000));
        if (!f) continue;
        ++got;
        EXPECT_EQ(f->image.type(), CV_8UC1);
        EXPECT_EQ(f->image.size(), size);
        double lo, hi;
        cv::minMaxLoc(f->image, &lo, &hi);
        EXPECT_GT(hi, lo) << "the fake camera draws a test pattern, not a flat image";
    }
    EXPECT_GE(got, 2);
    cam->stopCapture();
    EXPECT_FALSE(cam->isCapturing());
    EXPECT_THROW(cam->getFrame(std::chrono::milliseconds(10)), DeviceError);
}

TEST_F(AravisFake, UnknownDeviceIsAClearError) {
    try {
        CameraRegistry::instance().create("aravis", "NoSuchCamera-42", TriggerMode::Software);
        FAIL() << "no exception";
    } catch (const DeviceError& e) {
        EXPECT_NE(std::string(e.what()).find("NoSuchCamera-42"), std::string::npos) << e.what();
    }
}

#else
TEST(AravisFake, BackendNotBuilt) { GTEST_SKIP() << "built without Aravis"; }
#endif

}  // namespace
}  // namespace sl
