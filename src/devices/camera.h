// The camera interface. Backends (virtual, files, IIDC, Aravis, ...) implement it in one file
// each and register with SL_REGISTER_CAMERA_BACKEND next to their definition.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/error.h"

namespace sl {

// A device failed or disappeared; the message names the device.
class DeviceError : public Error {
public:
    using Error::Error;
};

enum class TriggerMode { Software, Hardware };

struct CameraInfo {
    std::string backend;  // registry key, e.g. "virtual", "files", "aravis", "iidc"
    std::string id;       // backend-specific device id used to open it
    std::string vendor;
    std::string model;
    std::string label() const { return vendor + ": " + model; }
};

struct CameraSettings {
    double shutterMs = 16.666;
    double gain = 0.0;
};

struct CameraFrame {
    cv::Mat image;           // CV_8UC1, owned by the frame (never a driver buffer)
    double timestampMs = 0;  // device or host time
    std::uint32_t flags = 0; // non-zero marks the start of a sequence (hardware sync)
};

class Camera {
public:
    virtual ~Camera() = default;

    virtual CameraInfo info() const = 0;
    virtual void startCapture() = 0;
    virtual void stopCapture() = 0;
    virtual bool isCapturing() const = 0;

    virtual TriggerMode triggerMode() const = 0;
    virtual void setTriggerMode(TriggerMode mode) = 0;
    virtual CameraSettings settings() const = 0;
    virtual void setSettings(const CameraSettings& s) = 0;
    virtual cv::Size frameSize() const = 0;

    // In software-trigger mode this triggers one exposure and waits for it. Returns nullopt on
    // timeout; throws DeviceError when the device failed or disappeared.
    virtual std::optional<CameraFrame> getFrame(std::chrono::milliseconds timeout) = 0;
};

struct CameraBackend {
    std::string name;         // registry key
    std::string description;  // for the Preferences dialog
    std::function<std::vector<CameraInfo>()> enumerate;
    std::function<std::unique_ptr<Camera>(const std::string& id, TriggerMode)> create;
};

class CameraRegistry {
public:
    static CameraRegistry& instance();
    bool add(CameraBackend backend);
    const CameraBackend* find(const std::string& name) const;
    std::vector<std::string> names() const;
    // Every camera of every backend.
    std::vector<CameraInfo> enumerateAll() const;
    // Throws DeviceError for an unknown backend or a failed open; never returns null.
    std::unique_ptr<Camera> create(const std::string& backend, const std::string& id,
                                   TriggerMode mode) const;

private:
    std::vector<CameraBackend> backends_;
};

}  // namespace sl

#define SL_DEV_CONCAT_(a, b) a##b
#define SL_DEV_CONCAT(a, b) SL_DEV_CONCAT_(a, b)
#define SL_REGISTER_CAMERA_BACKEND(...)                                                           \
    static const bool SL_DEV_CONCAT(slCameraBackend_, __LINE__) =                                 \
        ::sl::CameraRegistry::instance().add(::sl::CameraBackend{__VA_ARGS__})
