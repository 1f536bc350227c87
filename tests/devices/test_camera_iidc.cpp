// The IIDC (libdc1394) backend without a camera on the bus: it is registered, enumeration
// returns (an empty list here) instead of failing, and opening a camera that is not there, or
// an id that is not a GUID, is a DeviceError naming the backend and the id.
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "devices/camera.h"

namespace sl {
namespace {

#ifdef SLSTUDIO_HAVE_DC1394

TEST(CameraIidc, IsRegisteredAndEnumerates) {
    const CameraBackend* b = CameraRegistry::instance().find("iidc");
    ASSERT_NE(b, nullptr);
    std::vector<CameraInfo> cams;
    ASSERT_NO_THROW(cams = b->enumerate());
    for (const CameraInfo& c : cams) {
        EXPECT_EQ(c.backend, "iidc");
        EXPECT_EQ(c.id.size(), 16u) << c.id;  // the GUID in hexadecimal
    }
}

TEST(CameraIidc, MissingCameraAndBadIdsAreClearErrors) {
    const std::vector<CameraInfo> cams = CameraRegistry::instance().find("iidc")->enumerate();
    if (!cams.empty()) GTEST_SKIP() << "an IIDC camera is connected";
    for (const std::string id : {"00b09d0100a01ac5", "not-a-guid", "", "12zz"}) {
        try {
            CameraRegistry::instance().create("iidc", id, TriggerMode::Software);
            ADD_FAILURE() << "opening IIDC camera '" << id << "' without hardware did not fail";
        } catch (const DeviceError& e) {
            const std::string m = e.what();
            EXPECT_NE(m.find("IIDC camera '" + id + "'"), std::string::npos) << m;
            std::printf("[ iidc ] %s\n", m.c_str());
        }
    }
}

#else

TEST(CameraIidc, NotBuilt) { GTEST_SKIP() << "libdc1394 was not found at configure time"; }

#endif

}  // namespace
}  // namespace sl
