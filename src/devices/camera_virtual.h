// The virtual camera: renders, with the virtual scanner, what the virtual projector of the
// same id currently shows (see core/sim/virtual_stage.h). Registered as camera backend
// "virtual"; the id selects the stage ("default").
#pragma once

#include <memory>

#include "core/sim/virtual_stage.h"
#include "devices/camera.h"

namespace sl {

class CameraVirtual : public Camera {
  public:
    explicit CameraVirtual(const std::string& id = "default",
                           TriggerMode mode = TriggerMode::Software);

    CameraInfo info() const override;
    void startCapture() override;
    void stopCapture() override;
    bool isCapturing() const override { return capturing_; }
    TriggerMode triggerMode() const override { return mode_; }
    void setTriggerMode(TriggerMode mode) override { mode_ = mode; }
    CameraSettings settings() const override { return settings_; }
    // Shutter (ms) and gain (dB) replace the rig's exposure and gain.
    void setSettings(const CameraSettings& s) override;
    cv::Size frameSize() const override;
    // Renders one frame of what is shown now. Noise realisation k for the k-th frame since
    // startCapture, so a sequence matches `slstudio-cli simulate` frame for frame.
    std::optional<CameraFrame> getFrame(std::chrono::milliseconds timeout) override;

    std::shared_ptr<sim::VirtualStage> stage() const { return stage_; }

  private:
    std::string id_;
    std::shared_ptr<sim::VirtualStage> stage_;
    TriggerMode mode_;
    CameraSettings settings_;
    bool capturing_ = false;
    std::uint64_t frameIndex_ = 0;
};

}  // namespace sl
