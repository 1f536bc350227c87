// The in-process meeting point of a virtual camera and a virtual projector: devices opened
// with the same id share one stage. The projector puts a pattern on it; the camera renders,
// through the stage's VirtualScanner, whatever is shown at the moment of the exposure.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>

#include "core/sim/virtual_scanner.h"

namespace sl::sim {

class VirtualStage {
  public:
    // The stage for `id` ("default" unless told otherwise); created on first use. Its
    // scanner is the shipped default rig and scene until setScanner is called.
    static std::shared_ptr<VirtualStage> get(const std::string& id = "default");

    // Loads the default scanner on first use (slow: the per-pixel geometry is computed).
    // Throws SimError when the default resources are missing.
    std::shared_ptr<const VirtualScanner> scanner();
    void setScanner(std::shared_ptr<const VirtualScanner> scanner);

    // What the projector shows now (CV_8UC1, projector screen size); black initially.
    void show(const cv::Mat& screenPattern);
    cv::Mat shown();

    const std::string& id() const { return id_; }

    explicit VirtualStage(std::string id) : id_(std::move(id)) {}

  private:
    std::string id_;
    std::mutex mutex_;
    std::shared_ptr<const VirtualScanner> scanner_;
    cv::Mat shown_;
};

}  // namespace sl::sim
