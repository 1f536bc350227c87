#include "core/sim/virtual_stage.h"

#include <map>

namespace sl::sim {

std::shared_ptr<VirtualStage> VirtualStage::get(const std::string& id) {
    static std::mutex mutex;
    static std::map<std::string, std::shared_ptr<VirtualStage>> stages;
    std::lock_guard<std::mutex> lock(mutex);
    auto& s = stages[id];
    if (!s) s = std::make_shared<VirtualStage>(id);
    return s;
}

std::shared_ptr<const VirtualScanner> VirtualStage::scanner() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!scanner_) scanner_ = std::make_shared<const VirtualScanner>(VirtualScanner::loadDefault());
    return scanner_;
}

void VirtualStage::setScanner(std::shared_ptr<const VirtualScanner> scanner) {
    std::lock_guard<std::mutex> lock(mutex_);
    scanner_ = std::move(scanner);
    shown_.release();
}

void VirtualStage::show(const cv::Mat& screenPattern) {
    std::lock_guard<std::mutex> lock(mutex_);
    shown_ = screenPattern;
}

cv::Mat VirtualStage::shown() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!scanner_) scanner_ = std::make_shared<const VirtualScanner>(VirtualScanner::loadDefault());
    if (shown_.empty() || shown_.size() != scanner_->projectorSize())
        shown_ = cv::Mat::zeros(scanner_->projectorSize(), CV_8U);
    return shown_;
}

}  // namespace sl::sim
