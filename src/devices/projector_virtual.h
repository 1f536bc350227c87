// The virtual projector: puts patterns on the virtual stage of its id, where the virtual
// camera of the same id sees them. Registered as projector backend "virtual".
#pragma once

#include <memory>

#include "core/sim/virtual_stage.h"
#include "devices/projector.h"

namespace sl {

class ProjectorVirtual : public Projector {
  public:
    explicit ProjectorVirtual(const std::string& id = "default");

    ProjectorInfo info() const override;
    cv::Size screenSize() const override;
    // Full-screen patterns (smaller ones are tiled, spec §1.1). Throws DeviceError.
    void setPatterns(const std::vector<cv::Mat>& patterns) override;
    void displayPattern(int index) override;
    void displayBlack() override;
    void displayWhite() override;
    void displayImage(const cv::Mat& image) override;

    int numPatterns() const { return static_cast<int>(patterns_.size()); }

  private:
    std::string id_;
    std::shared_ptr<sim::VirtualStage> stage_;
    std::vector<cv::Mat> patterns_;
};

}  // namespace sl
