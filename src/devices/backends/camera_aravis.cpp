// Camera backend "aravis": GenICam cameras (GigE Vision, USB3 Vision) through Aravis.
// Frames are requested as Mono8; software trigger fires one exposure per getFrame, hardware
// trigger waits for Line1. Compiled only when Aravis is found. Set SLSTUDIO_ARAVIS_FAKE=1 to
// also list Aravis's built-in fake camera ("Fake_1"), which the tests use.
#include <arv.h>

#include <cstdlib>
#include <cstring>
#include <mutex>

#include "devices/camera.h"

namespace sl {
namespace {

std::string takeError(GError*& error) {
    std::string m = error ? error->message : "unknown error";
    if (error) g_error_free(error);
    error = nullptr;
    return m;
}

void enableFakeInterfaceIfAsked() {
    static std::once_flag once;
    std::call_once(once, [] {
        const char* fake = std::getenv("SLSTUDIO_ARAVIS_FAKE");
        if (fake && std::strcmp(fake, "1") == 0) arv_enable_interface("Fake");
    });
}

class CameraAravis : public Camera {
public:
    CameraAravis(const std::string& id, TriggerMode mode) : id_(id), mode_(mode) {
        GError* error = nullptr;
        camera_ = arv_camera_new(id.c_str(), &error);
        if (!camera_) throw DeviceError("Aravis camera '" + id + "': " + takeError(error));
        arv_camera_set_pixel_format(camera_, ARV_PIXEL_FORMAT_MONO_8, &error);
        if (error) fail("cannot select Mono8", error);
        gint x = 0, y = 0, w = 0, h = 0;
        arv_camera_get_region(camera_, &x, &y, &w, &h, &error);
        if (error) fail("cannot read the image size", error);
        size_ = cv::Size(w, h);
        const char* vendor = arv_camera_get_vendor_name(camera_, nullptr);
        const char* model = arv_camera_get_model_name(camera_, nullptr);
        vendor_ = vendor ? vendor : "Aravis";
        model_ = model ? model : id;
        applyTrigger();
    }
    ~CameraAravis() override {
        stopCapture();
        if (camera_) g_object_unref(camera_);
    }

    CameraInfo info() const override { return {"aravis", id_, vendor_, model_}; }

    void startCapture() override {
        if (stream_) return;
        GError* error = nullptr;
        stream_ = arv_camera_create_stream(camera_, nullptr, nullptr, &error);
        if (!stream_) fail("cannot create a stream", error);
        const guint payload = arv_camera_get_payload(camera_, &error);
        if (error) fail("cannot read the payload size", error);
        for (int i = 0; i < 4; ++i) arv_stream_push_buffer(stream_, arv_buffer_new(payload, nullptr));
        arv_camera_start_acquisition(camera_, &error);
        if (error) fail("cannot start acquisition", error);
    }
    void stopCapture() override {
        if (!stream_) return;
        arv_camera_stop_acquisition(camera_, nullptr);
        g_object_unref(stream_);
        stream_ = nullptr;
    }
    bool isCapturing() const override { return stream_ != nullptr; }

    TriggerMode triggerMode() const override { return mode_; }
    void setTriggerMode(TriggerMode mode) override {
        mode_ = mode;
        applyTrigger();
    }
    CameraSettings settings() const override { return settings_; }
    void setSettings(const CameraSettings& s) override {
        GError* error = nullptr;
        arv_camera_set_exposure_time(camera_, s.shutterMs * 1000.0, &error);
        if (error) fail("cannot set the exposure time", error);
        arv_camera_set_gain(camera_, s.gain, &error);
        if (error) fail("cannot set the gain", error);
        settings_ = s;
    }
    cv::Size frameSize() const override { return size_; }

    std::optional<CameraFrame> getFrame(std::chrono::milliseconds timeout) override {
        if (!stream_) throw DeviceError("Aravis camera '" + id_ + "': getFrame before startCapture");
        GError* error = nullptr;
        if (mode_ == TriggerMode::Software) {
            arv_camera_software_trigger(camera_, &error);
            if (error) fail("software trigger failed (camera lost?)", error);
        }
        ArvBuffer* buffer = arv_stream_timeout_pop_buffer(
            stream_, static_cast<guint64>(timeout.count()) * 1000u);
        if (!buffer) return std::nullopt;
        std::optional<CameraFrame> frame;
        if (arv_buffer_get_status(buffer) == ARV_BUFFER_STATUS_SUCCESS) {
            size_t bytes = 0;
            const void* data = arv_buffer_get_data(buffer, &bytes);
            const int w = arv_buffer_get_image_width(buffer), h = arv_buffer_get_image_height(buffer);
            if (data && w > 0 && h > 0 && bytes >= static_cast<size_t>(w) * h) {
                CameraFrame f;
                f.image = cv::Mat(h, w, CV_8U, const_cast<void*>(data)).clone();
                f.timestampMs = static_cast<double>(arv_buffer_get_timestamp(buffer)) * 1e-6;
                frame = std::move(f);
            }
        }
        arv_stream_push_buffer(stream_, buffer);
        if (!frame) {
            if (++failures_ >= 3)
                throw DeviceError("Aravis camera '" + id_ + "': repeated incomplete frames (camera lost?)");
            return std::nullopt;
        }
        failures_ = 0;
        return frame;
    }

private:
    [[noreturn]] void fail(const std::string& what, GError*& error) {
        throw DeviceError("Aravis camera '" + id_ + "': " + what + ": " + takeError(error));
    }
    void applyTrigger() {
        GError* error = nullptr;
        arv_camera_set_trigger(camera_, mode_ == TriggerMode::Software ? "Software" : "Line1", &error);
        if (error) fail("cannot configure the trigger", error);
    }

    std::string id_, vendor_, model_;
    TriggerMode mode_;
    ArvCamera* camera_ = nullptr;
    ArvStream* stream_ = nullptr;
    cv::Size size_;
    CameraSettings settings_;
    int failures_ = 0;
};

std::vector<CameraInfo> enumerateAravis() {
    enableFakeInterfaceIfAsked();
    arv_update_device_list();
    std::vector<CameraInfo> out;
    for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
        const char* id = arv_get_device_id(i);
        const char* vendor = arv_get_device_vendor(i);
        const char* model = arv_get_device_model(i);
        if (id) out.push_back({"aravis", id, vendor ? vendor : "Aravis", model ? model : id});
    }
    return out;
}

std::unique_ptr<Camera> createAravis(const std::string& id, TriggerMode mode) {
    enableFakeInterfaceIfAsked();
    arv_update_device_list();
    return std::make_unique<CameraAravis>(id, mode);
}

}  // namespace

SL_REGISTER_CAMERA_BACKEND("aravis", "GenICam cameras (GigE Vision / USB3 Vision) via Aravis",
                           enumerateAravis, createAravis);

}  // namespace sl
