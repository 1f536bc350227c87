// The GLFW projector on the X server the tests run under (Xvfb in CI): patterns are shown
// pixel-exactly, and bad requests are clear errors.
#include <cstdlib>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "devices/projector.h"
#include "support/test_support.h"

namespace sl {
cv::Mat glfwProjectorLastFrame(const Projector& p);

namespace {

#ifdef SLSTUDIO_HAVE_GLFW

bool haveDisplay() {
    const char* d = std::getenv("DISPLAY");
    return d && *d;
}

#define SL_REQUIRE_DISPLAY()                                                          \
    do {                                                                               \
        if (!haveDisplay()) {                                                          \
            if (test::inCi()) FAIL() << "no DISPLAY under CI=true (run under xvfb-run)"; \
            GTEST_SKIP() << "no X display";                                            \
        }                                                                              \
    } while (0)

TEST(ProjectorGlfw, ShowsPatternsPixelExactly) {
    SL_REQUIRE_DISPLAY();
    const auto screens = ProjectorRegistry::instance().find("glfw")->enumerate();
    ASSERT_FALSE(screens.empty());
    auto p = ProjectorRegistry::instance().create("glfw", screens[0].id);
    const cv::Size s = p->screenSize();
    ASSERT_GT(s.area(), 0);
    cv::Mat ramp(s, CV_8U), checker(s, CV_8U);
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < s.width; ++x) {
            ramp.at<uchar>(y, x) = static_cast<uchar>((x + 3 * y) % 256);
            checker.at<uchar>(y, x) = ((x / 7 + y / 5) % 2) ? 255 : 0;
        }
    p->setPatterns({ramp, checker});
    p->displayPattern(1);
    EXPECT_EQ(cv::norm(glfwProjectorLastFrame(*p), checker, cv::NORM_INF), 0.0);
    p->displayPattern(0);
    EXPECT_EQ(cv::norm(glfwProjectorLastFrame(*p), ramp, cv::NORM_INF), 0.0);
    p->displayWhite();
    EXPECT_EQ(cv::countNonZero(glfwProjectorLastFrame(*p) != 255), 0);
    p->displayBlack();
    EXPECT_EQ(cv::countNonZero(glfwProjectorLastFrame(*p)), 0);
    EXPECT_THROW(p->displayPattern(2), DeviceError);
    EXPECT_THROW(p->setPatterns({cv::Mat(10, 10, CV_8U, cv::Scalar(0))}), DeviceError);
}

TEST(ProjectorGlfw, BadScreenIdsAreClearErrors) {
    SL_REQUIRE_DISPLAY();
    EXPECT_THROW(ProjectorRegistry::instance().create("glfw", "99"), DeviceError);
    try {
        ProjectorRegistry::instance().create("glfw", "left");
        FAIL() << "no exception";
    } catch (const DeviceError& e) {
        EXPECT_NE(std::string(e.what()).find("left"), std::string::npos);
    }
}

#else
TEST(ProjectorGlfw, BackendNotBuilt) { GTEST_SKIP() << "built without GLFW"; }
#endif

}  // namespace
}  // namespace sl
