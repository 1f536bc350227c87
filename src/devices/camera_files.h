// A camera that replays a folder of captured frames (`frameSeq_XX.*` or
// `patternFrames_XX.*`, natural order), cyclically, one per getFrame. Registered as camera
// backend "files"; the id is the folder.
#pragma once

#include "core/codec/codec.h"
#include "devices/camera.h"

namespace sl {

class CameraFiles : public Camera {
  public:
    // Reads the folder now. Throws DeviceError naming the folder and the problem.
    explicit CameraFiles(const std::string& folder, TriggerMode mode = TriggerMode::Software);

    CameraInfo info() const override;
    void startCapture() override;
    void stopCapture() override { capturing_ = false; }
    bool isCapturing() const override { return capturing_; }
    TriggerMode triggerMode() const override { return mode_; }
    void setTriggerMode(TriggerMode mode) override { mode_ = mode; }
    CameraSettings settings() const override { return settings_; }
    void setSettings(const CameraSettings& s) override { settings_ = s; }  // no effect
    cv::Size frameSize() const override;
    // The next frame; flags = 1 on the first frame of each pass through the folder.
    std::optional<CameraFrame> getFrame(std::chrono::milliseconds timeout) override;

    int numFrames() const { return static_cast<int>(frames_.size()); }

  private:
    std::string folder_;
    FrameSequence frames_;
    TriggerMode mode_;
    CameraSettings settings_;
    bool capturing_ = false;
    size_t next_ = 0;
};

}  // namespace sl
