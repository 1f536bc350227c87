#include "devices/camera_files.h"

#include <chrono>

#include "core/io/frame_sequence_io.h"

namespace sl {

CameraFiles::CameraFiles(const std::string& folder, TriggerMode mode)
    : folder_(folder), mode_(mode) {
    if (folder.empty()) throw DeviceError("file camera: no frame folder given");
    try {
        frames_ = readFrameSequence(folder);
    } catch (const Error& e) {
        throw DeviceError(std::string("file camera: ") + e.what());
    }
    if (frames_.empty()) throw DeviceError("file camera: folder '" + folder + "' holds no frames");
}

CameraInfo CameraFiles::info() const {
    return {"files", folder_, "SLStudio", "Frame files (" + folder_ + ")"};
}

void CameraFiles::startCapture() {
    capturing_ = true;
    next_ = 0;
}

cv::Size CameraFiles::frameSize() const {
    return frames_.front().size();
}

std::optional<CameraFrame> CameraFiles::getFrame(std::chrono::milliseconds) {
    if (!capturing_)
        throw DeviceError("file camera '" + folder_ + "': getFrame before startCapture");
    CameraFrame f;
    f.flags = next_ == 0 ? 1u : 0u;
    f.image = frames_[next_].clone();
    next_ = (next_ + 1) % frames_.size();
    f.timestampMs = std::chrono::duration<double, std::milli>(
                        std::chrono::steady_clock::now().time_since_epoch())
                        .count();
    return f;
}

SL_REGISTER_CAMERA_BACKEND(
    "files", "Frame files (replays a captured sequence folder)",
    [] { return std::vector<CameraInfo>{}; },
    [](const std::string& id, TriggerMode mode) -> std::unique_ptr<Camera> {
        return std::make_unique<CameraFiles>(id, mode);
    });

}  // namespace sl
