// The projector interface. Backends (virtual, GLFW window, LightCrafter, ...) implement it in
// one file each and register with SL_REGISTER_PROJECTOR_BACKEND.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "devices/camera.h"  // DeviceError

namespace sl {

struct ProjectorInfo {
    std::string backend;  // registry key, e.g. "virtual", "glfw"
    std::string id;       // backend-specific screen id
    std::string label;    // "Screen 1: 1824x1140"
};

class Projector {
public:
    virtual ~Projector() = default;

    virtual ProjectorInfo info() const = 0;
    virtual cv::Size screenSize() const = 0;

    // Uploads a pattern set: full-screen CV_8UC1 (or CV_8UC3) images of screenSize().
    virtual void setPatterns(const std::vector<cv::Mat>& patterns) = 0;
    virtual void displayPattern(int index) = 0;
    virtual void displayBlack() = 0;
    virtual void displayWhite() = 0;
    // Shows an arbitrary image directly (screen-sized).
    virtual void displayImage(const cv::Mat& image) = 0;
    // True when patterns must be flashed beforehand (LC4500); scans then skip setPatterns.
    virtual bool requiresPatternUpload() const { return false; }
};

struct ProjectorBackend {
    std::string name;
    std::string description;
    std::function<std::vector<ProjectorInfo>()> enumerate;
    std::function<std::unique_ptr<Projector>(const std::string& id)> create;
};

class ProjectorRegistry {
public:
    static ProjectorRegistry& instance();
    bool add(ProjectorBackend backend);
    const ProjectorBackend* find(const std::string& name) const;
    std::vector<std::string> names() const;
    std::vector<ProjectorInfo> enumerateAll() const;
    // Throws DeviceError; never returns null.
    std::unique_ptr<Projector> create(const std::string& backend, const std::string& id) const;

private:
    std::vector<ProjectorBackend> backends_;
};

}  // namespace sl

#define SL_REGISTER_PROJECTOR_BACKEND(...)                                                        \
    static const bool SL_DEV_CONCAT(slProjectorBackend_, __LINE__) =                              \
        ::sl::ProjectorRegistry::instance().add(::sl::ProjectorBackend{__VA_ARGS__})
