#include "devices/projector_virtual.h"

namespace sl {

ProjectorVirtual::ProjectorVirtual(const std::string& id)
    : id_(id.empty() ? "default" : id), stage_(sim::VirtualStage::get(id_)) {
    try {
        stage_->scanner();
    } catch (const Error& e) {
        throw DeviceError("virtual projector '" + id_ + "': " + e.what());
    }
}

ProjectorInfo ProjectorVirtual::info() const {
    const cv::Size s = screenSize();
    return {"virtual", id_,
            "Virtual projector " + std::to_string(s.width) + "x" + std::to_string(s.height)};
}

cv::Size ProjectorVirtual::screenSize() const {
    return stage_->scanner()->projectorSize();
}

void ProjectorVirtual::setPatterns(const std::vector<cv::Mat>& patterns) {
    std::vector<cv::Mat> tiled;
    tiled.reserve(patterns.size());
    const cv::Size screen = screenSize();
    for (size_t i = 0; i < patterns.size(); ++i) {
        const cv::Mat& p = patterns[i];
        if (p.cols > screen.width || p.rows > screen.height)
            throw DeviceError("virtual projector '" + id_ + "': pattern " + std::to_string(i) +
                              " is " + std::to_string(p.cols) + "x" + std::to_string(p.rows) +
                              ", larger than the screen");
        try {
            tiled.push_back(sim::tilePattern(p, screen));
        } catch (const Error& e) {
            throw DeviceError("virtual projector '" + id_ + "': pattern " + std::to_string(i) +
                              ": " + e.what());
        }
    }
    patterns_ = std::move(tiled);
}

void ProjectorVirtual::displayPattern(int index) {
    if (index < 0 || index >= numPatterns())
        throw DeviceError("virtual projector '" + id_ + "': pattern " + std::to_string(index) +
                          " not uploaded (" + std::to_string(numPatterns()) + " patterns)");
    stage_->show(patterns_[index]);
}

void ProjectorVirtual::displayBlack() {
    stage_->show(cv::Mat::zeros(screenSize(), CV_8U));
}

void ProjectorVirtual::displayWhite() {
    stage_->show(cv::Mat(screenSize(), CV_8U, cv::Scalar(255)));
}

void ProjectorVirtual::displayImage(const cv::Mat& image) {
    try {
        stage_->show(sim::tilePattern(image, screenSize()));
    } catch (const Error& e) {
        throw DeviceError("virtual projector '" + id_ + "': " + e.what());
    }
}

SL_REGISTER_PROJECTOR_BACKEND(
    "virtual", "Virtual projector (lights the virtual scanner's scene)",
    [] {
        return std::vector<ProjectorInfo>{{"virtual", "default", "SLStudio virtual projector"}};
    },
    [](const std::string& id) -> std::unique_ptr<Projector> {
        return std::make_unique<ProjectorVirtual>(id);
    });

}  // namespace sl
