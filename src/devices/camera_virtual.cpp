#include "devices/camera_virtual.h"

#include <chrono>

namespace sl {

CameraVirtual::CameraVirtual(const std::string& id, TriggerMode mode)
    : id_(id.empty() ? "default" : id), stage_(sim::VirtualStage::get(id_)), mode_(mode) {
    try {
        const auto& cam = stage_->scanner()->rig().radiometry.camera;
        settings_.shutterMs = cam.exposureMs;
        settings_.gain = cam.gainDb;
    } catch (const Error& e) {
        throw DeviceError("virtual camera '" + id_ + "': " + e.what());
    }
}

CameraInfo CameraVirtual::info() const {
    const cv::Size s = frameSize();
    return {"virtual", id_, "SLStudio",
            "Virtual camera " + std::to_string(s.width) + "x" + std::to_string(s.height)};
}

void CameraVirtual::startCapture() {
    capturing_ = true;
    frameIndex_ = 0;
}

void CameraVirtual::stopCapture() {
    capturing_ = false;
}

void CameraVirtual::setSettings(const CameraSettings& s) {
    if (!(s.shutterMs > 0) || s.shutterMs > 1e6)
        throw DeviceError("virtual camera '" + id_ + "': shutter must be in (0, 1e6] ms");
    if (s.gain < -40 || s.gain > 60)
        throw DeviceError("virtual camera '" + id_ + "': gain must be in [-40, 60] dB");
    settings_ = s;
}

cv::Size CameraVirtual::frameSize() const {
    return stage_->scanner()->cameraSize();
}

std::optional<CameraFrame> CameraVirtual::getFrame(std::chrono::milliseconds) {
    if (!capturing_)
        throw DeviceError("virtual camera '" + id_ + "': getFrame before startCapture");
    const auto scanner = stage_->scanner();
    sim::CameraRadiometry cam = scanner->rig().radiometry.camera;
    cam.exposureMs = settings_.shutterMs;
    cam.gainDb = settings_.gain;
    CameraFrame f;
    scanner->render(stage_->shown(), frameIndex_++, cam, f.image);
    f.timestampMs = std::chrono::duration<double, std::milli>(
                        std::chrono::steady_clock::now().time_since_epoch())
                        .count();
    return f;
}

SL_REGISTER_CAMERA_BACKEND(
    "virtual", "Virtual camera (renders the virtual scanner's scene)",
    [] {
        return std::vector<CameraInfo>{
            {"virtual", "default", "SLStudio", "Virtual camera (virtual scanner)"}};
    },
    [](const std::string& id, TriggerMode mode) -> std::unique_ptr<Camera> {
        return std::make_unique<CameraVirtual>(id, mode);
    });

}  // namespace sl
